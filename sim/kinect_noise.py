"""Kinect v1 depth errors applied to a noise-free depth image.

The model (numbers in config/camera.yaml):
- no return at grazing incidence: where the angle between the viewing ray and the surface normal
  exceeds `grazing_max_deg` (the projected speckle pattern smears out);
- optional lateral noise: each pixel reports the depth of a neighbour offset by a Gaussian of
  `lateral_noise_px` pixels (rounded to whole pixels);
- axial Gaussian noise with sigma = noise_coeff * z^2 (Khoshelham & Elberink 2012);
- disparity quantisation: depth comes from disparity d = f b / z measured in steps of
  `disparity_step_px`, so depths snap to f b / (k step) for whole k;
- no return outside [min_range_m, max_range_m] of the measured depth.

Every random draw has the image's shape whatever its content, so one seed and one config give
one image.
"""

from __future__ import annotations

import numpy as np

from common.errors import InputError
from common.robot import CameraConfig
from sim.camera import backproject


def _intrinsics_for(depth_m: np.ndarray, cam: CameraConfig):
    H, W = depth_m.shape
    return cam.at_resolution(W, H).intrinsics


def _one_sided_tangents(X, Y, Z, axis: int):
    """Tangent (tx, ty, tz) along image `axis`, from the neighbour on the side whose depth is closer.

    At a depth jump a central difference would mix two surfaces; picking the smaller one-sided
    step keeps each edge pixel's normal on its own surface."""
    pad = ((0, 0), (1, 1)) if axis == 1 else ((1, 1), (0, 0))
    D = [np.pad(np.diff(C, axis=axis), pad, constant_values=np.nan) for C in (X, Y, Z)]
    n = Z.shape[axis]
    fwd = (slice(None), slice(1, n + 1)) if axis == 1 else (slice(1, n + 1), slice(None))
    bwd = (slice(None), slice(0, n)) if axis == 1 else (slice(0, n), slice(None))
    fz, bz = np.abs(D[2][fwd]), np.abs(D[2][bwd])
    use_bwd = np.isnan(fz) | (bz < fz)
    return [np.where(use_bwd, d[bwd], d[fwd]) for d in D]


def _cos_incidence(depth_m: np.ndarray, cam: CameraConfig) -> np.ndarray:
    """(H,W) |cos| of the angle between each viewing ray and the surface normal from the depth image."""
    P = backproject(depth_m, _intrinsics_for(depth_m, cam))
    X, Y, Z = P[..., 0], P[..., 1], P[..., 2]
    ax, ay, az = _one_sided_tangents(X, Y, Z, 1)
    bx, by, bz = _one_sided_tangents(X, Y, Z, 0)
    nx, ny, nz = ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.abs(nx * X + ny * Y + nz * Z) / np.sqrt((nx * nx + ny * ny + nz * nz) * (X * X + Y * Y + Z * Z))


def incidence_deg(depth_m: np.ndarray, cam: CameraConfig) -> np.ndarray:
    """(H,W) angle in degrees between each pixel's viewing ray and the surface normal estimated
    from the depth image; NaN where there is no return or no valid neighbour to estimate it from."""
    return np.degrees(np.arccos(np.clip(_cos_incidence(_check(depth_m), cam), 0.0, 1.0)))


def _grazing(depth_m: np.ndarray, cam: CameraConfig) -> np.ndarray:
    """(H,W) bool: incidence beyond `grazing_max_deg` (False where it cannot be estimated)."""
    with np.errstate(invalid="ignore"):
        return _cos_incidence(depth_m, cam) < np.float32(np.cos(np.radians(cam.grazing_max_deg)))


def quantise_depth(depth_m: np.ndarray, cam: CameraConfig) -> np.ndarray:
    """Snap depths to the disparity lattice z = f b / (k * step); unchanged when the step is 0."""
    z = np.asarray(depth_m, np.float64)
    if cam.disparity_step_px <= 0:
        return z.copy()
    fb = cam.focal_ir_px * cam.baseline_m
    with np.errstate(invalid="ignore", divide="ignore"):
        k = np.round(fb / z / cam.disparity_step_px)
        return np.where(k > 0, fb / (k * cam.disparity_step_px), np.nan)


def sensor_mask(depth_m: np.ndarray, cam: CameraConfig) -> np.ndarray:
    """(H,W) bool: pixels a noise-free Kinect would return (in range, not at grazing incidence)."""
    z = _check(depth_m)
    with np.errstate(invalid="ignore"):
        return (z >= cam.min_range_m) & (z <= cam.max_range_m) & ~_grazing(z, cam)


def _check(depth_m) -> np.ndarray:
    z = np.asarray(depth_m)
    if z.ndim != 2 or min(z.shape) < 2:
        raise InputError(f"kinect_noise: depth must be an (H, W) image of at least 2x2 pixels, got shape {z.shape}")
    if not np.issubdtype(z.dtype, np.floating):
        raise InputError(f"kinect_noise: depth must be floating point metres with NaN for no return, got {z.dtype}")
    if np.any(z[np.isfinite(z)] <= 0):
        raise InputError("kinect_noise: depth must be positive (use NaN for pixels without a return)")
    return z.astype(np.float32)


def ideal_depth(depth_m: np.ndarray, cam: CameraConfig) -> np.ndarray:
    """The noise-free sensor: true depth where `sensor_mask` holds, NaN elsewhere (float32)."""
    z = _check(depth_m)
    return np.where(sensor_mask(z, cam), z, np.float32(np.nan))


def kinect_noise(depth_m: np.ndarray, cam: CameraConfig, rng: np.random.Generator) -> np.ndarray:
    """A noisy Kinect depth image (float32, NaN = no return) from a noise-free one."""
    if not isinstance(rng, np.random.Generator):
        raise InputError("kinect_noise: rng must be a numpy Generator, e.g. np.random.default_rng(seed)")
    z = _check(depth_m)
    H, W = z.shape
    z = np.where(_grazing(z, cam), np.nan, z).astype(np.float64)
    if cam.lateral_noise_px > 0:
        dr = np.rint(rng.standard_normal((H, W)) * cam.lateral_noise_px).astype(np.intp)
        dc = np.rint(rng.standard_normal((H, W)) * cam.lateral_noise_px).astype(np.intp)
        rows = np.clip(np.arange(H)[:, None] + dr, 0, H - 1)
        cols = np.clip(np.arange(W)[None, :] + dc, 0, W - 1)
        z = z[rows, cols]
    z = z + rng.standard_normal((H, W)) * (cam.noise_coeff_per_m * z * z)
    z = quantise_depth(z, cam)
    with np.errstate(invalid="ignore"):
        z[~((z >= cam.min_range_m) & (z <= cam.max_range_m))] = np.nan
    return z.astype(np.float32)
