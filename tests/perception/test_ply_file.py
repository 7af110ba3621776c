"""PLY files: the header's elements and properties checked against the data present, on synthetic
files of known content."""

from __future__ import annotations

import re

import numpy as np
import pytest

from common.errors import CloudFileError
from perception.cloud_io import read_cloud
from tests.perception.cloud_files import ply_bytes

XYZ = np.random.default_rng(2).uniform(-2, 2, (120, 3))
TRIANGLES = [[i, i + 1, i + 2] for i in range(0, 90, 3)]
MIXED = [[0, 1, 2], [3, 4, 5, 6], [7, 8, 9, 10, 11], [1, 2, 3]]      # lists of varying length


def _read(tmp_path, content: bytes):
    p = tmp_path / "c.ply"
    p.write_bytes(content)
    return read_cloud(p).points


def _refused(tmp_path, content: bytes, field: str, problem: str) -> None:
    p = tmp_path / "bad.ply"
    p.write_bytes(content)
    with pytest.raises(CloudFileError) as e:
        read_cloud(p)
    msg = str(e.value)
    assert "\n" not in msg and msg.startswith(f"{p}: {field}: "), msg
    assert re.search(problem, msg), msg


@pytest.mark.parametrize("fmt", ["ascii", "binary_little_endian", "binary_big_endian"])
@pytest.mark.parametrize("faces", [None, TRIANGLES, MIXED])
@pytest.mark.parametrize("vtype", ["float", "double"])
def test_vertices_are_read_exactly(tmp_path, fmt, faces, vtype):
    pts = _read(tmp_path, ply_bytes(XYZ, fmt, faces, vtype))
    want = XYZ.astype(np.float32).astype(np.float64) if vtype == "float" else XYZ
    np.testing.assert_array_equal(pts, want)


@pytest.mark.parametrize("fmt", ["binary_little_endian", "ascii"])
def test_truncated_and_overlong_data_are_refused(tmp_path, fmt):
    good = ply_bytes(XYZ, fmt)
    end = good.index(b"end_header\n") + len(b"end_header\n")
    if fmt == "ascii":
        _refused(tmp_path, good[:end + 30], "end_header", r"truncated: the elements need at least 239 bytes")
        cut = good[:good.rindex(b"\n", 0, len(good) - 200) + 1]              # whole rows missing
        _refused(tmp_path, cut, "element vertex", r"11\d rows of 3 values, but the header gives 120 rows of 3")
        _refused(tmp_path, good[:-20], "element vertex", r"ascii data: the number of columns changed from 3 to")
        _refused(tmp_path, good + b"1 2 3\n", "end_header", r"the file holds more rows than its elements")
        assert len(_read(tmp_path, good + b"\n  \n")) == 120        # blanks after the last row are no row
    else:
        _refused(tmp_path, good[:-8], "end_header", r"truncated: the elements need at least 1,440 bytes.*holds 1,432")
        _refused(tmp_path, good + b"\x00" * 5, "end_header", r"5 bytes more data than the elements take \(1,440\)")


@pytest.mark.parametrize("faces", [TRIANGLES, MIXED])
def test_faces_are_checked_too(tmp_path, faces):
    good = ply_bytes(XYZ, "binary_little_endian", faces)
    _refused(tmp_path, good[:-1], "element face", r"truncated")
    _refused(tmp_path, good + b"\x00", "end_header", r"1 bytes more data than the elements take")
    ascii = ply_bytes(XYZ, "ascii", faces)
    short = ascii[:ascii.rstrip().rindex(b" ")] + b"\n"       # the last face loses its last index
    _refused(tmp_path, short, "element face", rf"row {len(faces) - 1}: does not hold the values its properties give")


HEADERS = {
    "no ply line": (lambda h: h.replace(b"ply\n", b"plx\n", 1), "ply", r"does not start with the line 'ply'"),
    "bad format": (lambda h: h.replace(b"binary_little_endian 1.0", b"binary_middle_endian 1.0"), "format",
                   r"'binary_middle_endian 1.0' is not ascii"),
    "format version": (lambda h: h.replace(b"binary_little_endian 1.0", b"binary_little_endian 2.0"), "format",
                       r"version 1.0"),
    "no format": (lambda h: h.replace(b"format binary_little_endian 1.0\n", b""), "format", r"missing"),
    "count not a number": (lambda h: h.replace(b"vertex 120", b"vertex 12O"), "header line 4",
                           r"needs 'element NAME COUNT'"),
    "negative count": (lambda h: h.replace(b"vertex 120", b"vertex -120"), "header line 4", r"whole-number count"),
    "unknown type": (lambda h: h.replace(b"property float y", b"property float128 y"), "element vertex",
                     r"'property float128 y' is not 'property TYPE NAME'"),
    "x twice": (lambda h: h.replace(b"property float y", b"property float x"), "element vertex", r"'x' given twice"),
    "x as int": (lambda h: h.replace(b"property float x", b"property int x"), "element vertex",
                 r"needs a property 'x' of type float or double"),
    "no vertex": (lambda h: h.replace(b"element vertex", b"element point"), "element vertex", r"missing"),
    "no vertices": (lambda h: h.replace(b"vertex 120", b"vertex 0"), "element vertex", r"holds no points"),
    "list in vertex": (lambda h: h.replace(b"property float z", b"property float z\nproperty list uchar int n"),
                       "element vertex", r"list properties in the vertex element are not supported"),
    "float list count": (lambda h: h.replace(b"list uchar int", b"list float int"), "element face",
                         r"list of 'int' counted by 'float' is not a PLY list type"),
    "property first": (lambda h: h.replace(b"element vertex 120\n", b"property float w\nelement vertex 120\n"),
                       "header line 4", r"a property before any element"),
    "element twice": (lambda h: h.replace(b"element face 30", b"element vertex 30"), "element vertex", r"given twice"),
    "empty element": (lambda h: h.replace(b"end_header", b"element empty 3\nend_header"), "element empty",
                      r"has no properties"),
    "unknown keyword": (lambda h: h.replace(b"comment", b"remark"), "header line 3", r"unknown keyword 'remark'"),
    "no end_header": (lambda h: h[:h.index(b"end_header")], "header line 10", r"is not ASCII text"),
}


@pytest.mark.parametrize("case", sorted(HEADERS))
def test_header_errors_name_the_element(tmp_path, case):
    change, field, problem = HEADERS[case]
    good = ply_bytes(XYZ, "binary_little_endian", TRIANGLES)
    end = good.index(b"end_header\n") + len(b"end_header\n")
    _refused(tmp_path, change(good[:end]) + good[end:], field, problem)


def test_a_header_cut_short_is_refused(tmp_path):
    good = ply_bytes(XYZ, "ascii")
    _refused(tmp_path, good[:good.index(b"end_header")], "end_header", r"no end_header line ends the header")


def test_a_huge_element_count_is_refused_unread(tmp_path):
    good = ply_bytes(XYZ, "binary_little_endian", TRIANGLES)
    _refused(tmp_path, good.replace(b"element face 30", b"element face 900000000000"), "end_header",
             r"truncated: the elements need at least 900,000,001,440 bytes")
    _refused(tmp_path, good.replace(b"vertex 120", b"vertex 178000000"), "element vertex",
             r"claims 178,000,000 points; at most 10,000,000 are read")


def test_a_negative_list_length_is_refused(tmp_path):
    """A signed (char) list length of -1 in the second face: no walking backwards through the data."""
    good = ply_bytes(XYZ, "binary_little_endian", [[1, 2, 3], [4, 5, 6]]).replace(b"list uchar int", b"list char int")
    second = len(good) - 13                      # each face: one count byte and three 4-byte indices
    assert good[second] == 3
    bad = good[:second] + b"\xff" + good[second + 1:]
    _refused(tmp_path, bad, "element face", r"row 1: a list has a negative length")
    assert len(_read(tmp_path, good)) == 120
