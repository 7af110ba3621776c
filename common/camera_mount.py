"""Where the mast camera looks from: the mount on the chair and the optical frame convention
(z forward, x right, y down), shared by the simulator, which renders from it, and the loop, which
hands perception the camera pose its own odometry implies."""

from __future__ import annotations

import math

import numpy as np

from common.geometry import Pose2D
from common.robot import CameraConfig

# Camera link (x fwd, y left, z up) -> optical (x right, y down, z fwd): columns are the optical axes.
R_LINK_OPTICAL = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])


def _rot_rpy(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """URDF convention: fixed-axis roll about x, then pitch about y, then yaw about z."""
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def mount_transform(cam: CameraConfig) -> np.ndarray:
    """4x4 T_base_link of the camera link on the mast."""
    T = np.eye(4)
    T[:3, :3] = _rot_rpy(math.radians(cam.roll_deg), math.radians(cam.pitch_deg), math.radians(cam.yaw_deg))
    T[:3, 3] = (cam.mount_x_m, cam.mount_y_m, cam.mount_z_m)
    return T


def optical_from_link(T_world_link: np.ndarray) -> np.ndarray:
    """T_world_optical from the camera link's world pose."""
    T = np.array(T_world_link, dtype=float, copy=True)
    T[:3, :3] = T[:3, :3] @ R_LINK_OPTICAL
    return T


def camera_pose_world(base: Pose2D, cam: CameraConfig) -> np.ndarray:
    """4x4 T_world_optical for a wheelchair standing level at `base` (optical -> world)."""
    c, s = math.cos(base.yaw_rad), math.sin(base.yaw_rad)
    T_wb = np.array([[c, -s, 0, base.x_m], [s, c, 0, base.y_m], [0, 0, 1, 0], [0, 0, 0, 1]], float)
    return optical_from_link(T_wb @ mount_transform(cam))
