"""Reading .pcd/.ply files and validating clouds: every bad input is a clear InputError.

The header checks of each format are in test_pcd_file.py and test_ply_file.py; the memory, range
and layout limits in test_cloud_limits.py; fuzzing in test_fuzz_files.py."""

from __future__ import annotations

import numpy as np
import open3d as o3d
import pytest
from hypothesis import given, settings, strategies as st
from hypothesis.extra.numpy import arrays

from common.errors import InputError
from perception.cloud_io import read_cloud, validate_points
from tests.perception.conftest import real_cloud


def test_real_pcd_keeps_its_organised_layout_with_nan():
    c = read_cloud(real_cloud("five_people.pcd"))
    assert c.organised and c.points.shape == (480, 640, 3)
    nan = np.isnan(c.points).any(axis=2)
    assert 0 < nan.sum() < nan.size          # holes are kept as NaN, not dropped


@pytest.mark.parametrize("suffix, compressed, ascii", [(".pcd", False, False), (".pcd", True, False),
                                                       (".pcd", False, True), (".ply", False, False),
                                                       (".ply", False, True)])
def test_round_trip_of_open3d_files(tmp_path, suffix, compressed, ascii):
    """Files open3d writes (every data kind) read back as the points written."""
    pts = np.random.default_rng(0).uniform(-1, 1, (500, 3))
    p = tmp_path / f"c{suffix}"
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts))
    assert o3d.io.write_point_cloud(str(p), pcd, write_ascii=ascii, compressed=compressed)
    c = read_cloud(p)
    assert c.points.shape == (500, 3) and not c.organised
    np.testing.assert_allclose(c.points, pts, atol=1e-5)


@pytest.mark.parametrize("name", ["five_people.pcd", "milk_cartoon_all_small_clorox.pcd",
                                  "table_scene_mug_stereo_textured.pcd"])
def test_real_clouds_read_as_open3d_reads_them(name):
    """The real PCL clouds (binary_compressed, padded to the page by PCL's writer) give exactly the
    points open3d gave before the reader was our own, NaN for NaN."""
    path = real_cloud(name)
    ref = np.asarray(o3d.io.read_point_cloud(str(path), remove_nan_points=False, remove_infinite_points=False).points)
    c = read_cloud(path)
    assert c.points.shape == (480, 640, 3)
    np.testing.assert_array_equal(c.points.reshape(-1, 3), ref)


@pytest.mark.parametrize("content, expect", [
    (b"", "the file is empty"),
    (b"\x00\xff garbage " * 300, "DATA: no DATA line ends the header"),
    (b"\x00\xff garbage\n" * 300, "header line 1: is not ASCII text"),
    (b"# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 10\nHEIGHT 1\n"
     b"POINTS 10\nDATA binary\n\x00\x00", "DATA: truncated: POINTS 10 x 12 bytes a point needs 120 bytes"),
])
def test_corrupt_files_are_input_errors(tmp_path, content, expect):
    p = tmp_path / "bad.pcd"
    p.write_bytes(content)
    with pytest.raises(InputError, match=expect):
        read_cloud(p)


def test_missing_directory_and_unsupported(tmp_path):
    with pytest.raises(InputError, match="not found"):
        read_cloud(tmp_path / "nope.pcd")
    with pytest.raises(InputError, match="directory"):
        read_cloud(tmp_path)
    (tmp_path / "c.xyz").write_text("0 0 1\n")
    with pytest.raises(InputError, match="unsupported file type"):
        read_cloud(tmp_path / "c.xyz")


def test_bad_ply_header_is_reported(tmp_path):
    p = tmp_path / "bad.ply"
    p.write_text("not a ply at all\n")
    with pytest.raises(InputError, match="bad.ply: ply: the file does not start with the line 'ply'"):
        read_cloud(p)


@pytest.mark.parametrize("arr, expect", [
    (np.zeros((0, 3)), "no points"),
    (np.full((50, 3), np.nan), "every point is NaN"),
    (np.zeros((10, 2)), "shape"),
    (np.zeros((4, 4, 4)), "shape"),
    (np.array([["a", "b", "c"]]), "real numbers"),
    (np.ones((10, 3), complex), "real numbers"),
])
def test_validate_refuses(arr, expect):
    with pytest.raises(InputError, match=expect):
        validate_points(arr)


def test_infinite_values_are_refused_with_the_fix():
    a = np.ones((20, 3))
    a[3, 1] = np.inf
    with pytest.raises(InputError, match="1 points have infinite coordinates; mark missing returns as NaN"):
        validate_points(a)


def test_too_few_valid_points():
    a = np.full((100, 3), np.nan)
    a[:5] = 1.0
    with pytest.raises(InputError, match="only 5 valid points"):
        validate_points(a, min_valid=10)


@settings(max_examples=60, deadline=None)
@given(arrays(np.float64, st.tuples(st.integers(0, 30), st.sampled_from([2, 3, 4])),
              elements=st.floats(allow_nan=True, allow_infinity=True, width=64)))
def test_validate_never_crashes(arr):
    """Any array either validates (finite rows kept as they are) or raises InputError."""
    try:
        out = validate_points(arr)
    except InputError:
        return
    assert out.shape == arr.shape and np.isfinite(out).all(axis=1).sum() >= 3
