"""PCD and PLY files of known content, written byte by byte (not through open3d), for the reader's
tests: every header line can be set, dropped or made to lie."""

from __future__ import annotations

import numpy as np


def lzf_literals(data: bytes) -> bytes:
    """A valid LZF stream of `data` made of literal runs only (32 bytes at most each)."""
    out = bytearray()
    for i in range(0, len(data), 32):
        chunk = data[i:i + 32]
        out.append(len(chunk) - 1)
        out += chunk
    return bytes(out)


def pcd_header(points: int, width: int | None = None, height: int = 1, data: str = "binary",
               fields=("x", "y", "z"), sizes=(4, 4, 4), types=("F", "F", "F"), counts=(1, 1, 1),
               drop=(), replace: dict | None = None) -> bytes:
    """A PCD v0.7 header; `drop` removes entries, `replace` maps an entry to the text after its key."""
    lines = {"VERSION": "0.7", "FIELDS": " ".join(fields), "SIZE": " ".join(map(str, sizes)),
             "TYPE": " ".join(types), "COUNT": " ".join(map(str, counts)),
             "WIDTH": str(points if width is None else width), "HEIGHT": str(height),
             "VIEWPOINT": "0 0 0 1 0 0 0", "POINTS": str(points), "DATA": data}
    lines.update(replace or {})
    text = "# .PCD v0.7 - Point Cloud Data file format\n"
    text += "".join(f"{k} {v}\n" for k, v in lines.items() if k not in drop)
    return text.encode()


def pcd_bytes(xyz: np.ndarray, data: str = "binary", height: int = 1, rgba: bool = False, **header) -> bytes:
    """A whole PCD file holding `xyz` (N, 3) (float32), optionally with a packed rgba U4 field."""
    xyz = np.asarray(xyz, np.float32).reshape(-1, 3)
    n = len(xyz)
    fields, sizes, types, counts = ("x", "y", "z"), (4, 4, 4), ("F", "F", "F"), (1, 1, 1)
    cols = [xyz[:, 0], xyz[:, 1], xyz[:, 2]]
    if rgba:
        fields, sizes, types, counts = fields + ("rgba",), sizes + (4,), types + ("U",), counts + (1,)
        cols.append(np.arange(n, dtype=np.uint32) * 65793)
    head = pcd_header(n, n // height, height, data, fields, sizes, types, counts, **header)
    if data == "ascii":
        body = "".join(" ".join(repr(float(c[i])) if c.dtype.kind == "f" else str(int(c[i])) for c in cols) + "\n"
                       for i in range(n)).encode()
        return head + body
    if data == "binary":
        rec = np.empty(n, dtype=[(f, "<f4" if t == "F" else "<u4") for f, t in zip(fields, types)])
        for f, c in zip(fields, cols):
            rec[f] = c
        return head + rec.tobytes()
    planar = b"".join(np.ascontiguousarray(c).astype("<u4" if c.dtype.kind == "u" else "<f4").tobytes() for c in cols)
    block = lzf_literals(planar)
    return head + np.array([len(block), len(planar)], "<u4").tobytes() + block


def ply_bytes(xyz: np.ndarray, fmt: str = "binary_little_endian", faces=None, vertex_type: str = "float",
              header_extra: str = "") -> bytes:
    """A PLY file of the vertices `xyz` and optional `faces` (lists of vertex indices, uchar-counted)."""
    xyz = np.asarray(xyz, np.float64).reshape(-1, 3)
    head = (f"ply\nformat {fmt} 1.0\ncomment made by tests/perception/cloud_files.py\n"
            f"element vertex {len(xyz)}\n" + "".join(f"property {vertex_type} {a}\n" for a in "xyz"))
    if faces is not None:
        head += f"element face {len(faces)}\nproperty list uchar int vertex_indices\n"
    head = (head + header_extra + "end_header\n").encode()
    if fmt == "ascii":
        body = "".join(f"{x!r} {y!r} {z!r}\n" for x, y, z in xyz.tolist())
        body += "".join(f"{len(f)} {' '.join(map(str, f))}\n" for f in faces or [])
        return head + body.encode()
    e = "<" if fmt == "binary_little_endian" else ">"
    parts = [xyz.astype(e + ("f4" if vertex_type == "float" else "f8")).tobytes()]
    parts += [bytes([len(f)]) + np.asarray(f, e + "i4").tobytes() for f in faces or []]
    return head + b"".join(parts)


def plane_grid(height: int, width: int, depth_m: float = 2.0) -> np.ndarray:
    """(height, width, 3) points of a wall `depth_m` ahead, on the rays of a 60 deg pinhole camera."""
    f = width / 2 / np.tan(np.radians(30))
    v, u = np.mgrid[0:height, 0:width].astype(float)
    x = (u - width / 2) / f * depth_m
    y = (v - height / 2) / f * depth_m
    return np.stack([x, y, np.full_like(x, depth_m)], axis=2)
