"""Point clouds from files (.pcd, .ply) and the checks every cloud passes before perception.

Files are read by the project's own parsers (perception/pcd_file.py, perception/ply_file.py):
every header entry is checked against the data present, and the memory a file would take is
checked against a stated cap before its data is read (perception/validate_cloud.py). open3d's
readers are not used: they trust the header, and on a truncated file return uninitialised memory.

Organised clouds (a PCD with HEIGHT > 1) keep their (H, W, 3) image layout with NaN where the
sensor saw nothing: the layout is what lets perception reason about camera rays.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from common.errors import InputError
from perception.validate_cloud import MAX_POINTS, READ_BUDGET_BYTES, check_image_layout

SUPPORTED_SUFFIXES = (".pcd", ".ply")
# Larger than any file the memory cap lets through (MAX_POINTS rows of ascii text at most ~64 bytes
# a value would pass it, but the budget refuses those first): refuse without opening the file.
MAX_FILE_BYTES = 2 * 1024 ** 3


@dataclass(frozen=True)
class Cloud:
    """Points in the camera optical frame: (H, W, 3) organised or (N, 3); NaN marks no return."""

    points: np.ndarray
    source: str

    @property
    def organised(self) -> bool:
        return self.points.ndim == 3


def read_cloud(path: str | Path) -> Cloud:
    """Read a .pcd or .ply point cloud. Raises InputError (CloudFileError for a file that is not what
    it says: `file: field: problem`) with the reason and the fix."""
    p = Path(path)
    if not p.exists():
        raise InputError(f"{p}: file not found")
    if p.is_dir():
        raise InputError(f"{p}: is a directory; give a .pcd or .ply file")
    suffix = p.suffix.lower()
    if suffix not in SUPPORTED_SUFFIXES:
        raise InputError(f"{p}: unsupported file type '{p.suffix or '(none)'}'; give a .pcd or .ply point cloud")
    try:
        size = p.stat().st_size
        if size == 0:
            raise InputError(f"{p}: the file is empty")
        if size > MAX_FILE_BYTES:
            raise InputError(f"{p}: {size / 1e9:.1f} GB is too large for one depth frame (at most {MAX_POINTS:,} "
                             f"points in {READ_BUDGET_BYTES / 1e9:.1f} GB); crop or downsample it first")
        if suffix == ".pcd":
            from perception.pcd_file import read_pcd
            pts, (width, height) = read_pcd(p, size)
            if height > 1:
                pts = pts.reshape(height, width, 3)
                check_image_layout(pts, str(p))
        else:
            from perception.ply_file import read_ply
            pts = read_ply(p, size)
    except OSError as e:
        raise InputError(f"{p}: cannot read the file ({e.strerror or e})") from None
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
