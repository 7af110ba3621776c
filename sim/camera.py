"""The mast depth camera: PyBullet rendering, and depth images as point clouds (its pose on the
mast is common/camera_mount.py).

Frames: the camera link uses the body convention (x forward, y left, z up; positive pitch turns
x down). The optical frame, in which clouds come out, has z forward, x right, y down.

Rendering uses PyBullet's TINY software renderer with a projection built from the intrinsics,
because the Kinect's 57 x 43 degree field at 4:3 does not have square pixels and
`computeProjectionMatrixFOV` assumes it does. Its depth buffer puts column c, row r at the pixel
coordinates u = c + 0, v = r + 1 (measured against known geometry: see tests/sim/test_camera.py).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pybullet as p

from common.errors import InputError
from common.robot import CameraConfig

Intrinsics = tuple[float, float, float, float]  # fx, fy, cx, cy in pixels

# Pixel coordinates of column 0 / row 0 in the TINY renderer's depth buffer.
TINY_PIXEL_OFFSET_U = 0.0
TINY_PIXEL_OFFSET_V = 1.0

def backproject(depth_m: np.ndarray, intrinsics: Intrinsics) -> np.ndarray:
    """(H,W) depth along the optical axis -> (H,W,3) float32 points in the optical frame (NaN stays NaN)."""
    z = np.asarray(depth_m, np.float32)
    if z.ndim != 2:
        raise InputError(f"backproject: depth must be a 2-D image, got shape {z.shape}")
    fx, fy, cx, cy = (float(v) for v in intrinsics)
    if not (fx > 0 and fy > 0):
        raise InputError(f"backproject: focal lengths must be positive, got fx={fx}, fy={fy}")
    H, W = z.shape
    u = (np.arange(W, dtype=np.float32) + TINY_PIXEL_OFFSET_U - cx) / fx
    v = (np.arange(H, dtype=np.float32) + TINY_PIXEL_OFFSET_V - cy) / fy
    out = np.empty((H, W, 3), np.float32)
    out[..., 0] = u[None, :] * z
    out[..., 1] = v[:, None] * z
    out[..., 2] = z
    return out


def projection_matrix(intrinsics: Intrinsics, width_px: int, height_px: int, near_m: float, far_m: float) -> list[float]:
    """OpenGL projection (column-major, 16 floats) for pinhole intrinsics; fx and fy may differ."""
    fx, fy, cx, cy = intrinsics
    W, H, n, f = width_px, height_px, near_m, far_m
    return [2 * fx / W, 0, 0, 0,
            0, 2 * fy / H, 0, 0,
            1 - 2 * cx / W, 2 * cy / H - 1, -(f + n) / (f - n), -1,
            0, 0, -2 * f * n / (f - n), 0]


def view_matrix(T_world_optical: np.ndarray) -> list[float]:
    """OpenGL view matrix (column-major) of a camera: GL looks down -z with y up, i.e. optical with y, z flipped."""
    T_gl = np.asarray(T_world_optical, float) @ np.diag([1.0, -1.0, -1.0, 1.0])
    R, t = T_gl[:3, :3], T_gl[:3, 3]
    V = np.eye(4)
    V[:3, :3] = R.T
    V[:3, 3] = -R.T @ t
    return V.T.reshape(-1).tolist()


def depth_buffer_to_m(buffer: np.ndarray, near_m: float, far_m: float) -> np.ndarray:
    """OpenGL depth buffer values in [0, 1] -> depth along the optical axis in metres; NaN where nothing was hit."""
    d = np.asarray(buffer, np.float64)
    z = far_m * near_m / (far_m - (far_m - near_m) * d)
    z[d >= 1.0] = np.nan  # the cleared buffer: no surface on that ray
    return z.astype(np.float32)


@dataclass(frozen=True, eq=False)
class DepthFrame:
    """One depth image and its cloud, in the camera optical frame (x right, y down, z forward)."""

    points: np.ndarray          # (H,W,3) float32, NaN where there is no return
    depth_m: np.ndarray         # (H,W) float32, NaN where there is no return
    T_world_camera: np.ndarray  # (4,4) float64, optical -> world
    intrinsics: Intrinsics
    stamp_s: float

    def __post_init__(self):
        for a in (self.points, self.depth_m, self.T_world_camera):
            a.setflags(write=False)

    @property
    def shape(self) -> tuple[int, int]:
        return self.depth_m.shape

    @property
    def valid(self) -> np.ndarray:
        """(H,W) bool: pixels with a return."""
        return np.isfinite(self.depth_m)

    def camera_points(self) -> np.ndarray:
        """(N,3) float64 finite points in the optical frame, row-major pixel order."""
        idx = np.flatnonzero(self.valid)
        return self.points.reshape(-1, 3).take(idx, axis=0).astype(np.float64)

    def world_points(self) -> np.ndarray:
        """(N,3) float64 finite points in the world frame, row-major pixel order."""
        P = self.camera_points()
        R, t = self.T_world_camera[:3, :3], self.T_world_camera[:3, 3]
        # Row by row rather than P @ R.T: a (N,3) x (3,3) BLAS call is several times slower here.
        out = np.empty_like(P)
        x, y, z = P[:, 0], P[:, 1], P[:, 2]
        for i in range(3):
            out[:, i] = R[i, 0] * x + R[i, 1] * y + R[i, 2] * z + t[i]
        return out


def check_resolution(width_px, height_px) -> None:
    for name, v, lo in (("width_px", width_px, 16), ("height_px", height_px, 12)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not (lo <= v <= 4096):
            raise InputError(f"render: {name} must be a whole number from {lo} to 4096, got {v!r}")


def render_depth_m(client: int, T_world_optical: np.ndarray, cam: CameraConfig) -> np.ndarray:
    """Noise-free (H,W) depth in metres from PyBullet's TINY renderer; NaN where no surface was hit.

    `cam` gives the resolution, field of view and clip planes."""
    W, H = cam.width_px, cam.height_px
    proj = projection_matrix(cam.intrinsics, W, H, cam.near_clip_m, cam.far_clip_m)
    _, _, _, buf, _ = p.getCameraImage(W, H, view_matrix(T_world_optical), proj, renderer=p.ER_TINY_RENDERER,
                                      flags=p.ER_NO_SEGMENTATION_MASK, physicsClientId=client)
    return depth_buffer_to_m(np.reshape(buf, (H, W)), cam.near_clip_m, cam.far_clip_m)
