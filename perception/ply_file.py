"""PLY files, read by our own parser: the header's elements and properties are checked, and checked
against the data actually present, before the vertices are used.

The format is Greg Turk's (http://paulbourke.net/dataformats/ply/): a text header of `element`
and `property` lines, then the elements' rows in order, as text or as little- or big-endian
binary. open3d's reader (RPly) prints "Read PLY failed" on a truncated file and still hands back
the points it allocated, uninitialised.
"""

from __future__ import annotations

import itertools
import re
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from common.errors import CloudFileError
from perception.validate_cloud import check_budget

# A PLY header is a few lines (open3d writes about 130 bytes); 64 KiB allows long comments and keeps
# a file without end_header from being read whole.
HEADER_MAX_BYTES = 65536
_TYPES = {"char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1", "short": "i2", "int16": "i2",
          "ushort": "u2", "uint16": "u2", "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4",
          "float": "f4", "float32": "f4", "double": "f8", "float64": "f8"}
_ENDIAN = {"ascii": "", "binary_little_endian": "<", "binary_big_endian": ">"}
_UINT = re.compile(r"[0-9]{1,12}")   # up to 12 digits: more than any count a file could hold
# Rows of an element whose lists vary in length are walked one by one (measured: 0.8 s a million
# rows); a mesh of 1 M vertices has about 2 M triangles. Lists all of one length are checked at once.
MAX_LIST_ROWS = 2_000_000
# Ascii data is parsed row by row: what is held is np.loadtxt's float64 vertex values and their
# growth while parsing (16 B a value; measured: 2 M points, a 116 MB file, peaked at 78 MB).
_ASCII_BYTES_PER_VALUE = 16
# Past the last row only whitespace may follow; this much of it is looked at (a longer tail of
# blanks is no PLY writer's).
_TRAILING_CHECK_BYTES = 1 << 20


@dataclass(frozen=True)
class Prop:
    name: str
    type: str                  # numpy type code without byte order, e.g. "f4"
    list_count: str | None     # numpy type of a list's length; None for a scalar


@dataclass(frozen=True)
class Element:
    name: str
    count: int
    props: tuple[Prop, ...]

    @property
    def has_lists(self) -> bool:
        return any(p.list_count for p in self.props)

    def dtype(self, endian: str) -> np.dtype:
        return np.dtype([(p.name, endian + p.type) for p in self.props])


@dataclass(frozen=True)
class PlyHeader:
    fmt: str
    elements: tuple[Element, ...]
    data_offset: int


def _fail(source: str, field: str, problem: str):
    raise CloudFileError(source, field, problem)


def _property(source: str, el_name: str, tokens: list[str]) -> Prop:
    where = f"element {el_name}"
    if tokens[1:2] == ["list"]:
        if len(tokens) != 5:
            _fail(source, where, "a list property needs 'property list COUNT_TYPE ITEM_TYPE NAME'")
        ct, it, name = tokens[2], tokens[3], tokens[4]
        if ct not in _TYPES or _TYPES[ct][0] not in "iu" or it not in _TYPES:
            _fail(source, where, f"property {name!r}: list of {it[:12]!r} counted by {ct[:12]!r} is not a PLY list type")
        return Prop(name, _TYPES[it], _TYPES[ct])
    if len(tokens) != 3 or tokens[1] not in _TYPES:
        _fail(source, where, f"{' '.join(tokens)[:60]!r} is not 'property TYPE NAME' with a PLY type")
    return Prop(tokens[2], _TYPES[tokens[1]], None)


def _header_lines(head: bytes, source: str):
    """(line number, tokens) of each header line after 'ply'; then the data offset, returned."""
    if not (head.startswith(b"ply\n") or head.startswith(b"ply\r\n")):
        _fail(source, "ply", "the file does not start with the line 'ply' (not a PLY file)")
    pos, number = head.index(b"\n") + 1, 1
    while True:
        end = head.find(b"\n", pos)
        if end < 0:
            _fail(source, "end_header", "no end_header line ends the header (a truncated file, or not a PLY file)")
        raw, pos, number = head[pos:end], end + 1, number + 1
        try:
            tokens = raw.decode("ascii").split()
        except UnicodeDecodeError:
            _fail(source, f"header line {number}", "is not ASCII text")
        if tokens == ["end_header"]:
            return pos
        yield number, tokens


def parse_header(head: bytes, source: str) -> PlyHeader:
    fmt, elements = None, []
    lines = _header_lines(head, source)
    while True:
        try:
            number, tokens = next(lines)
        except StopIteration as stop:
            offset = stop.value
            break
        key = tokens[0] if tokens else ""
        if key in ("comment", "obj_info"):
            continue
        if key == "format":
            if fmt is not None or elements:
                _fail(source, "format", "must come once, before the elements")
            if len(tokens) != 3 or tokens[1] not in _ENDIAN or tokens[2] != "1.0":
                _fail(source, "format", f"{' '.join(tokens[1:])[:40]!r} is not ascii, binary_little_endian or "
                                        "binary_big_endian, version 1.0")
            fmt = tokens[1]
        elif key == "element":
            if len(tokens) != 3 or not _UINT.fullmatch(tokens[2]):
                _fail(source, f"header line {number}", "needs 'element NAME COUNT' with a whole-number count")
            if any(e[0] == tokens[1] for e in elements):
                _fail(source, f"element {tokens[1]}", "given twice")
            elements.append((tokens[1], int(tokens[2]), []))
        elif key == "property":
            if not elements:
                _fail(source, f"header line {number}", "a property before any element")
            prop = _property(source, elements[-1][0], tokens)
            if any(p.name == prop.name for p in elements[-1][2]):
                _fail(source, f"element {elements[-1][0]}", f"property {prop.name!r} given twice")
            elements[-1][2].append(prop)
        else:
            _fail(source, f"header line {number}", f"unknown keyword {key[:24]!r}")
    if fmt is None:
        _fail(source, "format", "missing from the header")
    h = PlyHeader(fmt, tuple(Element(n, c, tuple(p)) for n, c, p in elements), offset)
    _check_vertex(source, h)
    return h


def _check_vertex(source: str, h: PlyHeader) -> None:
    for el in h.elements:
        if not el.props:
            _fail(source, f"element {el.name}", "has no properties")
    vertex = next((e for e in h.elements if e.name == "vertex"), None)
    if vertex is None:
        _fail(source, "element vertex", "missing: a point cloud's points are its vertices")
    if vertex.count == 0:
        _fail(source, "element vertex", "the cloud holds no points (count 0)")
    if vertex.has_lists:
        _fail(source, "element vertex", "list properties in the vertex element are not supported")
    for axis in "xyz":
        p = next((q for q in vertex.props if q.name == axis), None)
        if p is None or p.type not in ("f4", "f8"):
            _fail(source, "element vertex", f"needs a property {axis!r} of type float or double")


def _list_rows_size(source: str, el: Element, buf, start: int, endian: str) -> int:
    """Bytes the rows of an element with list properties take in binary data."""
    sizes = [np.dtype(p.type).itemsize for p in el.props]
    counts, pos = [], start
    for p, size in zip(el.props, sizes):      # the first row fixes the lists' lengths for the fast path
        if p.list_count is None:
            pos += size
            continue
        cdt = np.dtype(endian + p.list_count)
        if pos + cdt.itemsize > len(buf):
            _fail(source, f"element {el.name}", "truncated: the data ends in its first row")
        counts.append((pos - start, cdt, int(np.frombuffer(buf, cdt, 1, pos)[0])))
        pos += cdt.itemsize + max(counts[-1][2], 0) * size
    row = pos - start
    if start + el.count * row <= len(buf) and all(n >= 0 for _, _, n in counts):
        block = np.frombuffer(buf, np.uint8, el.count * row, start).reshape(el.count, row)
        if all((block[:, o:o + cdt.itemsize].copy().view(cdt).ravel() == n).all() for o, cdt, n in counts):
            return el.count * row               # every list as long as the first row's
    if el.count > MAX_LIST_ROWS:
        _fail(source, f"element {el.name}", f"{el.count:,} rows whose lists vary in length; at most "
                                            f"{MAX_LIST_ROWS:,} are checked")
    # (count bytes or 0 for a scalar, item or scalar size, signed count): plain ints for the loop.
    props = [(np.dtype(p.list_count).itemsize if p.list_count else 0, size, (p.list_count or "u")[0] == "i")
             for p, size in zip(el.props, sizes)]
    order = "big" if endian == ">" else "little"
    pos, end = start, len(buf)
    for r in range(el.count):
        for csize, size, signed in props:
            if not csize:
                pos += size
                continue
            if pos + csize > end:
                _fail(source, f"element {el.name}", f"truncated: the data ends in row {r} of {el.count}")
            n = int.from_bytes(buf[pos:pos + csize], order, signed=signed)
            if n < 0:
                _fail(source, f"element {el.name}", f"row {r}: a list has a negative length")
            pos += csize + n * size
        if pos > end:
            _fail(source, f"element {el.name}", f"truncated: the data ends in row {r} of {el.count}")
    return pos - start


def _read_binary(source: str, f, h: PlyHeader, payload_len: int) -> np.ndarray:
    endian = _ENDIAN[h.fmt]
    fixed = sum(e.count * e.dtype(endian).itemsize for e in h.elements if not e.has_lists)
    if not any(e.has_lists for e in h.elements) and fixed != payload_len:
        _fail(source, "end_header", f"{payload_len - fixed:,} bytes more data than the elements take ({fixed:,})")
    buf = f.read(payload_len)
    pos, vertex_at = 0, 0
    for el in h.elements:
        vertex_at = pos if el.name == "vertex" else vertex_at
        size = _list_rows_size(source, el, buf, pos, endian) if el.has_lists else el.count * el.dtype(endian).itemsize
        if pos + size > len(buf):
            _fail(source, f"element {el.name}", f"truncated: its {el.count:,} rows end past the end of the file")
        pos += size
    if pos != len(buf):
        _fail(source, "end_header", f"{len(buf) - pos:,} bytes more data than the elements take ({pos:,})")
    vertex = next(e for e in h.elements if e.name == "vertex")
    rec = np.frombuffer(buf, vertex.dtype(endian), vertex.count, vertex_at)
    return np.stack([rec[a].astype(np.float64) for a in "xyz"], axis=1)


def _ascii_row_ok(el: Element, tokens: list[str]) -> bool:
    at = 0
    for p in el.props:
        if p.list_count is None:
            at += 1
            continue
        if at >= len(tokens) or not _UINT.fullmatch(tokens[at]):
            return False
        at += 1 + int(tokens[at])
    return at == len(tokens)


def _read_ascii(source: str, f, h: PlyHeader, payload_len: int) -> np.ndarray:
    """Row by row from the file, so that only the vertices' values are held (np.loadtxt on a list of
    lines held 4.5 times the file: the text, its decoded copy and a string per line)."""
    xyz = None
    for el in h.elements:
        rows = (line.decode("ascii") for line in itertools.islice(f, el.count))
        try:
            if el.name == "vertex":
                xyz = _ascii_vertices(source, el, rows)
                continue
            if el.count > MAX_LIST_ROWS:
                _fail(source, f"element {el.name}", f"{el.count:,} rows; at most {MAX_LIST_ROWS:,} are checked")
            n = 0
            for n, line in enumerate(rows, 1):
                if not _ascii_row_ok(el, line.split()):
                    _fail(source, f"element {el.name}", f"row {n - 1}: does not hold the values its properties give")
            if n != el.count:
                _fail(source, f"element {el.name}", f"truncated: {n:,} of its {el.count:,} rows are in the file")
        except UnicodeDecodeError:
            _fail(source, f"element {el.name}", "ascii data holds a non-ASCII byte")
    if f.read(_TRAILING_CHECK_BYTES).strip():       # whitespace after the last row is no row
        _fail(source, "end_header", "the file holds more rows than its elements")
    return xyz


def _ascii_vertices(source: str, el: Element, rows) -> np.ndarray:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")     # "input contained no data": the row count says it below
        try:
            vals = np.loadtxt(rows, dtype=np.float64, ndmin=2, comments=None)
        except ValueError as err:
            _fail(source, "element vertex", f"ascii data: {str(err).split(';')[0].strip()[:160]}")
    if vals.shape != (el.count, len(el.props)):
        _fail(source, "element vertex", f"{vals.shape[0]} rows of {vals.shape[1]} values, but the header gives "
                                        f"{el.count} rows of {len(el.props)}")
    names = [p.name for p in el.props]
    with np.errstate(over="ignore", invalid="ignore"):    # the declared type's precision, as in binary
        return np.stack([vals[:, names.index(a)].astype(el.props[names.index(a)].type).astype(np.float64)
                         for a in "xyz"], axis=1)


def _check_enough_data(source: str, h: PlyHeader, payload_len: int) -> None:
    """Before anything is read: the file holds at least what the header's elements need (in ascii,
    a value and a line end a row; in binary, the fixed-size rows and each list's length)."""
    if h.fmt == "ascii":
        least = 2 * sum(e.count for e in h.elements) - 1
    else:
        least = sum(e.count * sum(np.dtype(p.list_count or p.type).itemsize for p in e.props) for e in h.elements)
    if least > payload_len:
        _fail(source, "end_header", f"truncated: the elements need at least {least:,} bytes of data, "
                                    f"the file holds {payload_len:,}")


def _memory_needed(h: PlyHeader, payload_len: int) -> int:
    if h.fmt != "ascii":
        return payload_len                   # binary data is read whole
    vertex = next(e for e in h.elements if e.name == "vertex")
    return _ASCII_BYTES_PER_VALUE * vertex.count * len(vertex.props)


def read_ply(path: Path, file_size: int) -> np.ndarray:
    """The vertices' x, y, z as (N, 3) float64; CloudFileError naming the element at fault."""
    source = str(path)
    with open(path, "rb") as f:
        h = parse_header(f.read(HEADER_MAX_BYTES), source)
        vertex = next(e for e in h.elements if e.name == "vertex")
        payload_len = file_size - h.data_offset
        check_budget(source, "element vertex", vertex.count, _memory_needed(h, payload_len))
        _check_enough_data(source, h, payload_len)
        f.seek(h.data_offset)
        return (_read_ascii if h.fmt == "ascii" else _read_binary)(source, f, h, payload_len)
