"""Where a scene is seen or driven from: a named viewpoint (the first one when none is named) and
the starts an experiment runs from."""

from __future__ import annotations

import math

from common.geometry import Pose2D

# A wheelchair start this close to a viewpoint (and as turned) is that viewpoint, not a start of its own.
_SAME_START_M = 0.05
_SAME_START_RAD = 1e-3


def view_pose(scene, name: str | None) -> tuple[str, Pose2D]:
    """The named viewpoint (the first one, or the wheelchair start, when no name is given)."""
    if name is not None:
        return str(name), scene.start_pose(name)  # ConfigError naming the scene file and its viewpoints
    if scene.viewpoints:
        return scene.viewpoints[0].name, scene.viewpoints[0].pose
    return "wheelchair_start", scene.start_pose()


def starts(scene) -> list[tuple[str, Pose2D]]:
    """(name, pose) of every viewpoint, then the wheelchair start ("start") when it is none of them."""
    out = [(v.name, v.pose) for v in scene.viewpoints]
    s = scene.start_pose()
    if all(math.hypot(s.x_m - p.x_m, s.y_m - p.y_m) > _SAME_START_M or abs(s.yaw_rad - p.yaw_rad) > _SAME_START_RAD
           for _, p in out):
        out.append(("start", s))
    return out
