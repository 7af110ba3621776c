"""The gravity-aligned frame perception reasons in (z up, floor at z = 0).

Three ways to get it, in order: the camera pose when it is known (simulation), the floor plane
found in the cloud, or a camera height and pitch the user gives. Without any of them heights
cannot be verified and the caller must refuse rather than guess.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from common.errors import InputError
from perception.config import PerceptionConfig

# Camera optical (x right, y down, z forward) -> a body frame (x forward, y left, z up).
OPTICAL_TO_BODY = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])


@dataclass(frozen=True, eq=False)
class GravityFrame:
    """p_frame = R @ p_camera + t. `t` is the camera's position in the frame."""

    R: np.ndarray
    t: np.ndarray
    source: str
    description: str

    def to_frame(self, p_cam: np.ndarray) -> np.ndarray:
        # einsum: (N, 3) @ (3, 3) through BLAS is several times slower for tall thin arrays.
        return np.einsum("ij,kj->ki", self.R, p_cam) + self.t

    def to_camera(self, p_frame: np.ndarray) -> np.ndarray:
        return np.einsum("ji,kj->ki", self.R, p_frame - self.t)

    @property
    def matrix(self) -> np.ndarray:
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = self.R, self.t
        return T

    @property
    def camera_height_m(self) -> float:
        return float(self.t[2])

    @property
    def camera_pitch_deg(self) -> float:
        """Positive when the optical axis points below the horizon."""
        forward = self.R @ np.array([0.0, 0.0, 1.0])
        return math.degrees(math.asin(float(np.clip(-forward[2], -1.0, 1.0))))


def row_norms(P: np.ndarray) -> np.ndarray:
    """Euclidean norm of each row of (N, 3), faster than np.linalg.norm(axis=1)."""
    return np.sqrt(np.einsum("ij,ij->i", P, P))


def finite_rows(P: np.ndarray) -> np.ndarray:
    """Rows (last axis) with all coordinates finite: one sum instead of a slow reduction over 3 items."""
    return np.isfinite(P[..., 0] + P[..., 1] + P[..., 2])


def frame_from_pose(T_world_camera) -> GravityFrame:
    T = np.asarray(T_world_camera, dtype=float)
    if T.shape != (4, 4) or not np.isfinite(T).all():
        raise InputError(f"T_world_camera must be a finite 4x4 matrix, got shape {T.shape}")
    R = T[:3, :3]
    if np.abs(R.T @ R - np.eye(3)).max() > 1e-3 or abs(np.linalg.det(R) - 1.0) > 1e-3 or np.abs(T[3] - [0, 0, 0, 1]).max() > 1e-9:
        raise InputError("T_world_camera is not a rigid transform (its rotation must be orthonormal with det 1, last row 0 0 0 1)")
    return GravityFrame(R.copy(), T[:3, 3].copy(), "world", "world frame of the given camera pose (x forward, y left, z up, floor z = 0)")


def frame_from_height_pitch(height_m: float, pitch_deg: float) -> GravityFrame:
    if not (isinstance(height_m, (int, float)) and math.isfinite(height_m) and 0.0 < height_m <= 10.0):
        raise InputError(f"camera height must be between 0 and 10 m, got {height_m!r}")
    if not (isinstance(pitch_deg, (int, float)) and math.isfinite(pitch_deg) and -89.0 <= pitch_deg <= 89.0):
        raise InputError(f"camera pitch must be between -89 and 89 degrees (positive looks down), got {pitch_deg!r}")
    p = math.radians(pitch_deg)
    Ry = np.array([[math.cos(p), 0.0, math.sin(p)], [0.0, 1.0, 0.0], [-math.sin(p), 0.0, math.cos(p)]])
    return GravityFrame(Ry @ OPTICAL_TO_BODY, np.array([0.0, 0.0, float(height_m)]), "height_pitch",
                        f"floor point below the camera from the given height {height_m:.3f} m and pitch {pitch_deg:.1f} deg "
                        "(x along the view direction on the floor, y left, z up)")


def frame_from_floor(normal_up: np.ndarray, height_m: float) -> GravityFrame:
    """Frame from the floor plane n.p + d = 0 in camera coordinates, n pointing to the camera, d = height."""
    z = normal_up / np.linalg.norm(normal_up)
    forward = np.array([0.0, 0.0, 1.0])
    x = forward - (forward @ z) * z
    if np.linalg.norm(x) < 0.1:  # looking almost straight down: use the image's up direction
        up_img = np.array([0.0, -1.0, 0.0])
        x = up_img - (up_img @ z) * z
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    R = np.stack([x, y, z])
    return GravityFrame(R, np.array([0.0, 0.0, float(height_m)]), "floor",
                        "floor point below the camera, from the floor plane found in the cloud "
                        "(x along the view direction on the floor, y left, z up)")


def _fit_plane(P: np.ndarray) -> tuple[np.ndarray, float]:
    c = P.mean(axis=0)
    _, _, vt = np.linalg.svd(P - c, full_matrices=False)
    n = vt[2]
    return n, -float(n @ c)


# Fewer points than this after voxelising and no plane is looked for: 50 voxels of 3 cm are a patch
# of 0.05 m^2, far below the floor_min_points a floor must have.
_MIN_PLANE_POINTS = 50
# open3d refuses a voxel grid with more than INT_MAX (2^31 - 1) cells along an axis ("voxel_size is
# too small"); a voxel never finer than the extent / 2^30 stays clear of that by a factor of two.
_MAX_VOXELS_PER_AXIS = 2 ** 30


def usable_points(P_cam: np.ndarray) -> np.ndarray:
    """The rows of (N, 3) that are finite and within the sensor's range (validate_cloud): what the
    floor search may use. The same array when all are (the pipeline has already dropped the rest)."""
    from perception.validate_cloud import SENSOR_MAX_RANGE_M
    P = np.asarray(P_cam, dtype=np.float64).reshape(-1, 3)
    with np.errstate(over="ignore", invalid="ignore"):
        ok = np.einsum("ij,ij->i", P, P) <= SENSOR_MAX_RANGE_M ** 2     # False for NaN, inf and overflow
    return P if ok.all() else P[ok]


def safe_voxel_m(P: np.ndarray, voxel_m: float) -> float:
    """`voxel_m`, or coarser where the cloud's extent would need more voxels along an axis than
    open3d can index (points within the sensor range never do: 25 m / 3 cm = 833)."""
    if len(P) == 0:
        return voxel_m
    extent = float((P.max(axis=0) - P.min(axis=0)).max())
    return max(voxel_m, extent / _MAX_VOXELS_PER_AXIS)


def estimate_floor(P_cam: np.ndarray, weight: float, n_pixels: int, cfg: PerceptionConfig,
                   rng: np.random.Generator) -> GravityFrame | None:
    """The floor: the largest plane facing the camera's up (-y) within `floor_max_angle_deg` that has
    (almost) nothing below it. A table top seen without the floor fails that last test, because the
    floor is the lowest surface in a room. None when no plane qualifies. Rows that are not finite or
    lie beyond the sensor's range are left out (a stray return must not decide the voxel grid)."""
    import open3d as o3d
    from perception.config import KINECT_PIXELS
    P_cam = usable_points(P_cam)
    if len(P_cam) < _MIN_PLANE_POINTS:
        return None
    o3d.utility.set_verbosity_level(o3d.utility.VerbosityLevel.Error)
    o3d.utility.random.seed(int(rng.integers(0, 2 ** 31 - 1)))
    voxel = safe_voxel_m(P_cam, cfg.ransac_voxel_m)
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(P_cam)).voxel_down_sample(voxel)
    min_support = cfg.floor_min_points * n_pixels / KINECT_PIXELS / weight
    rng_cam = np.linalg.norm(P_cam, axis=1)
    below_margin = np.maximum(cfg.floor_below_margin_m, cfg.height_tol(rng_cam))
    best = None
    for _ in range(cfg.ransac_max_planes):
        if len(pcd.points) < _MIN_PLANE_POINTS:
            break
        model, inl = pcd.segment_plane(distance_threshold=cfg.ransac_distance_m, ransac_n=3,
                                       num_iterations=cfg.ransac_iterations)
        n, d = np.asarray(model[:3], float), float(model[3])
        scale = np.linalg.norm(n)
        pcd = pcd.select_by_index(inl, invert=True)
        if not (scale > 0 and np.isfinite(d)):      # degenerate points (all on one line): no plane
            continue
        n, d = n / scale, d / scale
        if d < 0:
            n, d = -n, -d
        angle = math.degrees(math.acos(float(np.clip(n @ [0.0, -1.0, 0.0], -1, 1))))
        if angle > cfg.floor_max_angle_deg or d <= 0.05:
            continue
        dist = P_cam @ n + d
        inliers = np.abs(dist) <= np.maximum(cfg.ransac_distance_m, cfg.height_tol(rng_cam))
        support = int(inliers.sum())
        below = float((dist < -below_margin).mean())
        if support < min_support or below > cfg.floor_max_below_fraction:
            continue
        if best is None or support > best[0]:
            best = (support, inliers)
    if best is None:
        return None
    n, d = _fit_plane(P_cam[best[1]])
    if d < 0:
        n, d = -n, -d
    return frame_from_floor(n, d)
