"""OMPL search in the Reeds-Shepp space, for when no direct curve to the staging pose is free.

Follows the measured OMPL 2.0.1 notes (/work/shared/deps.md, section 1): the validity-checking
resolution is a fraction of the space's maximum extent; `bool(status)` is True for approximate
solutions, so only EXACT_SOLUTION counts; optimising planners stop at their first solution through an
infinite cost threshold plus an exact-solution termination condition.

Simplifying: OMPL's `simplifySolution` always runs at least one full round (shortcuts, B-spline
smoothing, vertex reduction) whatever its time limit; with a Python validity checker that was 35-65 ms
and ~9000 checks per path here. `simplify: fast` runs three of its steps once each (1-4 ms, measured on
table_4_chairs), and the planner then also tries direct curves from the last waypoints to the goal. Every OMPL object lives inside
`search_waypoints`, which returns plain poses.
"""

from __future__ import annotations

import math
import time

from common.geometry import Pose2D
from planning.config import PlannerConfig
from planning.reeds_shepp import make_space, ompl_modules, se2


def search_waypoints(validity, start: Pose2D, goal: Pose2D, cfg: PlannerConfig, deadline_s: float) -> tuple[list, dict]:
    """Up to `cfg.search.runs` simplified solutions [[Pose2D, ...], ...] found before `deadline_s`
    (a time.perf_counter() value), and statistics of the runs."""
    sc = cfg.search
    ob, og, _ = ompl_modules(sc.seed)
    sp = make_space("rs", sc.turning_radius_m, validity.bounds, sc.seed)
    ss = og.SimpleSetup(sp)
    is_valid = validity.is_valid
    ss.setStateValidityChecker(lambda s: is_valid(s.getX(), s.getY(), s.getYaw()))
    si = ss.getSpaceInformation()
    si.setStateValidityCheckingResolution(sc.check_step_m / sp.getMaximumExtent())
    ss.setStartAndGoalStates(se2(sp, start), se2(sp, goal))
    obj = ob.PathLengthOptimizationObjective(si)
    obj.setCostThreshold(ob.Cost(math.inf))
    ss.setOptimizationObjective(obj)
    ss.setPlanner(getattr(og, sc.planner)(si))
    solutions, stats = [], {"runs": 0, "exact": 0, "search_ms": 0.0, "simplify_ms": 0.0}
    for run in range(sc.runs):
        remaining = deadline_s - time.perf_counter()
        if remaining <= 1e-3:
            break
        if run:
            ss.clear()
        t0 = time.perf_counter()
        ptc = ob.plannerOrTerminationCondition(ob.timedPlannerTerminationCondition(remaining),
                                               ob.exactSolnPlannerTerminationCondition(ss.getProblemDefinition()))
        status = ss.solve(ptc)
        stats["runs"] += 1
        stats["search_ms"] += (time.perf_counter() - t0) * 1e3
        if status.getStatus() != ob.PlannerStatus.EXACT_SOLUTION:
            continue
        stats["exact"] += 1
        t1 = time.perf_counter()
        path = ss.getSolutionPath()
        if sc.simplify == "full":
            ss.simplifySolution(max(1e-4, min(sc.simplify_time_s, deadline_s - t1)))
            path = ss.getSolutionPath()
        elif sc.simplify == "fast":
            ps = og.PathSimplifier(si)
            ps.reduceVertices(path)
            ps.collapseCloseVertices(path)
            ps.partialShortcutPath(path)
            del ps
        stats["simplify_ms"] += (time.perf_counter() - t1) * 1e3
        wps = [Pose2D(q.getX(), q.getY(), q.getYaw()) for q in path.getStates()]
        del path
        wps[0], wps[-1] = start, goal
        solutions.append(wps)
    return solutions, stats
