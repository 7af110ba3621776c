"""Short checked moves that are not docking queries: backing out along the approach line."""

from __future__ import annotations

from common.geometry import Pose2D
from planning.config import PlannerConfig, load_planner_config
from planning.errors import NoPathFound
from planning.reeds_shepp import assemble, make_space, sample_curve
from planning.timing import time_path
from planning.types import Trajectory


def plan_straight(validity, start: Pose2D, goal: Pose2D, cfg: PlannerConfig | None = None) -> Trajectory:
    """The optimal Reeds-Shepp curve from `start` to `goal` (a straight line when both lie on one line
    with one heading), checked pose by pose and timed with the planner's limits. No search: a retreat
    goes back the way the chair came, so the curve is either free or the retreat is impossible."""
    cfg = cfg or load_planner_config()
    sc = cfg.search
    sp = make_space("rs", sc.turning_radius_m, validity.bounds, sc.seed)
    path = assemble([sample_curve(sp, start, goal, sc.sample_step_m, sc.turning_radius_m)], None, "straight")
    if validity.first_invalid_motion(path.poses) >= 0:
        raise NoPathFound(start, goal, "the direct move is blocked")
    return time_path(path, cfg.timing)
