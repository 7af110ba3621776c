"""A docking location as the loop sees it (the chair's odometry frame), and matching one to another.

Everything the chair knows is expressed in its odometry frame: the camera pose handed to
perception comes from the chair's own pose estimate, so a docking location re-perceived from
close by is correct relative to the chair even after odometry has drifted.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from common.geometry import Pose2D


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
    floor_clear: bool | None = None   # ADA clear floor space in front seen free (None: not checked)
    # The free stretches of its straight table edge in this frame, as segments ((x0, y0), (x1, y1))
    # of box-centre positions: every point on them is the centre of a box perception saw free
    # (assist/docking/location_memory.py). Empty for a round top and for the ground truth.
    free_stretch: tuple = ()
    # (lo, hi): how far its table's top reaches along the edge from the location, as perceived
    # (positive to the left of the approach): the straight edge's ends, or a round top's radius to
    # each side. Empty for the ground truth.
    edge_span_m: tuple = ()


def odom_to_world(odom: Pose2D, true: Pose2D) -> Pose2D:
    """The transform taking odometry-frame poses to the world at this instant."""
    return true.compose(odom.inverse())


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
