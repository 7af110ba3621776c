"""Typed planning failures. Each message says where, what is in the way, and what to try."""

from __future__ import annotations

from common.errors import DockassistError
from common.geometry import Pose2D


def _pose(p: Pose2D) -> str:
    import math
    return f"({p.x_m:.2f}, {p.y_m:.2f}, {math.degrees(p.yaw_rad):.0f} deg)"


def describe_contacts(contacts) -> str:
    """'base against table leg at (2.41, 1.03); ...' for the first few distinct contacts."""
    seen, parts = set(), []
    for c in contacts:
        what = c.label or f"an obstacle {'below' if c.layer == 'low' else 'above'} knee height"
        if (c.part, what) in seen:
            continue
        seen.add((c.part, what))
        parts.append(f"{c.part} against {what} at ({c.x_m:.2f}, {c.y_m:.2f})")
    if not parts:
        return "an obstacle"
    more = f" (+{len(parts) - 3} more)" if len(parts) > 3 else ""
    return "; ".join(parts[:3]) + more


class PlanningError(DockassistError):
    """Base of the planner's failures."""


class PoseOutsideMap(PlanningError):
    def __init__(self, what: str, pose: Pose2D, bounds):
        x0, y0, x1, y1 = bounds
        self.what, self.pose = what, pose
        super().__init__(f"the {what} pose {_pose(pose)} lies outside the obstacle map's usable area "
                         f"x {x0:.2f}..{x1:.2f}, y {y0:.2f}..{y1:.2f} m (the chair's whole footprint must fit in the map); "
                         f"give a pose inside it or build the map with larger bounds")


class StartInCollision(PlanningError):
    def __init__(self, pose: Pose2D, contacts):
        self.pose, self.contacts = pose, tuple(contacts)
        super().__init__(f"the start pose {_pose(pose)} is in collision: {describe_contacts(self.contacts)}; "
                         f"move the chair clear first")


class GoalInCollision(PlanningError):
    def __init__(self, what: str, pose: Pose2D, contacts):
        self.what, self.pose, self.contacts = what, pose, tuple(contacts)
        super().__init__(f"the {what} {_pose(pose)} is in collision: {describe_contacts(self.contacts)}; "
                         f"choose another docking location")


class NoPathFound(PlanningError):
    def __init__(self, start: Pose2D, goal: Pose2D, reason: str):
        self.start, self.goal, self.reason = start, goal, reason
        super().__init__(f"no collision-free path from {_pose(start)} to the staging pose {_pose(goal)}: {reason}")
