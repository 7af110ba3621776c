"""PCD files, read by our own parser: every header entry is checked, and checked against the data
actually present, before the data is read.

The format is PCL's (https://pointclouds.org/documentation/tutorials/pcd_file_format.html; the
reader and writers in PCL's io/src/pcd_io.cpp). open3d's reader trusts the header: a truncated
file or one whose header lies yields uninitialised memory or a huge allocation, never an error.
"""

from __future__ import annotations

import re
import struct
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from common.errors import CloudFileError
from perception.validate_cloud import check_budget

# A PCD header is a dozen lines (PCL writes about 200 bytes); 64 KiB leaves room for long comments
# and keeps a file without a DATA line from being read whole.
HEADER_MAX_BYTES = 65536
_KEYS = ("VERSION", "FIELDS", "SIZE", "TYPE", "COUNT", "WIDTH", "HEIGHT", "VIEWPOINT", "POINTS", "DATA")
_REQUIRED = ("VERSION", "FIELDS", "SIZE", "TYPE", "WIDTH", "HEIGHT", "POINTS")   # COUNT, VIEWPOINT default
_VERSIONS = ("0.7", ".7", "0.6", ".6", "0.5", ".5")   # what PCL has written since v0.5
_DATA_KINDS = ("ascii", "binary", "binary_compressed")
# Whole numbers up to 12 digits: more than any count a file could hold, short enough that int() is instant.
_UINT = re.compile(r"[0-9]{1,12}")
_NUMPY_TYPES = {("F", 4): "<f4", ("F", 8): "<f8", ("I", 1): "i1", ("I", 2): "<i2", ("I", 4): "<i4",
                ("I", 8): "<i8", ("U", 1): "u1", ("U", 2): "<u2", ("U", 4): "<u4", ("U", 8): "<u8"}
# PCL's binary writers (pcd_io.cpp, PCL 1.x) stretch the file to getpagesize() + the data's size, so
# after the data come (page - header length) zero bytes. The page sizes of x86 and ARM Linux/macOS.
_PAGE_SIZES = (4096, 16384, 65536)
# An ASCII value with its separator: "%.17g" of a double with sign and exponent is 24 characters;
# 64 allows padding and CRLF. Fewer than 2 (one digit, one separator) cannot be a value.
_ASCII_MAX_CHARS_PER_VALUE = 64
_ASCII_MIN_CHARS_PER_VALUE = 2
# np.loadtxt holds float64 values (8 B) and grows its buffer while parsing: about twice that.
_ASCII_PARSE_BYTES_PER_VALUE = 16


@dataclass(frozen=True)
class PcdHeader:
    fields: tuple[str, ...]
    sizes: tuple[int, ...]
    types: tuple[str, ...]
    counts: tuple[int, ...]
    width: int
    height: int
    points: int
    data: str
    data_offset: int    # bytes from the start of the file to the first byte of data

    @property
    def point_size(self) -> int:
        return sum(s * c for s, c in zip(self.sizes, self.counts))

    @property
    def values_per_point(self) -> int:
        return sum(self.counts)


def _fail(source: str, field: str, problem: str):
    raise CloudFileError(source, field, problem)


def _header_entries(head: bytes, source: str) -> tuple[dict[str, list[str]], int]:
    """The header's entries (key -> values) up to DATA, and the offset of the first data byte."""
    entries: dict[str, list[str]] = {}
    pos, number = 0, 0
    while "DATA" not in entries:
        end = head.find(b"\n", pos)
        if end < 0:
            _fail(source, "DATA", "no DATA line ends the header (a truncated file, or not a PCD file)"
                  if len(head) < HEADER_MAX_BYTES else f"no DATA line in the first {HEADER_MAX_BYTES} bytes (not a PCD file)")
        raw, pos, number = head[pos:end], end + 1, number + 1
        try:
            tokens = raw.decode("ascii").split()
        except UnicodeDecodeError:
            _fail(source, f"header line {number}", "is not ASCII text (not a PCD file)")
        if not tokens or tokens[0].startswith("#"):
            continue
        key = "FIELDS" if tokens[0] == "COLUMNS" else tokens[0]    # COLUMNS: PCD v0.5's name
        if key not in _KEYS:
            _fail(source, f"header line {number}", f"unknown entry {key[:24]!r}; a PCD header has {', '.join(_KEYS)}")
        if key in entries:
            _fail(source, key, "given twice in the header")
        entries[key] = tokens[1:]
    return entries, pos


def _uints(source: str, key: str, values: list[str], least: int) -> list[int]:
    out = []
    for v in values:
        if not _UINT.fullmatch(v):
            _fail(source, key, f"{v[:24]!r} is not a whole number")
        if int(v) < least:
            _fail(source, key, f"must be at least {least}, got {v}")
        out.append(int(v))
    return out


def _one_uint(source: str, e: dict, key: str, least: int) -> int:
    if len(e[key]) != 1:
        _fail(source, key, f"needs one whole number, got {len(e[key])} values")
    return _uints(source, key, e[key], least)[0]


def _check_fields(source: str, e: dict) -> tuple[tuple, tuple, tuple, tuple]:
    fields = tuple(e["FIELDS"])
    if not fields:
        _fail(source, "FIELDS", "lists no fields")
    named = [f for f in fields if f != "_"]      # "_" marks padding in PCL and may repeat
    if len(set(named)) != len(named):
        _fail(source, "FIELDS", "a field name repeats")
    counts_given = e.get("COUNT", ["1"] * len(fields))
    for key, values in (("SIZE", e["SIZE"]), ("TYPE", e["TYPE"]), ("COUNT", counts_given)):
        if len(values) != len(fields):
            _fail(source, key, f"has {len(values)} entries for the {len(fields)} FIELDS")
    sizes = tuple(_uints(source, "SIZE", e["SIZE"], 1))
    counts = tuple(_uints(source, "COUNT", counts_given, 1))
    types = tuple(e["TYPE"])
    for name, t, s in zip(fields, types, sizes):
        if (t, s) not in _NUMPY_TYPES:
            _fail(source, "TYPE", f"field {name!r}: TYPE {t[:8]} SIZE {s} is not a PCD type "
                                  "(F with SIZE 4 or 8; I or U with SIZE 1, 2, 4 or 8)")
    for axis in "xyz":
        if axis not in fields:
            _fail(source, "FIELDS", f"has no {axis!r} field: {' '.join(fields)[:80]}")
        i = fields.index(axis)
        if types[i] != "F" or counts[i] != 1:
            _fail(source, "TYPE", f"field {axis!r} must be one floating-point value (TYPE F, COUNT 1)")
    return fields, sizes, types, counts


def parse_header(head: bytes, source: str) -> PcdHeader:
    """The checked header from the file's first bytes (at most HEADER_MAX_BYTES)."""
    e, offset = _header_entries(head, source)
    for key in _REQUIRED:
        if key not in e:
            _fail(source, key, "missing from the header")
    if e["VERSION"] not in ([v] for v in _VERSIONS):
        _fail(source, "VERSION", f"{' '.join(e['VERSION'])[:24]!r} is not a PCD version ({', '.join(_VERSIONS)})")
    fields, sizes, types, counts = _check_fields(source, e)
    width, height = _one_uint(source, e, "WIDTH", 1), _one_uint(source, e, "HEIGHT", 1)
    points = _one_uint(source, e, "POINTS", 1)
    if points != width * height:
        _fail(source, "POINTS", f"{points} is not WIDTH x HEIGHT = {width} x {height} = {width * height}")
    if "VIEWPOINT" in e:
        vp = e["VIEWPOINT"]
        try:
            ok = len(vp) == 7 and all(np.isfinite(float(v)) for v in vp)
        except ValueError:
            ok = False
        if not ok:
            _fail(source, "VIEWPOINT", "needs 7 numbers (tx ty tz qw qx qy qz)")
    if len(e["DATA"]) != 1 or e["DATA"][0] not in _DATA_KINDS:
        _fail(source, "DATA", f"{' '.join(e['DATA'])[:24]!r} is not one of {', '.join(_DATA_KINDS)}")
    return PcdHeader(fields, sizes, types, counts, width, height, points, e["DATA"][0], offset)


def _trailing(source: str, h: PcdHeader, payload_len: int, need: int) -> int:
    """Bytes after the data that PCL's writers leave (0, or zero padding to the page): else an error."""
    extra = payload_len - need
    what = f"POINTS {h.points} x {h.point_size} bytes a point" if h.data == "binary" else "the compressed block"
    if extra < 0:
        _fail(source, "DATA", f"truncated: {what} needs {need:,} bytes after the header, the file holds {payload_len:,}")
    if extra and not any(extra == page - h.data_offset for page in _PAGE_SIZES):
        _fail(source, "DATA", f"{extra:,} bytes more than {what} needs ({need:,}): POINTS, WIDTH or HEIGHT "
                              "understate the data")
    return extra


def _check_padding(source: str, f, extra: int) -> None:
    if extra and any(f.read(extra)):
        _fail(source, "DATA", f"the {extra:,} bytes after the data are not PCL's zero padding")


def _xyz(h: PcdHeader, column) -> np.ndarray:
    """(N, 3) float64 from `column(field index)` -> the N values of that field."""
    out = np.empty((h.points, 3), np.float64)
    for j, axis in enumerate("xyz"):
        out[:, j] = column(h.fields.index(axis))
    return out


def _read_binary(source: str, f, h: PcdHeader, payload_len: int) -> np.ndarray:
    need = h.points * h.point_size
    extra = _trailing(source, h, payload_len, need)
    buf = f.read(need)
    _check_padding(source, f, extra)
    dtype = np.dtype([(f"f{i}", _NUMPY_TYPES[(t, s)], (c,) if c > 1 else ())
                      for i, (t, s, c) in enumerate(zip(h.types, h.sizes, h.counts))])
    rec = np.frombuffer(buf, dtype=dtype, count=h.points)
    return _xyz(h, lambda i: rec[f"f{i}"])


def _read_compressed(source: str, f, h: PcdHeader, payload_len: int) -> np.ndarray:
    from perception.lzf import LzfError, lzf_decompress
    if payload_len < 8:
        _fail(source, "DATA", f"truncated: binary_compressed data starts with 8 bytes of sizes, the file holds {payload_len}")
    compressed, uncompressed = struct.unpack("<II", f.read(8))
    need = h.points * h.point_size
    if uncompressed != need:
        _fail(source, "DATA", f"the compressed block unpacks to {uncompressed:,} bytes, but POINTS {h.points} x "
                              f"{h.point_size} bytes a point is {need:,}")
    extra = _trailing(source, h, payload_len - 8, compressed)
    block = f.read(compressed)
    _check_padding(source, f, extra)
    try:
        raw = lzf_decompress(block, uncompressed)
    except LzfError as err:
        _fail(source, "DATA", f"the compressed block is corrupt: {err}")
    # binary_compressed stores each field for all points in turn (x x x ... y y y ...).
    starts = np.cumsum((0,) + tuple(h.points * s * c for s, c in zip(h.sizes, h.counts)))
    return _xyz(h, lambda i: np.frombuffer(raw, _NUMPY_TYPES[(h.types[i], h.sizes[i])], h.points, int(starts[i])))


def _read_ascii(source: str, f, h: PcdHeader, payload_len: int) -> np.ndarray:
    n_values = h.points * h.values_per_point
    if payload_len < _ASCII_MIN_CHARS_PER_VALUE * n_values - 1:
        _fail(source, "DATA", f"truncated: {h.points} rows of {h.values_per_point} values need at least "
                              f"{_ASCII_MIN_CHARS_PER_VALUE * n_values - 1:,} bytes, the file holds {payload_len:,}")
    if payload_len > _ASCII_MAX_CHARS_PER_VALUE * n_values:
        _fail(source, "DATA", f"{payload_len:,} bytes of ascii data is more than POINTS {h.points} rows of "
                              f"{h.values_per_point} values can take: POINTS, WIDTH or HEIGHT understate the data")
    # Parsed from the file in chunks, so that only the values are held (a decoded copy of the text
    # in a StringIO held 5.5 times the file: 634 MB for 2 M points; this, 78 MB).
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")     # "input contained no data": the row count says it below
        try:
            vals = np.loadtxt(f, dtype=np.float64, ndmin=2, comments=None, encoding="ascii")
        except UnicodeDecodeError:
            _fail(source, "DATA", "ascii data holds a non-ASCII byte")
        except ValueError as err:
            _fail(source, "DATA", f"ascii data: {str(err).split(';')[0].strip()[:160]}")
    rows, cols = vals.shape
    if rows != h.points:
        _fail(source, "DATA", f"{rows} rows of ascii data, but POINTS says {h.points}")
    if cols != h.values_per_point:
        _fail(source, "DATA", f"ascii rows hold {cols} values, but FIELDS and COUNT give {h.values_per_point}")
    first = np.cumsum((0,) + h.counts)
    with np.errstate(over="ignore", invalid="ignore"):    # beyond float32: inf, refused by checked_points
        return _xyz(h, lambda i: vals[:, first[i]].astype(_NUMPY_TYPES[(h.types[i], h.sizes[i])]))


def _memory_needed(h: PcdHeader, payload_len: int) -> int:
    """Bytes the reader holds at once for this file's data (x, y, z as float64 come on top)."""
    if h.data == "ascii":
        return _ASCII_PARSE_BYTES_PER_VALUE * h.points * h.values_per_point
    if h.data == "binary_compressed":     # the compressed block, the unpacked data and its growth
        return payload_len + h.points * h.point_size * 9 // 8
    return h.points * h.point_size


def read_pcd(path: Path, file_size: int) -> tuple[np.ndarray, tuple[int, int]]:
    """(x, y, z as (N, 3) float64, (WIDTH, HEIGHT)); CloudFileError naming the entry at fault."""
    source = str(path)
    with open(path, "rb") as f:
        h = parse_header(f.read(HEADER_MAX_BYTES), source)
        payload_len = file_size - h.data_offset
        check_budget(source, "POINTS", h.points, _memory_needed(h, payload_len))
        f.seek(h.data_offset)
        reader = {"ascii": _read_ascii, "binary": _read_binary, "binary_compressed": _read_compressed}[h.data]
        return reader(source, f, h, payload_len), (h.width, h.height)

