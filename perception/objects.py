"""III-E.2 object anchoring: plates, bowls and mugs on a top mark where people sit.

Points 2 to 15 cm above the surface and inside its convex hull are clustered (Euclidean, on a
fine grid); a cluster whose grid outline holds a Hough circle is an object, and the docking box
goes under the edge point nearest to its centre.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from perception.config import PerceptionConfig
from perception.edges import EdgeGeom
from perception.shape import convex_hull, follows_circle, hough_circle, inside_convex, outline_samples
from perception.round_boundary import fit_circle_lsq
from perception.surfaces import SurfacePatch, grid_labels

# Objects are seen from one side: the outline of a mug's visible points follows its circle over
# roughly half of it, so the test is looser than for table tops.
_OBJECT_MIN_OUTLINE_FRACTION = 0.4
_OBJECT_MIN_ARC_DEG = 90.0
_OBJECT_GRID_PX = 64


@dataclass(frozen=True)
class ObjectAnchor:
    center_xy: tuple[float, float]
    radius_m: float
    n_points: int


def find_objects(P: np.ndarray, patch: SurfacePatch, hull: np.ndarray, min_points: float,
                 cfg: PerceptionConfig) -> list[ObjectAnchor]:
    """Circular object clusters standing on one surface (positions in the gravity frame)."""
    above = P[:, 2] - patch.height_at(P[:, :2])
    # Gamma's 2 cm, or three times the top's own scatter about its plane if that is larger: a plate
    # is only 2-3 cm tall, so the bound follows the measured noise rather than the worst case.
    lo = max(cfg.object_min_above_m, 3.0 * patch.rms_m)
    sel = np.flatnonzero((above >= lo) & (above <= cfg.object_max_above_m))
    if len(sel) < min_points:
        return []
    sel = sel[inside_convex(hull, P[sel, :2])]
    if len(sel) < min_points:
        return []
    xy = P[sel, :2]
    lab, n = grid_labels(xy, cfg.object_cell_m, cfg.object_gap_m)
    counts = np.bincount(lab, minlength=n)
    out = []
    for k in np.flatnonzero(counts >= min_points):
        if k == 0:
            continue
        c = xy[lab == k]
        h = convex_hull(c)
        if len(h) < 3:
            continue
        ext = float((h.max(axis=0) - h.min(axis=0)).max())
        if ext < cfg.object_min_radius_m or ext > 2.5 * cfg.object_max_radius_m:
            continue
        outline = outline_samples(h, ext / _OBJECT_GRID_PX)
        prop = hough_circle(outline, _OBJECT_GRID_PX, 0.25, 1.0)
        if prop is None:
            continue
        centre, r = prop
        on = np.abs(np.linalg.norm(outline - centre, axis=1) - r) <= max(cfg.circle_tol_m, cfg.circle_tol_frac * r)
        if on.sum() >= 3:
            centre, r = fit_circle_lsq(outline[on])
        if not (cfg.object_min_radius_m <= r <= cfg.object_max_radius_m):
            continue
        if not follows_circle(outline, centre, r, cfg, _OBJECT_MIN_OUTLINE_FRACTION, _OBJECT_MIN_ARC_DEG):
            continue
        out.append(ObjectAnchor((float(centre[0]), float(centre[1])), float(r), int(counts[k])))
    return out


def nearest_edge_point(edges: list[EdgeGeom], centre: np.ndarray) -> tuple[int, float, float]:
    """(edge list position, arc position s, distance) of the edge point nearest to `centre`."""
    best = (0, 0.0, math.inf)
    for i, e in enumerate(edges):
        if e.kind == "circle":
            d = centre - e.centre
            th = math.atan2(d[1], d[0]) % (2 * math.pi)
            s, dist = th * e.radius_m, abs(float(np.linalg.norm(d)) - e.radius_m)
        else:
            t = (e.end - e.start) / max(e.length_m, 1e-9)
            s = float(np.clip((centre - e.start) @ t, 0.0, e.length_m))
            dist = float(np.linalg.norm(centre - (e.start + s * t)))
        if dist < best[2]:
            best = (i, s, dist)
    return best
