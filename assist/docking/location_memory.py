"""What the chair remembers of the docking locations it has seen.

The camera looks ahead: close to a table it sees only the part in front of it, and a location
the user turned away from drops out of the next frame. Intent inference must not forget such a
location (the user may still be heading for it, or turn back to it), so a location missing from
a fresh frame is kept as long as that frame could not have seen it: its edge point, at the
lowest table height perception accepts, lies outside the camera's field of view or range, or
the frame confirmed no table edge there (`edge_observed`: a top cut by the image border, or a
partly seen round top taken for a rectangle, says nothing about the place). A location that
was seen so and is no longer detected is gone (a chair was pushed in, or the detection was
spurious) once it has been missed in `max_misses` frames in a row: a single frame that fails to
split a long free edge into its boxes does not make the places go away.

A remembered place also keeps its position while the frames go on seeing it free. Perception
spreads its boxes evenly over the part of a free edge in view, so near a long edge they slide
along it from frame to frame (0.4-0.5 m on the workbench, whose places are 0.99 m apart) and a
row of places would otherwise drift, merge and split, and the belief would lose track of which
place is which. A fresh box that overlaps a place the frame saw free is taken as that place.
"""

from __future__ import annotations

import math

import numpy as np

from common.assignment import min_cost_matching
from common.geometry import Pose2D
from common.robot import CameraConfig
from common.camera_mount import camera_pose_world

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


def _to_segment_m(p: np.ndarray, a, b) -> float:
    """Distance from point `p` to the segment a-b."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    d = b - a
    n2 = float(d @ d)
    k = 0.0 if n2 < 1e-12 else min(1.0, max(0.0, float((p - a) @ d) / n2))
    return float(np.hypot(*(p - (a + k * d))))


def on_stretch(location: Pose2D, stretch, tol_m: float) -> bool:
    """Does `location` lie, within `tol_m`, on one of the segments of `stretch`?"""
    return any(_to_segment_m(location.xy, a, b) <= tol_m for a, b in stretch)


def edge_observed(location: Pose2D, segments, dist_m: float, heading_rad: float) -> bool:
    """Did the frame confirm a table edge at `location`: a segment of `segments` within `dist_m` of
    its edge point, running across its approach (perpendicular to its heading within `heading_rad`)?"""
    h = location.heading
    for a, b in segments:
        d = np.asarray(b, float) - np.asarray(a, float)
        n = float(np.hypot(*d))
        if n >= 1e-9 and abs(float(d @ h)) / n <= math.sin(heading_rad) and _to_segment_m(location.xy, a, b) <= dist_m:
            return True
    return False


def _holds(p, overlapping, seen: bool, tol_m: float) -> bool:
    if any(on_stretch(p.location, getattr(f, "free_stretch", ()), tol_m) for f in overlapping):
        return True
    return not seen and all(getattr(f, "free_stretch", ()) for f in overlapping)


def _close(a: Pose2D, b: Pose2D, dist_m: float, heading_rad: float) -> bool:
    return (math.hypot(a.x_m - b.x_m, a.y_m - b.y_m) < dist_m
            and abs(math.remainder(a.yaw_rad - b.yaw_rad, 2 * math.pi)) <= heading_rad)


def remember(previous, fresh, base: Pose2D, cam: CameraConfig, height_m: float, box_width_m: float,
             match_heading_rad: float, misses: dict | None = None, max_misses: int = 1,
             match_distance_m: float = 0.30, refine_m: float = 0.10, observed=None) -> tuple:
    """The locations after a fresh frame taken from `base`: the fresh ones, and the previous ones
    the frame did not contradict (`misses`: id(location) -> misses in a row, kept by the caller).

    - A fresh location within `match_distance_m` of a previous one (within `refine_m` of one
      that holds, below) is its re-detection and replaces it (one to one, the closest pairs as a
      whole).
    - A previous location *holds* when a fresh location overlaps it (nearer than a box width, the
      same heading) and the frame's free stretch of that straight edge runs through it (a box
      there is seen free), or when the frame could not have seen it and no box on a round top
      overlaps it. Perception spreads its boxes over the part of a long free edge it sees, so as
      the chair nears the edge they slide along it by up to a box. With `observed` (the frame's
      confirmed table edges, `assist.docking.sensing.observed_segments`), a place counts as seen only
      where one of them runs across its approach within `match_distance_m` of it. A fresh box
      that overlaps a holding location is that place seen from a narrower view: it is dropped,
      and the place keeps its position (and so its identity in the belief), unless it lies
      within `refine_m` of it (a re-detection). Round a circle the boxes are placed anew each
      frame and carry no stretch; an overlapping one there is the place's re-detection even where
      the place's own edge point has just left the image.
    - A previous location in view that does not hold is gone when a fresh box overlaps it (the
      fresh one stands for the place), or once it has been missed `max_misses` times in a row (a
      chair pushed in, a spurious detection; one frame that sees only part of an edge is not
      enough)."""
    misses = {} if misses is None else misses
    prev, new = list(previous), list(fresh)
    overlaps = [[_close(f.location, p.location, box_width_m - 1e-6, match_heading_rad) for f in new] for p in prev]
    seen = [in_view(p.location, height_m, base, cam)
            and (observed is None or edge_observed(p.location, observed, match_distance_m, match_heading_rad)) for p in prev]
    holds = [_holds(p, [f for o, f in zip(row, new) if o], s, refine_m) for p, row, s in zip(prev, overlaps, seen)]
    cost = np.full((len(new), len(prev)), np.inf)
    for j, f in enumerate(new):
        for i, p in enumerate(prev):
            gate = refine_m if holds[i] else match_distance_m
            if _close(f.location, p.location, gate + 1e-9, match_heading_rad):
                cost[j, i] = math.hypot(f.location.x_m - p.location.x_m, f.location.y_m - p.location.y_m)
    pairs = dict(min_cost_matching(cost))          # fresh index -> previous index
    # A box that also overlaps a holding place other than the one it re-detects has slid onto that
    # place: it re-detects nothing (and the place it was paired with may then hold another box off).
    while True:
        replaced = set(pairs.values())
        slid = [j for j, i in pairs.items()
                if any(k != i and k not in replaced and holds[k] and overlaps[k][j] for k in range(len(prev)))]
        if not slid:
            break
        for j in slid:
            del pairs[j]
    used, dropped = [], set()
    for j, f in enumerate(new):
        hit = [i for i in range(len(prev)) if i not in replaced and overlaps[i][j]]
        if j not in pairs and any(holds[i] for i in hit):
            continue                                 # a slid box: the place it overlaps stays
        dropped.update(hit)                          # places in view, not held: the fresh box stands for them
        used.append(f)
    kept = []
    for i, p in enumerate(prev):
        if i in replaced or i in dropped:
            misses.pop(id(p), None)
            continue
        if holds[i]:
            if any(overlaps[i]):
                misses.pop(id(p), None)
            kept.append(p)
            continue
        misses[id(p)] = misses.get(id(p), 0) + 1
        if misses[id(p)] >= max_misses:
            misses.pop(id(p), None)
            continue
        kept.append(p)
    return tuple(used) + tuple(kept)
