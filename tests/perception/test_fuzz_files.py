"""Fuzzing the cloud reader with mutated files: truncated, bytes flipped, inserted or deleted, header
entries changed to other numbers or words, lines dropped or repeated. `read_cloud` either reads a
cloud or raises the project's own typed error, within a stated time; a binary file cut anywhere is
always refused (no uninitialised memory read as points).

HYPOTHESIS_PROFILE=fuzz runs 5,000 files of each format (tests/conftest.py).
"""

from __future__ import annotations

import re
import time

import numpy as np
import open3d as o3d
import pytest
from hypothesis import given, strategies as st

from common.errors import DockassistError, InputError
from perception.cloud_io import read_cloud
from tests.conftest import fuzz_settings, record_time
from tests.perception.cloud_files import pcd_bytes, plane_grid, ply_bytes

# Per file: the seeds are at most 25 kB and any claim beyond them is refused before reading; 2 s
# is a hundred times the slowest seed's read, for a shared machine.
_BOUND_S = 2.0
_RNG = np.random.default_rng(5)
_XYZ = _RNG.uniform(-2, 2, (150, 3)).astype(np.float32)
_GRID = plane_grid(12, 16).astype(np.float32)


def _open3d_compressed() -> bytes:
    """A binary_compressed PCD written by open3d: a real LZF stream, with back references."""
    import tempfile
    from pathlib import Path
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "c.pcd"
        pts = np.round(_XYZ.astype(np.float64), 2)           # repeated values give the compressor work
        o3d.io.write_point_cloud(str(p), o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts)), compressed=True)
        return p.read_bytes()


PCD_SEEDS = [pcd_bytes(_XYZ, "ascii"), pcd_bytes(_XYZ, "binary", rgba=True), pcd_bytes(_XYZ, "binary_compressed"),
             pcd_bytes(_GRID, "binary", height=12), pcd_bytes(_GRID, "ascii", height=12), _open3d_compressed()]
PLY_SEEDS = [ply_bytes(_XYZ, "ascii", [[0, 1, 2], [3, 4, 5, 6]]), ply_bytes(_XYZ, "binary_little_endian"),
             ply_bytes(_XYZ, "binary_big_endian", [[0, 1, 2]] * 20, "double"),
             ply_bytes(_XYZ, "binary_little_endian", [[1, 2, 3], [4, 5, 6, 7, 8], [9]])]
_NUMBERS = [0, 1, 2, 3, 7, 8, 12, 16, 150, 151, 149, 300, 2 ** 31, 2 ** 32 + 150, 10 ** 7, 10 ** 12, 10 ** 13, -1]
_WORDS = ["", "x", "F", "U", "I", "binary", "ascii", "binary_compressed", "float", "uchar", "list", "nan", "1e3",
          "vertex", "face", "end_header", "DATA", "\xff", "0.7", "1.0", "#"]


@st.composite
def mutated(draw, seeds):
    """A seed file with one to three mutations; header entries are mutated by token."""
    data = bytearray(draw(st.sampled_from(seeds)))
    for _ in range(draw(st.integers(1, 3))):
        op = draw(st.sampled_from(["cut", "flip", "insert", "delete", "token", "token", "line"]))
        at = draw(st.integers(0, max(len(data) - 1, 0)))
        if op == "cut":
            del data[at:]
        elif op == "flip":
            if data:
                data[at] ^= draw(st.integers(1, 255))
        elif op == "insert":
            data[at:at] = draw(st.binary(min_size=1, max_size=16))
        elif op == "delete":
            del data[at:at + draw(st.integers(1, 64))]
        else:
            data = bytearray(_mutate_header(draw, bytes(data), op))
    return bytes(data)


def _mutate_header(draw, data: bytes, op: str) -> bytes:
    end = max(data.find(b"DATA"), data.find(b"end_header"))
    end = data.find(b"\n", end) + 1 if end >= 0 else 0
    if end <= 0:
        return data
    lines = data[:end].split(b"\n")[:-1]
    i = draw(st.integers(0, len(lines) - 1))
    if op == "line":
        lines.insert(i, lines[i]) if draw(st.booleans()) else lines.pop(i)
    else:
        tokens = lines[i].split(b" ")
        j = draw(st.integers(0, len(tokens) - 1))
        new = draw(st.one_of(st.sampled_from(_NUMBERS).map(str), st.sampled_from(_WORDS)))
        tokens[j] = new.encode("latin-1")
        lines[i] = b" ".join(tokens)
    return b"\n".join(lines) + b"\n" + data[end:]


def _read_bounded(tmp_path, content: bytes, suffix: str):
    p = tmp_path / f"fuzz{suffix}"
    p.write_bytes(content)
    t = time.perf_counter()
    try:
        cloud = read_cloud(p)
    except DockassistError as e:
        assert "\n" not in str(e) and str(e).startswith(str(p)), str(e)
        cloud = None
    record_time(f"read_cloud {suffix}", time.perf_counter() - t)
    assert time.perf_counter() - t < _BOUND_S
    if cloud is not None:
        flat = cloud.points.reshape(-1, 3)
        assert cloud.points.dtype == np.float64 and np.isfinite(flat[~np.isnan(flat).any(axis=1)]).all()
    return cloud


@fuzz_settings(60)
@given(mutated(PCD_SEEDS))
def test_mutated_pcd_files_read_or_raise_typed_errors(tmp_path_factory, content):
    _read_bounded(tmp_path_factory.mktemp("pcd"), content, ".pcd")


@fuzz_settings(60)
@given(mutated(PLY_SEEDS))
def test_mutated_ply_files_read_or_raise_typed_errors(tmp_path_factory, content):
    _read_bounded(tmp_path_factory.mktemp("ply"), content, ".ply")


@pytest.mark.parametrize("seed", [s for s in PCD_SEEDS + PLY_SEEDS if not re.search(rb"(DATA|format) ascii", s)],
                         ids=lambda s: s[:40].decode("latin-1").split("\n")[0][:8] + str(len(s)))
def test_a_binary_file_cut_anywhere_is_refused(tmp_path, seed):
    """Every cut of a binary file (every 7th byte and the last few) is an error, never points."""
    suffix = ".ply" if seed.startswith(b"ply") else ".pcd"
    cuts = sorted(set(range(0, len(seed), 7)) | set(range(len(seed) - 5, len(seed))))
    for cut in cuts:
        p = tmp_path / f"cut{suffix}"
        p.write_bytes(seed[:cut])
        with pytest.raises(InputError):
            read_cloud(p)
    p.write_bytes(seed)
    assert len(read_cloud(p).points.reshape(-1, 3)) in (150, 192)
