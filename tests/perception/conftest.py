"""Synthetic depth frames of known geometry for the perception tests (ray-cast, with occlusion)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from perception import synthetic as S
from perception.config import load_perception_config

# The team's shared data sits beside the project's clone (CI copies it there too).
REAL_DIR = next((p for p in (Path(__file__).resolve().parents[3] / "shared" / "data" / "real",
                             Path("/work/shared/data/real")) if p.exists()), None)


def real_cloud(name: str) -> Path:
    if REAL_DIR is None or not (REAL_DIR / name).exists():
        pytest.skip(f"real point cloud {name} not available")
    return REAL_DIR / name


@pytest.fixture(scope="session")
def cfg():
    return load_perception_config()


def frame(parts, cam=(0.0, 0.0, 1.3, 0.0, 30.0), size=(320, 240), noise=0.0, seed=0, floor=True):
    """(points (H, W, 3), T_world_camera, intrinsics) of `parts` seen from `cam` = (x, y, height, yaw, pitch)."""
    k = S.kinect_intrinsics(*size)
    T = S.camera_pose(*cam)
    pts = S.render(parts, T, k, noise_coeff_per_m=noise, rng=np.random.default_rng(seed), floor=floor)
    return pts, T, k


def table_corners(x, y, length, width, yaw):
    c, s = math.cos(yaw), math.sin(yaw)
    local = np.array([[length / 2, width / 2], [-length / 2, width / 2], [-length / 2, -width / 2], [length / 2, -width / 2]])
    return local @ np.array([[c, -s], [s, c]]).T + (x, y)


def match_error(found, true) -> float:
    """Largest distance from a true corner to the nearest found one."""
    found = np.asarray(found)
    return max(float(np.min(np.linalg.norm(found - t, axis=1))) for t in true)
