"""Geometry of reaching a docking location, shared by intent inference and the scripted users.

A docking location is approached along a straight final segment from its staging pose to the
location on the table's edge (see common/robot.py). Its table edge is the one obstacle known for
certain from a candidate alone: the paper's box (30 in wide) fits under it, so the edge extends
at least half a box width to each side of the location, and further when other locations of the
same structure lie on the same edge line, or when perception saw the top reach further
(`edge_span_m` of a perceived candidate: its straight edge's ends, a round top's radius). Routes
to the staging pose that would cross that edge go around its ends instead, so that driving
under a table toward the locations on its far side is not mistaken for progress toward them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Protocol, Sequence

import numpy as np

from common.assignment import min_cost_matching
from common.errors import InputError
from common.geometry import Pose2D, angle_diff


class DockingTarget(Protocol):
    """What intent needs of a perceived docking location (perception's candidates have these)."""

    @property
    def location(self) -> Pose2D: ...

    @property
    def staging_pose(self) -> Pose2D: ...

    @property
    def structure_id(self) -> str: ...


@dataclass(frozen=True)
class Target:
    """A docking location as intent sees it. `edge_lo_m`/`edge_hi_m`: the known extent of its table
    edge, measured from the location along the edge (positive to the left of the approach)."""

    location: Pose2D
    staging_pose: Pose2D
    structure_id: str
    edge_lo_m: float = -0.381
    edge_hi_m: float = 0.381

    @staticmethod
    def of(c, i: int, edge_half_extent_m: float = 0.381) -> "Target":
        try:
            loc, stg, sid = c.location, c.staging_pose, c.structure_id
        except AttributeError as e:
            raise InputError(f"docking candidate {i}: needs .location, .staging_pose (Pose2D) and .structure_id; {e}") from None
        if not isinstance(loc, Pose2D) or not isinstance(stg, Pose2D):
            raise InputError(f"docking candidate {i}: .location and .staging_pose must be Pose2D, "
                             f"got {type(loc).__name__} and {type(stg).__name__}")
        lo, hi = -edge_half_extent_m, edge_half_extent_m
        span = getattr(c, "edge_span_m", ())
        if len(span) == 2 and all(math.isfinite(float(v)) for v in span):
            lo, hi = min(lo, float(span[0])), max(hi, float(span[1]))
        return Target(loc, stg, str(sid), lo, hi)


CostToGo = Callable[[Pose2D, Target], float]


def build_targets(candidates: Sequence[DockingTarget], edge_half_extent_m: float, same_edge_m: float,
                  same_edge_rad: float) -> tuple[Target, ...]:
    """Targets with their edge extents: a location's edge spans half a box to each side of itself
    and of every location of the same structure whose heading is within `same_edge_rad` and which
    lies within `same_edge_m` of its edge line."""
    base = [Target.of(c, i, edge_half_extent_m) for i, c in enumerate(candidates)]
    out = []
    for k, t in enumerate(base):
        u = t.location.heading
        left = np.array([-u[1], u[0]])
        lats = [0.0]
        for j, o in enumerate(base):
            if j == k or o.structure_id != t.structure_id:
                continue
            d = o.location.xy - t.location.xy
            if abs(angle_diff(o.location.yaw_rad, t.location.yaw_rad)) <= same_edge_rad and abs(float(d @ u)) <= same_edge_m:
                lats.append(float(d @ left))
        out.append(Target(t.location, t.staging_pose, t.structure_id,
                          min(min(lats) - edge_half_extent_m, t.edge_lo_m), max(max(lats) + edge_half_extent_m, t.edge_hi_m)))
    return tuple(out)


def _cross(o: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    return float((a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]))


def _segments_cross(p1, p2, q1, q2) -> bool:
    """Proper crossing of segments p1-p2 and q1-q2 (touching does not count)."""
    d1, d2 = _cross(q1, q2, p1), _cross(q1, q2, p2)
    d3, d4 = _cross(p1, p2, q1), _cross(p1, p2, q2)
    return d1 * d2 < 0 and d3 * d4 < 0


def _bearing_error(pose: Pose2D, point: np.ndarray, final_dir: np.ndarray, lookahead_m: float) -> float:
    """Heading error to `point`; within `lookahead_m` of it the wanted direction turns smoothly into
    `final_dir`, so the error stays finite and continuous as the chair arrives."""
    d = point - pose.xy
    r = float(np.hypot(*d))
    k = min(1.0, r / lookahead_m)
    want = (d / r if r > 1e-9 else 0.0) * k + final_dir * (1.0 - k)
    if np.hypot(*want) < 1e-9:
        want = final_dir
    return angle_diff(math.atan2(want[1], want[0]), pose.yaw_rad)


def _unit(v: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    n = float(np.hypot(*v))
    return v / n if n > 1e-9 else fallback


def _huber(d: float, delta: float) -> float:
    """|d| with its corner rounded off over `delta`: quadratic below, linear (slope 1) above."""
    d = abs(d)
    return d - delta / 2 if d > delta else d * d / (2 * delta) if delta > 0 else d


def _along(q: np.ndarray, s: np.ndarray, u: np.ndarray, length: float, corridor_m: float, side_factor: float,
           lookahead_m: float, smooth_m: float) -> tuple[float, float]:
    """Distance to go from point `q` along the approach segment, and q's coordinate along it. The
    free corridor narrows to nothing over the last `lookahead_m`: the end of a dock is straight.
    The offset from the line is rounded off over `smooth_m` so that a chair wobbling about the line
    is not, on average, moving away from it."""
    a = float((q - s) @ u)
    a_on = min(max(a, 0.0), length)
    off = _huber(float(np.hypot(*(q - (s + a_on * u)))), smooth_m)
    corridor = _huber(corridor_m * min(1.0, max(0.0, (length - a) / lookahead_m)), smooth_m)
    return off + (side_factor - 1.0) * max(0.0, off - corridor) + (length - a_on), a


def approach_guide(pose: Pose2D, target: Target, lookahead_m: float, corridor_m: float, clearance_m: float,
                   heading_weight_m: float = 0.0, side_factor: float = 3.0, smooth_m: float = 0.1) -> tuple[float, float]:
    """(distance to go, heading error) for reaching `target` along its final approach: the cheapest
    route, by distance plus `heading_weight_m * (1 - cos(heading error))`.

    - Along the line (only from in front of the table edge): the distance to the approach
      segment (staging pose to location) plus what remains of it, heading for a pure-pursuit
      carrot `lookahead_m` further along. Joining the line from the side takes a turn, a drive
      and a turn, so offsets beyond `corridor_m` count `side_factor` times (any offset, over
      the last `lookahead_m`).
    - Via the staging pose, straight, when that line does not cross the table edge.
    - Around either end of the edge (kept `clearance_m` clear), then the cheaper of the two
      above from there. Behind the edge line this is the only way.
    The minimum is continuous wherever the chair can be (outside the table)."""
    s, e, p = target.staging_pose.xy, target.location.xy, pose.xy
    length = float(np.hypot(*(e - s)))
    u = _unit(e - s, target.staging_pose.heading)
    left = np.array([-u[1], u[0]])
    routes = []
    along, a = _along(p, s, u, length, corridor_m, side_factor, lookahead_m, smooth_m)
    if a <= length:
        carrot = s + min(max(a + lookahead_m, 0.0), length) * u
        routes.append((along, _bearing_error(pose, carrot, u, lookahead_m)))
    ends = (e + (target.edge_lo_m - clearance_m) * left, e + (target.edge_hi_m + clearance_m) * left)
    if not _segments_cross(p, s, *ends):
        routes.append((float(np.hypot(*(p - s))) + length, _bearing_error(pose, s, u, lookahead_m)))
    for q in ends:
        q_along, q_a = _along(q, s, u, length, corridor_m, side_factor, lookahead_m, smooth_m)
        q_via = float(np.hypot(*(q - s))) + length
        onward = _unit((s + min(max(q_a + lookahead_m, 0.0), length) * u) - q if q_along <= q_via else s - q, u)
        routes.append((float(np.hypot(*(p - q))) + min(q_along, q_via), _bearing_error(pose, q, onward, lookahead_m)))
    return min(routes, key=lambda r: r[0] + heading_weight_m * (1.0 - math.cos(r[1])))


def approach_cost(pose: Pose2D, target: Target, heading_weight_m: float = 0.7, lookahead_m: float = 0.5,
                  corridor_m: float = 0.3, clearance_m: float = 0.35, side_factor: float = 3.0,
                  smooth_m: float = 0.1) -> float:
    """The default cheap cost-to-go: distance to go along the approach plus a turning term,
    `heading_weight_m * (1 - cos(heading error))`, so that turning toward a location is evidence
    for it. The turning term is smooth at zero error: a user already lined up with their target
    who jitters left and right is not, on average, moving away from it (with |error| every
    jitter would count against the target the user is aiming at)."""
    dist, err = approach_guide(pose, target, lookahead_m, corridor_m, clearance_m, heading_weight_m, side_factor,
                               smooth_m)
    return dist + heading_weight_m * (1.0 - math.cos(err))


def match_targets(old: Sequence[Target], new: Sequence[Target], distance_m: float, heading_rad: float,
                  along_edge_m: float | None = None) -> list[int | None]:
    """For each new target, the old one it continues (or None): one to one, as many as the gates
    allow and, among those, the closest matching as a whole. A pair is allowed when the approach
    heading turned at most `heading_rad` and the location moved at most `distance_m`; with
    `along_edge_m`, a move along the old location's edge may be up to that long (a move across it
    still at most `distance_m`), since perception spreads its boxes over the part of a long edge it
    sees, and they slide along the edge as that part changes."""
    cost = np.full((len(new), len(old)), np.inf)
    for j, n in enumerate(new):
        for i, o in enumerate(old):
            h = abs(angle_diff(n.location.yaw_rad, o.location.yaw_rad))
            if h > heading_rad:
                continue
            d = n.location.xy - o.location.xy
            if along_edge_m is None:
                r = float(np.hypot(*d))
                if r <= distance_m:
                    cost[j, i] = r / distance_m + h / heading_rad
                continue
            u = o.location.heading
            across, along = abs(float(d @ u)), abs(float(d[1] * u[0] - d[0] * u[1]))
            if across <= distance_m and along <= along_edge_m:
                cost[j, i] = across / distance_m + along / along_edge_m + h / heading_rad
    out: list[int | None] = [None] * len(new)
    for j, i in min_cost_matching(cost):
        out[j] = i
    return out
