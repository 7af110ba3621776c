"""The limits every cloud is held to: memory claimed by a file (refused unread, fast, in little
memory), the sensor range (far points dropped and counted, never deciding a voxel size), and the
image layout of organised files (a WIDTH that does not describe the rows is refused)."""

from __future__ import annotations

import json
import math
import subprocess
import sys
import time

import numpy as np
import pytest

from assist.cli import main
from common.config import PROJECT_ROOT, load_stage
from common.errors import CloudFileError, InputError
from common.robot import CameraConfig
from perception import synthetic as S
from perception.cloud_io import read_cloud
from perception.gravity import estimate_floor
from perception.pipeline import perceive
from perception.validate_cloud import MAX_POINTS, SENSOR_MAX_RANGE_M
from tests.perception.cloud_files import pcd_bytes, pcd_header, plane_grid
from tests.perception.conftest import frame, real_cloud

# A header claiming what would take gigabytes must be refused in far less than the time to read it.
_REFUSE_S = 0.5
# The whole subprocess (Python, numpy, the reader) stays far below the 2 GB the process may take.
_MAX_RSS_BYTES = 2 * 1024 ** 3


def test_a_huge_claim_is_refused_naming_file_and_count(tmp_path):
    p = tmp_path / "huge.pcd"
    p.write_bytes(pcd_header(178_000_000) + bytes(1200))
    t = time.perf_counter()
    with pytest.raises(CloudFileError) as e:
        read_cloud(p)
    assert time.perf_counter() - t < _REFUSE_S
    assert str(e.value) == (f"{p}: POINTS: claims 178,000,000 points; at most {MAX_POINTS:,} are read "
                            "(a 4K depth image holds 8.3 M), so the file is refused unread")


def test_wide_points_are_refused_by_the_memory_they_need(tmp_path):
    """9 M points are allowed, but not at 200 bytes a point (1.8 GB of payload)."""
    p = tmp_path / "wide.pcd"
    p.write_bytes(pcd_header(9_000_000, fields=("x", "y", "z", "feature"), sizes=(4, 4, 4, 4),
                             types=("F", "F", "F", "F"), counts=(1, 1, 1, 47)) + bytes(64))
    with pytest.raises(CloudFileError, match=r"POINTS: reading 9,000,000 points would take 2.02 GB of memory; "
                                             r"at most 1.2 GB"):
        read_cloud(p)


_CHILD = """
import json, resource, sys, time
resource.setrlimit(resource.RLIMIT_AS, (4 << 30, 4 << 30))   # a regression fails here, not in swap
from common.errors import InputError
from perception.cloud_io import read_cloud
out = []
for path in sys.argv[1:]:
    t = time.perf_counter()
    try:
        read_cloud(path)
        out.append(["read", time.perf_counter() - t])
    except InputError as e:
        out.append([str(e), time.perf_counter() - t])
print(json.dumps({"results": out, "maxrss_kb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss}))
"""


def test_small_files_that_claim_a_lot_take_little_time_and_memory(tmp_path):
    """The cases of issue #16 in a fresh process: an 80-byte truncated header (once 20.6 GB), a valid
    header claiming 178 M points (once 116 s and 9.9 GB), and claims under the point cap that the
    file cannot hold, in every data kind and in PLY."""
    files = {
        "truncated_header.pcd": pcd_header(307200, 640, 480, "binary_compressed")[:80],
        "claims_178M.pcd": pcd_header(178_000_000) + bytes(4096),
        "claims_9M_binary.pcd": pcd_header(9_000_000) + bytes(4096),
        "claims_9M_compressed.pcd": pcd_header(9_000_000, data="binary_compressed")
        + np.array([50_000_000, 108_000_000], "<u4").tobytes() + bytes(100),
        "claims_9M_ascii.pcd": pcd_header(9_000_000, data="ascii") + b"1 2 3\n" * 100,
        "claims_9M.ply": b"ply\nformat binary_little_endian 1.0\nelement vertex 9000000\nproperty float x\n"
                         b"property float y\nproperty float z\nend_header\n" + bytes(4096),
    }
    for name, content in files.items():
        (tmp_path / name).write_bytes(content)
    run = subprocess.run([sys.executable, "-c", _CHILD, *(str(tmp_path / n) for n in files)], cwd=PROJECT_ROOT,
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    doc = json.loads(run.stdout)
    assert doc["maxrss_kb"] * 1024 < _MAX_RSS_BYTES
    for (name, _), (message, seconds) in zip(files.items(), doc["results"]):
        assert message.startswith(str(tmp_path / name) + ": ") and seconds < _REFUSE_S, (name, message, seconds)
        assert "truncated" in message or "claims 178,000,000" in message, message


def test_sensor_range_covers_every_return_of_the_configured_camera():
    """SENSOR_MAX_RANGE_M is the far clip along the corner ray of the field of view, plus noise."""
    cam = load_stage(CameraConfig, "camera")
    corner = math.sqrt(1 + math.tan(math.radians(cam.hfov_deg / 2)) ** 2 + math.tan(math.radians(cam.vfov_deg / 2)) ** 2)
    reach = cam.far_clip_m * corner + 3 * cam.noise_coeff_per_m * cam.far_clip_m ** 2
    assert reach <= SENSOR_MAX_RANGE_M < reach + 0.1


@pytest.fixture(scope="module")
def table_frame():
    return frame(S.rect_table(2.2, 0.0, 1.2, 0.8), size=(320, 240))


@pytest.mark.parametrize("far_m", [1e3, 1e8, 1e300])
@pytest.mark.parametrize("organised", [True, False])
@pytest.mark.parametrize("with_pose", [True, False])
def test_one_far_outlier_is_dropped_and_counted(cfg, table_frame, far_m, organised, with_pose):
    """One point at 1 km (or 1e8 m, where open3d said "voxel_size is too small", or 1e300 m) changes
    nothing but a points_out_of_range note: the table and its locations are those of the frame
    without that point."""
    pts, T, _ = table_frame
    if organised:
        ref = pts.copy()
        ref[pts.shape[0] // 2, pts.shape[1] // 2] = np.nan       # a pixel on the table top, no return
        dirty = pts.copy()
        dirty[pts.shape[0] // 2, pts.shape[1] // 2] = (0.0, 0.0, far_m)
    else:
        flat = pts.reshape(-1, 3)
        ref = flat[np.isfinite(flat).all(axis=1)]
        dirty = np.insert(ref, 7, (0.0, 0.0, far_m), axis=0)
    run = lambda p: perceive(p, T if with_pose else None, cfg, rng=np.random.default_rng(0))
    want, got = run(ref), run(dirty)
    assert got.refusal_codes == want.refusal_codes + ("points_out_of_range",)
    assert got.refusals[-1].message.startswith(f"1 of {want.n_points_in + 1} points lie farther than 12.5 m")
    assert len(got.structures) == len(want.structures) == 1
    assert [c.status for c in got.candidates] == [c.status for c in want.candidates] == ["free", "free"]
    for a, b in zip(got.candidates, want.candidates):      # without a pose the floor comes from open3d's
        assert math.dist(a.location.xy, b.location.xy) < 0.01  # multi-threaded RANSAC: equal to a few mm


def test_all_points_far_is_an_input_error(cfg):
    pts = np.random.default_rng(0).uniform(1e3, 1e4, (500, 3))
    with pytest.raises(InputError, match=r"only 0 valid points within 12.5 m of the camera \(500 farther dropped\)"):
        perceive(pts, None, cfg, rng=np.random.default_rng(0))


def test_estimate_floor_ignores_far_and_non_finite_rows(cfg, table_frame):
    pts, T, _ = table_frame
    P = pts.reshape(-1, 3)
    P = P[np.isfinite(P).all(axis=1)]
    ref = estimate_floor(P, 1.0, len(P), cfg, np.random.default_rng(0))
    dirty = np.vstack([P, [[0, 0, 1e8], [np.nan, 0, 1], [np.inf, 0, 0], [1e300, 1e300, 1e300]]])
    got = estimate_floor(dirty, 1.0, len(P), cfg, np.random.default_rng(0))
    assert ref is not None and got is not None
    assert ref.camera_height_m == pytest.approx(1.3, abs=0.01)
    assert got.camera_height_m == pytest.approx(ref.camera_height_m, abs=1e-3)
    assert estimate_floor(np.full((100, 3), 1e8), 1.0, 100, cfg, np.random.default_rng(0)) is None


def test_real_organised_clouds_pass_the_layout_check():
    for name in ("five_people.pcd", "milk_cartoon_all_small_clorox.pcd", "table_scene_mug_stereo_textured.pcd"):
        assert read_cloud(real_cloud(name)).points.shape == (480, 640, 3)


@pytest.mark.parametrize("height, width, problem", [
    (64, 48, r"WIDTH: the points do not form a WIDTH 48 x HEIGHT 64 image: points a row apart are \d+\.\d times"),
    (24, 128, r"WIDTH: the points do not form a WIDTH 128 x HEIGHT 24 image: points 64 apart are nearer"),
])
def test_a_width_that_does_not_describe_the_rows_is_refused(tmp_path, height, width, problem):
    """A 48 x 64 image (rows of 64) whose header says 48 wide (WIDTH and HEIGHT swapped) or 128 wide
    (two rows side by side): POINTS = WIDTH x HEIGHT holds, the data says otherwise."""
    grid = plane_grid(48, 64).astype(np.float32)
    content = pcd_bytes(grid, height=height)
    assert f"WIDTH {width}\nHEIGHT {height}\n".encode() in content
    p = tmp_path / "lying.pcd"
    p.write_bytes(content)
    with pytest.raises(CloudFileError, match=problem):
        read_cloud(p)
    p.write_bytes(pcd_bytes(grid, height=48))                  # the true layout reads
    assert read_cloud(p).points.shape == (48, 64, 3)


def test_swapped_width_and_height_of_a_real_cloud_is_refused(tmp_path):
    """five_people.pcd with WIDTH 480 HEIGHT 640 (once: one table split in three, two locations 7 mm apart)."""
    content = real_cloud("five_people.pcd").read_bytes().replace(b"WIDTH 640\nHEIGHT 480", b"WIDTH 480\nHEIGHT 640")
    p = tmp_path / "swapped.pcd"
    p.write_bytes(content)
    with pytest.raises(CloudFileError, match=r"WIDTH: .* WIDTH and HEIGHT may be swapped"):
        read_cloud(p)


def test_cli_turns_a_corrupt_cloud_into_exit_2_and_one_line(tmp_path, capsys):
    p = tmp_path / "cut.pcd"
    p.write_bytes(real_cloud("five_people.pcd").read_bytes()[:100_000])
    assert main(["perceive", "--cloud", str(p)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"dockassist perceive: error: {p}: DATA: truncated: the compressed block needs 2,003,521 bytes "
                   f"after the header, the file holds 99,797"]
