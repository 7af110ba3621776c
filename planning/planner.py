"""Docking paths: start -> staging pose (Reeds-Shepp) -> straight final approach -> dock pose, timed.

Order of work for one query (`plan_docking`):
1. the start, the dock pose and the straight final approach staging -> dock must be free (typed errors);
2. direct candidates, cheapest first: the optimal Reeds-Shepp curve to the staging pose, the same to
   points further back on the approach line (a run-up that turns a reverse arrival into a forward one),
   and forward-only Dubins curves to the same poses. Each is sampled and checked; the best free one wins;
3. only when none is free: OMPL (planner from config) within the time budget, several solutions, each
   simplified, plus the same direct variants from each solution's last two waypoints to the goal;
   the best by cost wins. An enclosed staging pose is reported at once (NoPathFound);
4. the winner is timed with Ruckig and every trajectory sample is checked (with interpolation wherever
   the footprint could move more than a cell between samples); a failure falls back to the next candidate.

Cost (metres): length + reverse_weight * reverse length + cusp_penalty_m * cusps, so forward docking
and few gear changes win over slightly shorter paths.
"""

from __future__ import annotations

import heapq
import math
import time

from common.geometry import Pose2D, angle_diff
from planning.config import PlannerConfig, load_planner_config
from planning.errors import GoalInCollision, NoPathFound, PoseOutsideMap, StartInCollision
from planning.reeds_shepp import assemble, make_space, sample_curve, se2
from planning.search import search_waypoints
from planning.timing import time_path
from planning.types import DockingPlan, Path


def _contacts(validity, p: Pose2D):
    f = getattr(validity, "contacts", None)
    return f(p.x_m, p.y_m, p.yaw_rad) if f else []


def _first_bad(validity, poses) -> int:
    f = getattr(validity, "first_invalid_motion", None)
    if f is not None:
        return f(poses)
    for k, (x, y, a) in enumerate(poses.tolist()):
        if not validity.is_valid(x, y, a):
            return k
    return -1


def _check_query(validity, start: Pose2D, dock: Pose2D, staging: Pose2D, approach: Path):
    b = validity.bounds
    for what, p in (("start", start), ("dock", dock), ("staging", staging)):
        if not (b[0] <= p.x_m <= b[2] and b[1] <= p.y_m <= b[3]):
            raise PoseOutsideMap(what, p, b)
    if not validity.is_valid(start.x_m, start.y_m, start.yaw_rad):
        raise StartInCollision(start, _contacts(validity, start))
    if not validity.is_valid(dock.x_m, dock.y_m, dock.yaw_rad):
        raise GoalInCollision("dock pose", dock, _contacts(validity, dock))
    if not validity.is_valid(staging.x_m, staging.y_m, staging.yaw_rad):
        raise GoalInCollision("staging pose", staging, _contacts(validity, staging))
    k = _first_bad(validity, approach.poses)
    if k >= 0:   # the bad pose is sample k, sample k + 1, or between them
        P = approach.poses
        tries = [P[k]] + ([P[k + 1], 0.5 * (P[k] + P[k + 1])] if k + 1 < len(P) else [])
        p = next((Pose2D(*q) for q in tries if not validity.is_valid(*q)), Pose2D(*P[k]))
        raise GoalInCollision("straight final approach from the staging pose, near", p, _contacts(validity, p))


def _on_approach(start: Pose2D, staging: Pose2D, dock: Pose2D, cfg: PlannerConfig) -> bool:
    """Is the start already on the approach line between staging and dock, facing the dock?"""
    rc = cfg.replan
    local = start.relative_to(staging)
    span = math.hypot(dock.x_m - staging.x_m, dock.y_m - staging.y_m)
    return (abs(local.y_m) <= rc.on_approach_tolerance_m
            and abs(angle_diff(start.yaw_rad, staging.yaw_rad)) <= math.radians(rc.on_approach_tolerance_deg)
            and -rc.on_approach_tolerance_m <= local.x_m <= span + rc.on_approach_tolerance_m)


class _Candidates:
    """Candidate paths as lists of curve legs [(space, a, b), ...], examined lazily and best first.

    A leg's length (one OMPL call) bounds its cost from below, so a candidate is sampled only when its
    bound is the lowest in the queue; once sampled it goes back with its exact cost. The first sampled
    candidate to come out on top has the lowest cost of all; it is checked, timed and checked again."""

    def __init__(self, cfg: PlannerConfig, validity, spaces, staging: Pose2D, dock: Pose2D):
        self.cfg, self.validity, self.spaces = cfg, validity, spaces
        self.heap: list = []
        self.considered = 0
        self._n = 0
        self._dock = dock
        # The straight final approach from each point where a path may join it: the staging pose
        # (0.0) and the points `approach_joins_m` past it, toward the dock.
        span = math.hypot(dock.x_m - staging.x_m, dock.y_m - staging.y_m)
        self.joins = {0.0: staging}
        for j in cfg.search.approach_joins_m:
            if 0.0 < j < span:
                self.joins[j] = staging.advanced(j)
        self._approach: dict = {}
        self._legs: dict = {}      # sampled legs, shared by candidates with a common prefix

    def approach(self, join: float):
        if join not in self._approach:
            sc = self.cfg.search
            self._approach[join] = sample_curve(self.spaces["rs"], self.joins[join], self._dock,
                                                sc.sample_step_m, sc.turning_radius_m)
        return self._approach[join]

    def _push(self, key, exact, legs, source, path):
        self._n += 1
        heapq.heappush(self.heap, (key, not exact, self._n, legs, source, path))

    def add(self, legs, source: str, join: float | None = 0.0):
        """`legs`, then the straight final approach from its join point `join` (None: no approach)."""
        sp = self.spaces
        bound = sum(sp[k].distance(se2(sp[k], a), se2(sp[k], b)) for k, a, b in legs)
        self.considered += 1
        tail = self.approach(join)[1][-1] if join is not None else 0.0
        self._push(bound + tail, False, (tuple(legs), join), source, None)

    def add_goal_variants(self, prefix, frm: Pose2D, staging: Pose2D, source: str):
        """`prefix` legs, then from `frm` to the staging pose directly, through a run-up point behind it, or
        onto the approach line past it, by Reeds-Shepp or forward-only Dubins curves."""
        for kind in self.spaces:
            name = f"{source}-{kind}" if source == "direct" else f"{source}+{kind}"
            for join, goal in self.joins.items():
                self.add(prefix + [(kind, frm, goal)], name if join == 0.0 else f"{name}-join", join)
            for e in self.cfg.search.staging_extensions_m:
                if e > 0:
                    run_up = staging.advanced(-e)
                    self.add(prefix + [(kind, frm, run_up), ("rs", run_up, staging)], name)

    def _sample(self, legs, join, source) -> Path:
        step = self.cfg.search.sample_step_m
        segs = []
        for k, a, b in legs:
            key = (k, a, b)
            if key not in self._legs:
                self._legs[key] = sample_curve(self.spaces[k], a, b, step, self.cfg.search.turning_radius_m)
            segs.append(self._legs[key])
        if join is not None:
            return assemble(segs + [self.approach(join)], len(segs), source)
        return assemble(segs, 0, source)

    def timed_best(self, v0_mps: float):
        """(cost, path, trajectory) of the cheapest candidate whose path and trajectory are free, or None."""
        c = self.cfg.cost
        while self.heap:
            key, lazy, _, (legs, join), source, path = heapq.heappop(self.heap)
            if lazy:
                path = self._sample(legs, join, source)
                self._push(path.cost(c.reverse_weight, c.cusp_penalty_m), True, (legs, join), source, path)
                continue
            if _any_bad(self.validity, path.poses):
                continue
            traj = time_path(path, self.cfg.timing, v0_mps)
            if _first_bad(self.validity, traj.poses) >= 0:
                continue
            return key, path, traj
        return None


def _any_bad(validity, poses) -> bool:
    """Is some pose invalid? Coarse to fine (every 8th, then the 4th, 2nd, rest) to reject blocked paths early."""
    ok = validity.is_valid
    L = poses.tolist()
    n = len(L)
    for idx in (range(0, n, 8), range(4, n, 8), range(2, n, 4), range(1, n, 2)):
        for k in idx:
            if not ok(*L[k]):
                return True
    return False


def plan_docking(validity, start: Pose2D, dock: Pose2D, staging: Pose2D,
                 cfg: PlannerConfig | None = None, v0_mps: float = 0.0) -> DockingPlan:
    """A checked, timed plan from `start` through `staging` straight on to `dock`.

    Raises PoseOutsideMap, StartInCollision, GoalInCollision or NoPathFound (planning.errors).
    `v0_mps` is the chair's current signed speed (replanning on the move)."""
    cfg = cfg or load_planner_config()
    sc = cfg.search
    t_start = time.perf_counter()
    timings: dict[str, float] = {}
    spaces = {"rs": make_space("rs", sc.turning_radius_m, validity.bounds, sc.seed)}
    if sc.try_forward_only:
        spaces["dubins"] = make_space("dubins", sc.turning_radius_m, validity.bounds, sc.seed)
    approach_seg = sample_curve(spaces["rs"], staging, dock, sc.sample_step_m, sc.turning_radius_m)
    _check_query(validity, start, dock, staging, assemble([approach_seg], 0, "approach"))
    t1 = time.perf_counter()
    timings["checks"] = (t1 - t_start) * 1e3
    cands = _Candidates(cfg, validity, spaces, staging, dock)
    if _on_approach(start, staging, dock, cfg):
        cands.add([("rs", start, dock)], "direct-approach", join=None)
    elif sc.direct_first:
        cands.add_goal_variants([], start, staging, "direct")
    found = cands.timed_best(v0_mps)
    t2 = time.perf_counter()
    timings["direct"] = (t2 - t1) * 1e3
    if found is None:
        if validity.surely_disconnected(start, staging):
            raise NoPathFound(start, staging, "the start and the staging pose lie in separate free regions: no gap "
                              "as wide as the chair's base joins them (walls or furniture enclose one of them)")
        deadline = t2 + sc.time_budget_s
        sols, stats = search_waypoints(validity, start, staging, cfg, deadline)
        timings["search"] = stats["search_ms"]
        timings["simplify"] = stats["simplify_ms"]
        t3 = time.perf_counter()
        for wps in sols:
            legs = [("rs", a, b) for a, b in zip(wps, wps[1:])]
            cands.add(legs, sc.planner)
            for i in range(max(1, len(wps) - 3), len(wps) - 1):   # the last waypoints straight to the goal
                cands.add_goal_variants(legs[:i], wps[i], staging, sc.planner)
        found = cands.timed_best(v0_mps)
        timings["search_paths"] = (time.perf_counter() - t3) * 1e3
        if found is None:
            why = (f"{sc.planner} found no exact solution within the {sc.time_budget_s:g} s budget "
                   f"({stats['runs']} runs)" if not sols else
                   f"{sc.planner}'s {len(sols)} solutions failed the dense footprint check")
            raise NoPathFound(start, staging, why + "; the way may be blocked or too narrow for the chair's "
                              f"{2 * sc.turning_radius_m:.1f} m turning circle; try another docking location or a larger budget")
    cost, path, traj = found
    timings["total"] = (time.perf_counter() - t_start) * 1e3
    return DockingPlan(start, staging, dock, path, traj, cost, timings, cands.considered)
