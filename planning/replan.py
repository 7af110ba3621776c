"""Replanning while the chair moves: keep the current trajectory when it is still good, else plan anew.

The trajectory is kept when (1) the dock pose moved less than the configured tolerance, (2) the chair
is within `tracking_tolerance_m` of where the trajectory says it should be now, and (3) every
remaining sample (from now on, starting at the chair's actual pose) is valid in the new map. Otherwise
the planner runs again from the chair's pose and speed; it tries direct curves first, and a chair already
on the approach line drives straight in.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from common.geometry import Pose2D, angle_diff
from planning.config import PlannerConfig, load_planner_config
from planning.errors import describe_contacts
from planning.planner import plan_docking
from planning.types import DockingPlan


@dataclass(frozen=True)
class ReplanResult:
    plan: DockingPlan
    kept: bool
    reason: str
    t_now_s: float     # where "now" is in plan.trajectory: the same time when kept, 0 for a new plan


def _remaining_bad(validity, plan: DockingPlan, pose: Pose2D, k: int):
    tr = plan.trajectory
    rest = np.vstack([[pose.x_m, pose.y_m, pose.yaw_rad], tr.poses[k + 1:]])
    f = getattr(validity, "first_invalid_motion", None)
    if f is not None:
        bad = f(rest)
    else:
        bad = next((i for i, p in enumerate(rest.tolist()) if not validity.is_valid(*p)), -1)
    return None if bad < 0 else Pose2D(*rest[bad])


def replan(validity, plan: DockingPlan, pose: Pose2D, t_now_s: float, cfg: PlannerConfig | None = None,
           dock: Pose2D | None = None, staging: Pose2D | None = None, v_mps: float = 0.0) -> ReplanResult:
    """Keep `plan` or replace it, given the chair's `pose` and signed speed `v_mps` at trajectory time
    `t_now_s`, a new `validity` (new map) and optionally a refined `dock` pose (its staging pose defaults to
    the same distance behind it as in the current plan)."""
    cfg = cfg or load_planner_config()
    rc = cfg.replan
    new_dock = dock or plan.dock
    if staging is None:
        back = math.hypot(plan.dock.x_m - plan.staging.x_m, plan.dock.y_m - plan.staging.y_m)
        staging = plan.staging if dock is None else new_dock.advanced(-back)
    moved = math.hypot(new_dock.x_m - plan.dock.x_m, new_dock.y_m - plan.dock.y_m)
    turned = abs(angle_diff(new_dock.yaw_rad, plan.dock.yaw_rad))
    reason = None
    if moved > rc.goal_tolerance_m or turned > math.radians(rc.goal_tolerance_deg):
        reason = f"the dock pose moved {moved:.3f} m and turned {math.degrees(turned):.1f} deg"
    else:
        tr = plan.trajectory
        ref = tr.at_time(t_now_s)
        off = math.hypot(ref.x_m - pose.x_m, ref.y_m - pose.y_m)
        if off > rc.tracking_tolerance_m:
            reason = f"the chair is {off:.3f} m off its trajectory"
        else:
            bad = _remaining_bad(validity, plan, pose, tr.index_at(t_now_s))
            if bad is None:
                return ReplanResult(plan, True, "the rest of the trajectory is still free", float(t_now_s))
            f = getattr(validity, "contacts", None)
            what = describe_contacts(f(bad.x_m, bad.y_m, bad.yaw_rad)) if f else "an obstacle"
            reason = f"the rest of the trajectory is blocked near ({bad.x_m:.2f}, {bad.y_m:.2f}): {what}"
    new = plan_docking(validity, pose, new_dock, staging, cfg, v0_mps=v_mps)
    return ReplanResult(new, False, reason, 0.0)
