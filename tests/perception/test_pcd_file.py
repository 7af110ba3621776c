"""PCD files: every header entry checked against the data present, on synthetic files of known content."""

from __future__ import annotations

import re

import numpy as np
import pytest

from common.errors import CloudFileError
from perception.cloud_io import read_cloud
from perception.lzf import LzfError, lzf_decompress
from tests.perception.cloud_files import lzf_literals, pcd_bytes, pcd_header, plane_grid

XYZ = np.random.default_rng(1).uniform(-2, 2, (200, 3)).astype(np.float32)
XYZ[:, 2] = np.abs(XYZ[:, 2]) + 0.5


def _read(tmp_path, content: bytes, name: str = "c.pcd"):
    p = tmp_path / name
    p.write_bytes(content)
    return read_cloud(p), p


def _refused(tmp_path, content: bytes, field: str, problem: str) -> str:
    p = tmp_path / "bad.pcd"
    p.write_bytes(content)
    with pytest.raises(CloudFileError) as e:
        read_cloud(p)
    msg = str(e.value)
    assert "\n" not in msg and msg.startswith(f"{p}: {field}: "), msg
    assert re.search(problem, msg), msg
    return msg


@pytest.mark.parametrize("data", ["ascii", "binary", "binary_compressed"])
@pytest.mark.parametrize("rgba", [False, True])
def test_every_data_kind_reads_the_points_written(tmp_path, data, rgba):
    c, _ = _read(tmp_path, pcd_bytes(XYZ, data, rgba=rgba))
    assert c.points.shape == (200, 3) and c.points.dtype == np.float64
    np.testing.assert_array_equal(c.points, XYZ.astype(np.float64))


@pytest.mark.parametrize("data", ["ascii", "binary", "binary_compressed"])
def test_organised_file_keeps_its_image_layout(tmp_path, data):
    grid = plane_grid(12, 16).astype(np.float32)
    grid[3, 5] = np.nan                                   # a pixel with no return
    c, _ = _read(tmp_path, pcd_bytes(grid, data, height=12))
    assert c.organised and c.points.shape == (12, 16, 3)
    np.testing.assert_array_equal(c.points, grid.astype(np.float64))


def test_double_precision_and_multi_value_fields(tmp_path):
    """x, y, z as F 8 among a COUNT 3 normal field and a U 1 label: the record layout follows the header."""
    head = pcd_header(50, fields=("label", "x", "y", "z", "normal"), sizes=(1, 8, 8, 8, 4),
                      types=("U", "F", "F", "F", "F"), counts=(1, 1, 1, 1, 3))
    rec = np.zeros(50, dtype=[("label", "u1"), ("x", "<f8"), ("y", "<f8"), ("z", "<f8"), ("n", "<f4", (3,))])
    rec["x"], rec["y"], rec["z"] = XYZ[:50, 0], XYZ[:50, 1], XYZ[:50, 2]
    rec["label"], rec["n"] = 7, 9.0
    c, _ = _read(tmp_path, head + rec.tobytes())
    np.testing.assert_array_equal(c.points, XYZ[:50].astype(np.float64))


@pytest.mark.parametrize("data", ["binary", "binary_compressed"])
def test_pcl_page_padding_is_accepted_and_checked(tmp_path, data):
    """PCL's writers stretch the file to the page size plus the data: (page - header) zero bytes follow."""
    body = pcd_bytes(XYZ, data)
    header_len = body.index(b"DATA " + data.encode() + b"\n") + len(f"DATA {data}\n")
    padded = body + bytes(4096 - header_len)
    c, _ = _read(tmp_path, padded)
    np.testing.assert_array_equal(c.points, XYZ.astype(np.float64))
    _refused(tmp_path, padded[:-1] + b"\x01", "DATA", "not PCL's zero padding")
    _refused(tmp_path, body + bytes(100), "DATA", "100 bytes more than .* understate the data")


LIES = {
    # name: (header changes, data kind, field, problem)
    "POINTS is not WIDTH x HEIGHT": ({"replace": {"POINTS": "300"}}, "binary", "POINTS", r"300 is not WIDTH x HEIGHT = 200 x 1"),
    "WIDTH and POINTS too large": ({"replace": {"POINTS": "400", "WIDTH": "400"}}, "binary", "DATA",
                                   r"truncated: POINTS 400 x 12 bytes a point needs 4,800 bytes.*holds 2,400"),
    "WIDTH and POINTS too small": ({"replace": {"POINTS": "100", "WIDTH": "100"}}, "binary", "DATA",
                                   r"1,200 bytes more than POINTS 100 x 12 bytes"),
    "HEIGHT lies": ({"replace": {"HEIGHT": "2"}}, "binary", "POINTS", r"200 is not WIDTH x HEIGHT = 200 x 2 = 400"),
    "ascii rows missing": ({"replace": {"POINTS": "250", "WIDTH": "250"}}, "ascii", "DATA", r"200 rows of ascii data, but POINTS says 250"),
    "ascii rows extra": ({"replace": {"POINTS": "150", "WIDTH": "150"}}, "ascii", "DATA", r"200 rows of ascii data, but POINTS says 150"),
    "ascii columns": ({"replace": {"FIELDS": "x y z w", "SIZE": "4 4 4 4", "TYPE": "F F F F", "COUNT": "1 1 1 1"}},
                      "ascii", "DATA", r"ascii rows hold 3 values, but FIELDS and COUNT give 4"),
    "binary field missing": ({"replace": {"FIELDS": "x y z w", "SIZE": "4 4 4 4", "TYPE": "F F F F", "COUNT": "1 1 1 1"}},
                             "binary", "DATA", r"truncated: POINTS 200 x 16 bytes a point"),
    "compressed size": ({"replace": {"POINTS": "100", "WIDTH": "100"}}, "binary_compressed", "DATA",
                        r"unpacks to 2,400 bytes, but POINTS 100 x 12 bytes a point is 1,200"),
    "SIZE entries": ({"replace": {"SIZE": "4 4"}}, "binary", "SIZE", r"has 2 entries for the 3 FIELDS"),
    "TYPE entries": ({"replace": {"TYPE": "F F F F"}}, "binary", "TYPE", r"has 4 entries for the 3 FIELDS"),
    "COUNT entries": ({"replace": {"COUNT": "1"}}, "binary", "COUNT", r"has 1 entries for the 3 FIELDS"),
    "unknown TYPE": ({"replace": {"TYPE": "F F Q"}}, "binary", "TYPE", r"field 'z': TYPE Q SIZE 4 is not a PCD type"),
    "float of size 2": ({"replace": {"SIZE": "4 4 2"}}, "binary", "TYPE", r"TYPE F SIZE 2 is not a PCD type"),
    "x as integer": ({"replace": {"TYPE": "I F F"}}, "binary", "TYPE", r"field 'x' must be one floating-point value"),
    "x twice": ({"replace": {"FIELDS": "x x z"}}, "binary", "FIELDS", r"a field name repeats"),
    "no z": ({"replace": {"FIELDS": "x y w"}}, "binary", "FIELDS", r"has no 'z' field"),
    "COUNT 0": ({"replace": {"COUNT": "1 1 0"}}, "binary", "COUNT", r"must be at least 1, got 0"),
    "WIDTH not a number": ({"replace": {"WIDTH": "2e2"}}, "binary", "WIDTH", r"'2e2' is not a whole number"),
    "WIDTH negative": ({"replace": {"WIDTH": "-200"}}, "binary", "WIDTH", r"'-200' is not a whole number"),
    "WIDTH twice": ({"replace": {"WIDTH": "200 200"}}, "binary", "WIDTH", r"needs one whole number, got 2 values"),
    "POINTS 0": ({"replace": {"POINTS": "0", "WIDTH": "0"}}, "binary", "WIDTH", r"must be at least 1, got 0"),
    "VERSION": ({"replace": {"VERSION": "0.8"}}, "binary", "VERSION", r"'0.8' is not a PCD version"),
    "no VERSION": ({"drop": ("VERSION",)}, "binary", "VERSION", r"missing from the header"),
    "no HEIGHT": ({"drop": ("HEIGHT",)}, "binary", "HEIGHT", r"missing from the header"),
    "no POINTS": ({"drop": ("POINTS",)}, "binary", "POINTS", r"missing from the header"),
    "VIEWPOINT": ({"replace": {"VIEWPOINT": "0 0 0 1 0 0"}}, "binary", "VIEWPOINT", r"needs 7 numbers"),
    "DATA kind": ({"replace": {"DATA": "binary_lz4"}}, "binary", "DATA", r"'binary_lz4' is not one of ascii"),
}


@pytest.mark.parametrize("case", sorted(LIES))
def test_a_header_that_lies_is_refused_naming_the_entry(tmp_path, case):
    header, data, field, problem = LIES[case]
    _refused(tmp_path, pcd_bytes(XYZ, data, **header), field, problem)


def test_header_structure_errors(tmp_path):
    good = pcd_bytes(XYZ[:10])
    _refused(tmp_path, good.replace(b"VIEWPOINT", b"VIEWPIONT"), "header line 9", r"unknown entry 'VIEWPIONT'")
    _refused(tmp_path, good.replace(b"HEIGHT 1\n", b"HEIGHT 1\nHEIGHT 1\n"), "HEIGHT", r"given twice")
    _refused(tmp_path, good[:60], "DATA", r"no DATA line ends the header \(a truncated file")
    _refused(tmp_path, b"VERSION 0.7\n" + b"# comment\n" * 7000, "DATA", r"no DATA line in the first 65536 bytes")
    # Comments, blank lines and COLUMNS (PCD v0.5's FIELDS) are what PCL accepts too.
    ok = good.replace(b"VERSION", b"\n# a comment\nVERSION").replace(b"FIELDS", b"COLUMNS").replace(b"COUNT 1 1 1\n", b"")
    c, _ = _read(tmp_path, ok)
    np.testing.assert_array_equal(c.points, XYZ[:10].astype(np.float64))


def test_ascii_data_errors(tmp_path):
    good = pcd_bytes(XYZ[:20], "ascii")
    head_len = good.index(b"DATA ascii\n") + len(b"DATA ascii\n")
    _refused(tmp_path, good[:head_len + 5], "DATA", r"truncated: 20 rows of 3 values need at least 119 bytes")
    _refused(tmp_path, good[:-20], "DATA", r"ascii data: the number of columns changed from 3 to \d")
    bad = good[:head_len] + b"1 2 three\n" + good[head_len:].split(b"\n", 1)[1]
    _refused(tmp_path, bad, "DATA", r"ascii data: could not convert string 'three' to float64")
    _refused(tmp_path, good[:head_len] + b"\xe9" + good[head_len + 1:], "DATA", r"non-ASCII byte")
    _refused(tmp_path, good + b" " * 5000, "DATA", r"more than POINTS 20 rows of 3 values can take")


def test_compressed_data_errors(tmp_path):
    good = pcd_bytes(XYZ[:20], "binary_compressed")
    head_len = good.index(b"binary_compressed\n") + len(b"binary_compressed\n")
    _refused(tmp_path, good[:head_len + 5], "DATA", r"truncated: binary_compressed data starts with 8 bytes")
    _refused(tmp_path, good[:-3], "DATA", r"truncated: the compressed block needs \d+ bytes")
    # A back reference to before the first byte: ctrl 0x20 (length 3) with offset 1, at the very start.
    block = b"\x20\x00" + lzf_literals(bytes(237))
    bad = good[:head_len] + np.array([len(block), 240], "<u4").tobytes() + block
    _refused(tmp_path, bad, "DATA", r"compressed block is corrupt: a back reference at byte 0 points before the start")


def test_lzf_decoder_on_known_streams():
    assert lzf_decompress(lzf_literals(b"abcdef" * 20), 120) == b"abcdef" * 20
    # "ab", then a reference back 2 of length 4 + 2 = 6: the overlapping copy repeats "ab" three times.
    assert lzf_decompress(b"\x01ab" + bytes([0x80, 0x01]), 8) == b"abababab"
    for stream, length, problem in [(b"\x05ab", 6, "goes past the end"), (b"\x01ab\x80", 8, "ends inside a back reference"),
                                    (b"\x01ab", 3, "unpacks to 2 bytes, 3 stated"),
                                    (b"\x01ab" + bytes([0xE0, 0xFF, 0x01]), 8, "more than the 8 bytes stated")]:
        with pytest.raises(LzfError, match=problem):
            lzf_decompress(stream, length)
