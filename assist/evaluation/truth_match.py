"""Which true seat a perceived (or requested) docking location stands for, and that seat's exact dock pose.

Any box placement inside a free interval is a correct docking location (the scoring rule), so the
seat a location refers to is the location projected onto its true edge (or round boundary) with
its position clamped into the nearest free interval there; its heading is the true inward normal
(toward the centre of a round table). The final-pose errors of an episode are measured against
that exact dock pose: they hold the chair's tracking and odometry error and the perception
error across the edge and in heading, and, where perception put the location outside the free
interval, how far outside.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from assist.evaluation.scoring import EDGE_TOL_M, HEADING_TOL_DEG
from common.geometry import Pose2D, angle_diff
from common.robot import WheelchairConfig


@dataclass(frozen=True)
class SeatRef:
    seat_id: str | None    # the oracle seat nearest to the clamped location (same interval)
    structure_id: str
    where: str             # "<structure>.<side>" or "<structure>.round"
    location: Pose2D       # exact: on the true edge, inside the free interval
    dock: Pose2D           # WheelchairConfig.dock_pose(location)
    outside_m: float       # how far along the edge the given location lay outside the free interval (0: inside)


def _edge_candidates(st, loc: Pose2D, tol_m: float, tol_rad: float):
    for e in st.edges:
        if not e.free:
            continue
        p0, p1 = np.array(e.start_xy), np.array(e.end_xy)
        t = (p1 - p0) / e.length_m
        s = float(np.dot(loc.xy - p0, t))
        d = float(np.hypot(*(loc.xy - (p0 + np.clip(s, 0, e.length_m) * t))))
        yaw = math.atan2(e.normal_xy[1], e.normal_xy[0])
        if d > tol_m or abs(angle_diff(loc.yaw_rad, yaw)) > tol_rad:
            continue
        sc = min((min(max(s, f.start_m), f.end_m) for f in e.free), key=lambda c: abs(c - s))
        q = p0 + sc * t
        yield d, f"{st.id}.{e.side}", Pose2D(q[0], q[1], yaw), abs(sc - s)
    b = st.boundary
    if b is not None and b.free:
        r = loc.xy - np.array(b.center_xy)
        d = abs(float(np.hypot(*r)) - b.radius_m)
        ang = math.atan2(r[1], r[0])
        if d <= tol_m and abs(angle_diff(loc.yaw_rad, ang + math.pi)) <= tol_rad:
            if b.full_circle:
                ac = ang
            else:
                def clamp(f):
                    if (ang - f.start_rad) % (2 * math.pi) <= f.end_rad - f.start_rad:
                        return ang
                    return min((f.start_rad, f.end_rad), key=lambda e: abs(angle_diff(ang, e)))
                ac = min((clamp(f) for f in b.free), key=lambda c: abs(angle_diff(ang, c)))
            yield d, f"{st.id}.round", b.location_at(ac), abs(angle_diff(ang, ac)) * b.radius_m


def seat_for(truth, location: Pose2D, chair: WheelchairConfig, tol_m: float = EDGE_TOL_M,
             heading_tol_deg: float = HEADING_TOL_DEG) -> SeatRef | None:
    """The true seat `location` (world frame) stands for, or None when it lies on no true edge that has
    free space (within the scoring tolerances)."""
    best = None
    for st in truth.structures:
        for d, where, exact, outside in _edge_candidates(st, location, tol_m, math.radians(heading_tol_deg)):
            if best is None or d < best[0]:
                best = (d, st, where, exact, outside)
    if best is None:
        return None
    _, st, where, exact, outside = best
    side = where.split(".", 1)[1]
    seats = [s for s in st.seats if s.side == side]
    seat = min(seats, key=lambda s: math.hypot(s.location.x_m - exact.x_m, s.location.y_m - exact.y_m), default=None)
    return SeatRef(seat.id if seat else None, st.id, where, exact, chair.dock_pose(exact), outside)


# A chair that stops this far short of the dock pose still counts as docked: the footrest is then
# 0.33 m under the edge instead of the 0.38 m of config/wheelchair.yaml's dock_insertion_m.
SHORT_OF_DOCK_M = 0.05


def within_dock_tolerance(lateral_m: float, longitudinal_m: float, heading_deg: float, episode_cfg,
                          chair: WheelchairConfig, box_depth_m: float) -> bool:
    """Is a true final pose docked? Square on the seat's approach line within the loop's docking
    tolerance (config/episode.yaml), from SHORT_OF_DOCK_M short of the dock pose to no deeper than the
    paper's box, which perception checked free under the edge."""
    deepest = box_depth_m - chair.dock_insertion_m
    return abs(lateral_m) <= episode_cfg.docked_position_tol_m and -SHORT_OF_DOCK_M <= longitudinal_m <= deepest \
        and abs(heading_deg) <= episode_cfg.docked_heading_tol_deg

