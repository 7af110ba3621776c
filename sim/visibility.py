"""How much of a box's volume a depth camera saw: sample the box, project, compare with the depth.

A sample point counts as observed when it projects into the image, its depth along the optical
axis lies within the sensor's range, and the rendered depth on its pixel is at least the
sample's own depth minus a small tolerance: the ray reached the sample (or went past it)
without hitting anything in front of it. A pixel without a return (NaN) tells nothing, so its
samples are not observed. Pure numpy on plain arrays: a depth image, the camera pose and the
intrinsics.
"""

from __future__ import annotations

import numpy as np

from common.errors import InputError
from common.geometry import Pose2D
from sim.camera import TINY_PIXEL_OFFSET_U, TINY_PIXEL_OFFSET_V

# Where the ray of column 0 / row 0 crosses the image plane, in pixel coordinates. The default is
# the convention of the depth images this project renders (sim.camera); (0.5, 0.5) is the usual one.
DEFAULT_PIXEL_OFFSET = (TINY_PIXEL_OFFSET_U, TINY_PIXEL_OFFSET_V)


def box_samples(location: Pose2D, width_m: float, depth_m: float, height_m: float,
                counts: tuple[int, int, int] = (12, 8, 8)) -> np.ndarray:
    """(N,3) world points at the centres of a regular grid of cells filling the box whose outer face
    is centred on `location` (counts: along the face, inward along the heading, upward from the floor)."""
    na, nd, nz = (int(c) for c in counts)
    if min(na, nd, nz) < 1:
        raise InputError(f"box_samples: counts must be positive, got {counts}")
    a = (np.arange(na) + 0.5) / na * width_m - width_m / 2.0
    d = (np.arange(nd) + 0.5) / nd * depth_m
    z = (np.arange(nz) + 0.5) / nz * height_m
    A, D, Z = np.meshgrid(a, d, z, indexing="ij")
    h = location.heading
    left = np.array([-h[1], h[0]])
    xy = location.xy + D.reshape(-1, 1) * h + A.reshape(-1, 1) * left
    return np.column_stack([xy, Z.reshape(-1)])


def observed_mask(points_world: np.ndarray, depth_m: np.ndarray, T_world_camera: np.ndarray,
                  intrinsics, min_range_m: float, max_range_m: float, tol_m: float,
                  pixel_offset: tuple[float, float] = DEFAULT_PIXEL_OFFSET) -> np.ndarray:
    """(N,) bool: which world points the depth image saw (see the module notes)."""
    P = np.asarray(points_world, float).reshape(-1, 3)
    D = np.asarray(depth_m)
    T = np.asarray(T_world_camera, float)
    if D.ndim != 2:
        raise InputError(f"visibility: depth must be a 2-D image, got shape {D.shape}")
    if T.shape != (4, 4):
        raise InputError(f"visibility: T_world_camera must be 4x4, got shape {T.shape}")
    fx, fy, cx, cy = (float(v) for v in intrinsics)
    R, t = T[:3, :3], T[:3, 3]
    C = (P - t) @ R                                   # world -> optical: R^T (p - t), row-wise
    z = C[:, 2]
    ok = (z >= min_range_m) & (z <= max_range_m)
    with np.errstate(divide="ignore", invalid="ignore"):
        u = fx * C[:, 0] / z + cx
        v = fy * C[:, 1] / z + cy
    col = np.rint(u - pixel_offset[0])
    row = np.rint(v - pixel_offset[1])
    H, W = D.shape
    ok &= np.isfinite(col) & np.isfinite(row) & (col >= 0) & (col < W) & (row >= 0) & (row < H)
    out = np.zeros(len(P), bool)
    idx = np.flatnonzero(ok)
    seen = D[row[idx].astype(int), col[idx].astype(int)]
    out[idx] = np.isfinite(seen) & (seen >= z[idx] - tol_m)
    return out


def observed_fraction(points_world: np.ndarray, *args, **kwargs) -> float:
    """Fraction of `points_world` that the depth image saw; arguments as `observed_mask`."""
    m = observed_mask(points_world, *args, **kwargs)
    return float(m.mean()) if m.size else 0.0
