"""III-B: rectangular or circular, by a Hough circle transform on a 2-D grid of the convex hull.

The grid is scaled to the hull's extent (`shape_grid_px` across), so the same Hough parameters
work for a 0.6 m cafe table and a 1.8 m conference table. The Hough transform proposes a circle;
the hull outline then has to follow it (most of the outline within tolerance, over a wide arc),
which a rectangle's outline never does.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from perception.config import PerceptionConfig
from perception.round_boundary import arc_coverage_deg, fit_circle_ransac


@dataclass(frozen=True, eq=False)
class ShapeResult:
    shape: str
    hull: np.ndarray
    center_xy: np.ndarray | None = None
    radius_m: float | None = None


def convex_hull(xy: np.ndarray) -> np.ndarray:
    """(K, 2) counter-clockwise hull vertices (float64)."""
    h = cv2.convexHull(xy.astype(np.float32), clockwise=False)[:, 0, :].astype(np.float64)
    # OpenCV's y-down image convention makes "counter-clockwise" clockwise in a y-up frame: fix the sign.
    area2 = np.sum(h[:, 0] * np.roll(h[:, 1], -1) - np.roll(h[:, 0], -1) * h[:, 1])
    return h[::-1] if area2 < 0 else h


def inside_convex(poly: np.ndarray, xy: np.ndarray, grow_m: float = 0.0) -> np.ndarray:
    """Points inside a counter-clockwise convex polygon, its sides pushed out by `grow_m`."""
    inside = np.ones(len(xy), bool)
    for a, b in zip(poly, np.roll(poly, -1, axis=0)):
        e = b - a
        length = math.hypot(e[0], e[1])
        if length < 1e-12:
            continue
        inside &= (e[0] * (xy[:, 1] - a[1]) - e[1] * (xy[:, 0] - a[0])) / length >= -grow_m - 1e-9
    return inside


def polygon_area(poly: np.ndarray) -> float:
    return 0.5 * abs(float(np.sum(poly[:, 0] * np.roll(poly[:, 1], -1) - np.roll(poly[:, 0], -1) * poly[:, 1])))


def outline_samples(poly: np.ndarray, step_m: float) -> np.ndarray:
    """Points along a closed polygon's perimeter, about `step_m` apart."""
    out = []
    for a, b in zip(poly, np.roll(poly, -1, axis=0)):
        n = max(1, int(math.ceil(np.linalg.norm(b - a) / step_m)))
        t = np.arange(n) / n
        out.append(a + t[:, None] * (b - a))
    return np.concatenate(out) if out else poly.copy()


def hough_circle(outline: np.ndarray, grid_px: int, r_min_frac: float, r_max_frac: float):
    """HoughCircles on the rasterised outline; (centre, radius) in metres or None."""
    lo = outline.min(axis=0)
    ext = float((outline.max(axis=0) - lo).max())
    if ext <= 0:
        return None
    res = ext / grid_px
    pad = grid_px // 4
    size = grid_px + 2 * pad + 1
    img = np.zeros((size, size), np.uint8)
    px = np.round((outline - lo) / res).astype(np.int32) + pad
    cv2.polylines(img, [px.reshape(-1, 1, 2)], True, 255, 1)
    blur = cv2.GaussianBlur(img, (5, 5), 1.5)
    c = cv2.HoughCircles(blur, cv2.HOUGH_GRADIENT, dp=1, minDist=grid_px, param1=100,
                         param2=max(10, grid_px // 8), minRadius=max(2, int(r_min_frac * grid_px)),
                         maxRadius=max(3, int(r_max_frac * grid_px)))
    if c is None:
        return None
    x, y, r = (float(v) for v in c[0, 0])
    return lo + (np.array([x, y]) - pad) * res, r * res


def circle_tolerance(radius_m: float, cfg: PerceptionConfig) -> float:
    return max(cfg.circle_tol_m, cfg.circle_tol_frac * radius_m)


def follows_circle(outline: np.ndarray, centre: np.ndarray, radius_m: float, cfg: PerceptionConfig,
                   min_fraction: float, min_arc_deg: float) -> bool:
    on = np.abs(np.linalg.norm(outline - centre, axis=1) - radius_m) <= circle_tolerance(radius_m, cfg)
    return bool(on.mean() >= min_fraction and arc_coverage_deg(outline[on], centre) >= min_arc_deg)


def classify(xy: np.ndarray, cfg: PerceptionConfig, rng: np.random.Generator) -> ShapeResult:
    """Rectangular or circular for one structure's points (N, 2)."""
    hull = convex_hull(xy)
    if len(hull) < 3:
        return ShapeResult("rectangular", hull)
    ext = float((hull.max(axis=0) - hull.min(axis=0)).max())
    outline = outline_samples(hull, ext / cfg.shape_grid_px)
    # A circle spanning the hull: its radius lies between half the extent (whole disc seen) and the
    # extent itself (an arc of about 60 degrees seen).
    prop = hough_circle(outline, cfg.shape_grid_px, 0.4, 1.0)
    if prop is None:
        return ShapeResult("rectangular", hull)
    centre, r = prop
    if not follows_circle(outline, centre, r, cfg, 0.5 * cfg.circle_min_outline_fraction, 0.5 * cfg.circle_min_arc_deg):
        return ShapeResult("rectangular", hull)
    # III-D: RANSAC circle on the hull. Its vertices are the outermost points (the outline between
    # them cuts chords inside the circle), so they carry the fit when there are enough of them.
    fit_pts = hull if len(hull) >= 12 else outline
    fit = fit_circle_ransac(fit_pts, cfg.circle_tol_m, cfg.circle_ransac_iterations, rng,
                            r_min=0.3 * ext, r_max=1.5 * ext)
    if fit is None:
        return ShapeResult("rectangular", hull)
    centre, r, _ = fit
    if not follows_circle(outline, centre, r, cfg, cfg.circle_min_outline_fraction, cfg.circle_min_arc_deg):
        return ShapeResult("rectangular", hull)
    return ShapeResult("circular", hull, centre, r)
