"""What the chair remembers of the docking locations it has seen.

The camera looks ahead: close to a table it sees only the part in front of it, and a location
the user turned away from drops out of the next frame. Intent inference must not forget such a
location (the user may still be heading for it, or turn back to it), so a location missing from
a fresh frame is kept as long as that frame could not have seen it: its edge point, at the
lowest table height perception accepts, lies outside the camera's field of view or range. A
location that was in view and is no longer detected is gone (a chair was pushed in, or the
detection was spurious) once it has been missed in `max_misses` frames in a row: a single frame
that fails to split a long free edge into its boxes does not make the places go away.
"""

from __future__ import annotations

import math

import numpy as np

from assist.sensing import nearest
from common.geometry import Pose2D
from common.robot import CameraConfig
from sim.camera import camera_pose_world

# A point this close to the border of the image counts as out of view: a location's box spans
# 0.76 m along its edge, so its edge point can be in the image while the box is cut off.
VIEW_MARGIN_DEG = 5.0


def in_view(location: Pose2D, height_m: float, base: Pose2D, cam: CameraConfig) -> bool:
    """Would the camera on a chair at `base` see the point `height_m` above `location`?"""
    T = camera_pose_world(base, cam)
    p = T[:3, :3].T @ (np.array([location.x_m, location.y_m, height_m]) - T[:3, 3])
    x, y, z = (float(v) for v in p)
    if not (cam.min_range_m <= math.sqrt(x * x + y * y + z * z) <= cam.max_range_m) or z <= 0.0:
        return False
    tx = math.tan(math.radians(cam.hfov_deg / 2 - VIEW_MARGIN_DEG))
    ty = math.tan(math.radians(cam.vfov_deg / 2 - VIEW_MARGIN_DEG))
    return abs(x) <= tx * z and abs(y) <= ty * z


def remember(previous, fresh, base: Pose2D, cam: CameraConfig, height_m: float,
             box_width_m: float, match_heading_rad: float, misses: dict | None = None,
             max_misses: int = 1) -> tuple:
    """The fresh locations, plus each previous one that no fresh location stands for and that the
    fresh frame, taken from `base`, could not have seen, or has missed fewer than `max_misses`
    times in a row (`misses`: id(location) -> count, kept by the caller between frames). Two
    locations less than a box width apart with the same heading are one place: perception's boxes
    are disjoint, and on a long edge their positions shift from frame to frame with the part of
    the edge in view."""
    misses = {} if misses is None else misses
    kept = []
    for c in previous:
        if nearest(fresh, c.location, box_width_m - 1e-6, match_heading_rad) is not None:
            misses.pop(id(c), None)
            continue
        if in_view(c.location, height_m, base, cam):
            misses[id(c)] = misses.get(id(c), 0) + 1
            if misses[id(c)] >= max_misses:
                misses.pop(id(c), None)
                continue
        kept.append(c)
    return tuple(fresh) + tuple(kept)
