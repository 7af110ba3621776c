"""Perception in the loop: run the perception stage on a simulated frame in the chair's odometry
frame, or stand in the exact ground truth for it (perfect perception, for comparison).

Everything the chair knows is expressed in its odometry frame: the camera pose handed to
perception comes from the chair's own pose estimate, so a docking location re-perceived from
close by is correct relative to the chair even after odometry has drifted.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from common.geometry import Pose2D
from common.robot import CameraConfig, WheelchairConfig
from perception.pipeline import perceive
from perception.types import CameraIntrinsics
from sim.camera import camera_pose_world


@dataclass(frozen=True)
class Candidate:
    """A docking location as the episode sees it (odometry frame)."""

    key: str                 # stable label for reports: "<structure>.<k>"
    structure_id: str
    location: Pose2D
    dock_pose: Pose2D
    staging_pose: Pose2D
    status: str              # free / unobserved
    confidence: float
    method: str


def odom_to_world(odom: Pose2D, true: Pose2D) -> Pose2D:
    """The transform taking odometry-frame poses to the world at this instant."""
    return true.compose(odom.inverse())


def intrinsics_of(frame, cam: CameraConfig) -> CameraIntrinsics:
    H, W = frame.depth_m.shape
    fx, fy, cx, cy = frame.intrinsics
    return CameraIntrinsics(fx, fy, cx, cy, W, H)


def perceive_in_odometry(frame, odom: Pose2D, cam: CameraConfig, pcfg, chair: WheelchairConfig,
                         rng: np.random.Generator):
    """(PerceptionResult, candidates, world points (N,3)) with everything in the odometry frame."""
    T = camera_pose_world(odom, cam)
    result = perceive(frame.points, T, pcfg, camera=intrinsics_of(frame, cam), rng=rng, wheelchair=chair)
    cands = tuple(Candidate(f"s{c.structure_id}.{i}", str(c.structure_id), c.location, c.dock_pose, c.staging_pose,
                            c.status, c.confidence, c.method) for i, c in enumerate(result.candidates))
    P = frame.camera_points()
    return result, cands, P @ T[:3, :3].T + T[:3, 3]


def oracle_candidates(truth, odom: Pose2D, true: Pose2D) -> tuple[Candidate, ...]:
    """The ground-truth seats, expressed in the odometry frame."""
    w2o = odom_to_world(odom, true).inverse()
    return tuple(Candidate(s.id, s.structure_id, w2o.compose(s.location), w2o.compose(s.dock), w2o.compose(s.staging),
                           "free", 1.0, "oracle") for s in truth.seats if s.dock_free)


def nearest(items, target: Pose2D, max_dist_m: float, max_heading_rad: float, location_of=lambda c: c.location):
    """The item whose location is nearest to `target` within the distance and heading gates, or None.
    Matches a fresh detection to the chosen one, and a perceived location to its oracle seat."""
    best, best_d = None, max_dist_m
    for c in items:
        loc = location_of(c)
        d = math.hypot(loc.x_m - target.x_m, loc.y_m - target.y_m)
        dh = abs(math.remainder(loc.yaw_rad - target.yaw_rad, 2 * math.pi))
        if d <= best_d and dh <= max_heading_rad:
            best, best_d = c, d
    return best
