"""III-D: the boundary of a round top, a RANSAC circle fit on its convex hull, sampled per Eq. (2), (3)."""

from __future__ import annotations

import math

import numpy as np


def circle_from_3(p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Circles through many point triples at once: p (M, 3, 2) -> centres (M, 2), radii (M,) (NaN if collinear)."""
    a, b, c = p[:, 0], p[:, 1], p[:, 2]
    d = 2.0 * (a[:, 0] * (b[:, 1] - c[:, 1]) + b[:, 0] * (c[:, 1] - a[:, 1]) + c[:, 0] * (a[:, 1] - b[:, 1]))
    with np.errstate(divide="ignore", invalid="ignore"):
        sa, sb, sc = (a ** 2).sum(1), (b ** 2).sum(1), (c ** 2).sum(1)
        ux = (sa * (b[:, 1] - c[:, 1]) + sb * (c[:, 1] - a[:, 1]) + sc * (a[:, 1] - b[:, 1])) / d
        uy = (sa * (c[:, 0] - b[:, 0]) + sb * (a[:, 0] - c[:, 0]) + sc * (b[:, 0] - a[:, 0])) / d
    centre = np.stack([ux, uy], axis=1)
    r = np.linalg.norm(a - centre, axis=1)
    bad = np.abs(d) < 1e-12
    centre[bad], r[bad] = np.nan, np.nan
    return centre, r


def fit_circle_lsq(xy: np.ndarray) -> tuple[np.ndarray, float]:
    """Algebraic (Kasa) least-squares circle."""
    A = np.c_[2 * xy, np.ones(len(xy))]
    sol, *_ = np.linalg.lstsq(A, (xy ** 2).sum(axis=1), rcond=None)
    c = sol[:2]
    return c, float(math.sqrt(max(sol[2] + c @ c, 0.0)))


def fit_circle_ransac(xy: np.ndarray, tol_m: float, iterations: int, rng: np.random.Generator,
                      r_min: float = 0.0, r_max: float = math.inf):
    """RANSAC circle on (N, 2) points: (centre, radius, inlier mask) or None. The best consensus is
    refined by least squares on its inliers."""
    n = len(xy)
    if n < 3:
        return None
    tri = xy[rng.integers(0, n, size=(iterations, 3))]
    centres, radii = circle_from_3(tri)
    ok = np.isfinite(radii) & (radii >= r_min) & (radii <= r_max)
    if not ok.any():
        return None
    centres, radii = centres[ok], radii[ok]
    dist = np.linalg.norm(xy[None, :, :] - centres[:, None, :], axis=2)
    inl = np.abs(dist - radii[:, None]) <= tol_m
    best = int(inl.sum(axis=1).argmax())
    mask = inl[best]
    if mask.sum() < 3:
        return None
    c, r = fit_circle_lsq(xy[mask])
    if not (r_min <= r <= r_max) or not np.isfinite(c).all():
        c, r = centres[best], float(radii[best])
    mask = np.abs(np.linalg.norm(xy - c, axis=1) - r) <= tol_m
    return c, r, mask


def boundary_points(centre: np.ndarray, radius_m: float, step_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Eq. (2), (3): points on the boundary at angles theta_k, spaced about `step_m` apart."""
    n = max(8, int(math.ceil(2 * math.pi * radius_m / step_m)))
    theta = np.arange(n) * (2 * math.pi / n)
    return theta, centre + radius_m * np.c_[np.cos(theta), np.sin(theta)]


def arc_coverage_deg(xy: np.ndarray, centre: np.ndarray, bin_deg: float = 5.0) -> float:
    """Degrees of the circle around `centre` that points of `xy` cover (in bins of `bin_deg`)."""
    if len(xy) == 0:
        return 0.0
    ang = np.degrees(np.arctan2(xy[:, 1] - centre[1], xy[:, 0] - centre[0])) % 360.0
    bins = np.unique((ang // bin_deg).astype(int))
    return float(len(bins) * bin_deg)
