"""Point clouds from files (.pcd, .ply via open3d) and the checks every cloud passes before perception.

Organised clouds (a PCD with HEIGHT > 1) keep their (H, W, 3) image layout with NaN where the
sensor saw nothing: the layout is what lets perception reason about camera rays.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from common.errors import InputError

SUPPORTED_SUFFIXES = (".pcd", ".ply")
# open3d needs a few hundred bytes per point; far beyond a depth camera's frame is a mistake.
MAX_FILE_BYTES = 2 * 1024 ** 3


@dataclass(frozen=True)
class Cloud:
    """Points in the camera optical frame: (H, W, 3) organised or (N, 3); NaN marks no return."""

    points: np.ndarray
    source: str

    @property
    def organised(self) -> bool:
        return self.points.ndim == 3


@contextlib.contextmanager
def _captured_native_output():
    """open3d's readers (RPly, the PCD parser) print straight to the C streams; keep that off the
    user's terminal and hand it back so an error message can quote it."""
    captured: list[str] = []
    with tempfile.TemporaryFile(mode="w+b") as tmp:
        saved = [os.dup(1), os.dup(2)]
        try:
            os.dup2(tmp.fileno(), 1)
            os.dup2(tmp.fileno(), 2)
            yield captured
        finally:
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            for fd in saved:
                os.close(fd)
            tmp.seek(0)
            captured.append(tmp.read(4000).decode("utf-8", "replace"))


def _pcd_layout(path: Path) -> tuple[int, int] | None:
    """(width, height) from a PCD header, or None when the header is unreadable."""
    width = height = None
    try:
        with open(path, "rb") as f:
            for _ in range(30):
                line = f.readline(512)
                if not line:
                    break
                parts = line.decode("ascii", "replace").split()
                if not parts:
                    continue
                key = parts[0].upper()
                if key == "WIDTH" and len(parts) > 1 and parts[1].isdigit():
                    width = int(parts[1])
                elif key == "HEIGHT" and len(parts) > 1 and parts[1].isdigit():
                    height = int(parts[1])
                elif key == "DATA":
                    break
    except OSError:
        return None
    return (width, height) if width and height else None


def read_cloud(path: str | Path) -> Cloud:
    """Read a .pcd or .ply point cloud. Raises InputError with the reason and the fix."""
    p = Path(path)
    if not p.exists():
        raise InputError(f"{p}: file not found")
    if p.is_dir():
        raise InputError(f"{p}: is a directory; give a .pcd or .ply file")
    suffix = p.suffix.lower()
    if suffix not in SUPPORTED_SUFFIXES:
        raise InputError(f"{p}: unsupported file type '{p.suffix or '(none)'}'; give a .pcd or .ply point cloud")
    size = p.stat().st_size
    if size == 0:
        raise InputError(f"{p}: the file is empty")
    if size > MAX_FILE_BYTES:
        raise InputError(f"{p}: {size / 1e9:.1f} GB is too large for one depth frame; crop or downsample it first")
    import open3d as o3d
    o3d.utility.set_verbosity_level(o3d.utility.VerbosityLevel.Error)
    with _captured_native_output() as out:
        try:
            pcd = o3d.io.read_point_cloud(str(p), remove_nan_points=False, remove_infinite_points=False)
            pts = np.asarray(pcd.points, dtype=np.float64).copy()
        except (RuntimeError, ValueError, MemoryError) as e:
            pts, err = None, str(e)
        else:
            err = ""
    if pts is None or len(pts) == 0:
        detail = (err or (out[0].strip().splitlines() or [""])[0]).strip()
        raise InputError(f"{p}: no points could be read (corrupt or not a {suffix[1:].upper()} point cloud)"
                         + (f": {detail}" if detail else ""))
    if suffix == ".pcd":
        layout = _pcd_layout(p)
        if layout and layout[1] > 1 and layout[0] * layout[1] == len(pts):
            pts = pts.reshape(layout[1], layout[0], 3)
    return Cloud(validate_points(pts, str(p)), str(p))


def validate_points(points, source: str = "points", min_valid: int = 3) -> np.ndarray:
    """See `checked_points`; returns only the array."""
    return checked_points(points, source, min_valid)[0]


def checked_points(points, source: str = "points", min_valid: int = 3) -> tuple[np.ndarray, int]:
    """Check a cloud's shape, type and values: (the cloud as floats in the same layout, finite points).

    Accepted: (N, 3) or (H, W, 3) real numbers, NaN for no return. Refused with InputError: other
    shapes, non-numeric data, infinite values, and clouds with fewer than `min_valid` finite points."""
    if isinstance(points, np.ndarray):
        arr = points
    else:
        try:
            arr = np.asarray(points)
        except (ValueError, TypeError) as e:
            raise InputError(f"{source}: not an array of points ({e})") from None
    if arr.dtype.kind not in "fiu":
        raise InputError(f"{source}: points must be real numbers, got dtype {arr.dtype}")
    if not ((arr.ndim == 2 and arr.shape[1] == 3) or (arr.ndim == 3 and arr.shape[2] == 3)):
        raise InputError(f"{source}: points must have shape (N, 3) or (H, W, 3), got {arr.shape}")
    if arr.size == 0:
        raise InputError(f"{source}: the cloud holds no points")
    if arr.dtype.kind != "f":  # float32 sensor data stays float32: converting a full frame costs milliseconds
        arr = arr.astype(np.float64)
    flat = arr.reshape(-1, 3)
    with np.errstate(over="ignore", invalid="ignore"):
        total = flat[:, 0] + flat[:, 1]   # one pass over a full frame; a non-finite sum flags the row
        total += flat[:, 2]
    finite = np.isfinite(total)
    if not finite.all():   # huge but finite values overflow the sum: decide those rows exactly
        rows = np.flatnonzero(~finite)
        finite[rows] = np.isfinite(flat[rows]).all(axis=1)
    n_valid = int(np.count_nonzero(finite))
    if n_valid < len(flat):
        n_inf = int(np.isinf(flat[~finite]).any(axis=1).sum())
        if n_inf:
            raise InputError(f"{source}: {n_inf} points have infinite coordinates; mark missing returns as NaN")
    if n_valid == 0:
        raise InputError(f"{source}: every point is NaN (the sensor returned nothing)")
    if n_valid < min_valid:
        raise InputError(f"{source}: only {n_valid} valid points; at least {min_valid} are needed")
    return arr, n_valid
