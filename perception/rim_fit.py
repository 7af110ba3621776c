"""III-D refined: the round top's circle, fitted only where the camera's rays show its real rim.

A depth camera never sees all of a round top's outline. Far from the camera the top fades out at
grazing incidence before its rim; beside a chair the outline is where the chair hides the top; at
the image border the view ends. A circle fitted to that whole outline comes out too small and
shifted toward the camera (on the paper's scenes by 1 to 4 cm at the far rim), which moves every
far-side box inward, onto a pedestal's foot or a chair pushed in.

Here every hull vertex is probed outward at the top's height, at full sensor resolution, until a
probe's pixel no longer measures the top (or its edge face) there. That first probe decides:
- rim: the ray went past it (the floor beyond), or it has no return although the top would have
  returned there (no farther from the camera than the vertex, which was seen, or well below the
  sensor's grazing limit);
- not rim: no return where the top may just have faded out (farther away, at grazing incidence),
  something nearer hides it (a chair), the probe leaves the image or the measured range, or the top
  goes on past `edge_probe_m` (the vertex is not the outline).
The circle is RANSAC on the rim vertices, then a geometric least-squares fit to its inliers under
one more condition: the circle contains the top that was seen. Every other hull vertex is a lower
bound on the radius in its direction, which the partly seen rim alone leaves loose (a circle
shrunk toward the camera fits a near arc just as well).
"""

from __future__ import annotations

import math

import numpy as np

from perception.config import PerceptionConfig
from perception.round_boundary import fit_circle_ransac
from perception.visibility import DepthView

# Weight of a violated lower bound against a rim residual: the bound is a hard condition (a seen
# top point lies inside the table); 1000 leaves violations of a few millimetres at most, which the
# radius then takes in.
_BOUND_WEIGHT = 1000.0
_GN_ITERATIONS = 30


def arc_span_deg(xy: np.ndarray, centre: np.ndarray) -> float:
    """Degrees of the shortest arc around `centre` that holds every point of `xy` (360 minus the widest gap)."""
    if len(xy) < 2:
        return 0.0
    a = np.sort(np.degrees(np.arctan2(xy[:, 1] - centre[1], xy[:, 0] - centre[0])) % 360.0)
    gaps = np.diff(np.r_[a, a[0] + 360.0])
    return float(360.0 - gaps.max())


def rim_evidence(hull: np.ndarray, centre: np.ndarray, height_m: float, view: DepthView | None,
                 cfg: PerceptionConfig) -> np.ndarray:
    """Per hull vertex (K, 2): do the rays show the top really ends here (module docstring)?

    Probes walk outward from the vertex at the top's height. While a probe's pixel measures about
    the probe's own depth, the top (or its edge face) is still there. The first probe that does not
    decides: the ray went past it (something farther, the floor) means the rim; no return means the
    rim only where the top would have returned there: the probe is no farther from the camera than
    the vertex, which the camera saw, or is seen at less than `rim_no_return_max_deg` from the
    vertical; something nearer than the probe means it is hidden. No decision within
    `edge_probe_m`, a probe outside the image or beyond the measured range: no evidence."""
    if view is None or len(hull) == 0:
        return np.zeros(len(hull), bool)
    d = hull - centre
    u = d / np.maximum(np.linalg.norm(d, axis=1), 1e-9)[:, None]
    cam = view.frame.t

    def cos_incidence(xy):
        rel = np.c_[xy, np.full(len(xy), height_m)] - cam
        return np.abs(rel[:, 2]) / np.maximum(np.linalg.norm(rel, axis=1), 1e-9)

    cos_vertex = cos_incidence(hull)
    cos_limit = math.cos(math.radians(cfg.rim_no_return_max_deg))
    undecided = np.ones(len(hull), bool)
    ok = np.zeros(len(hull), bool)
    for dl in np.arange(cfg.rim_probe_step_m, cfg.edge_probe_m + 1e-9, cfg.rim_probe_step_m):
        xy = hull + dl * u
        P = np.c_[xy, np.full(len(hull), height_m)]
        r = np.linalg.norm(P - cam, axis=1)
        tol = cfg.height_tol(r)
        z, m, inside = view.measured(P, with_inside=True, full=True)
        with np.errstate(invalid="ignore"):
            top = np.isfinite(m) & (np.abs(m - z) <= tol)
            past = np.isfinite(m) & (m > z + tol)
        cos_p = cos_incidence(xy)
        empty = ~np.isfinite(m) & inside & ((cos_p >= cos_vertex) | (cos_p > cos_limit))
        bad = ~inside | (r > cfg.max_surface_range_m)
        decide = undecided & (bad | ~top)
        ok[decide] = (past | empty)[decide] & ~bad[decide]
        undecided &= ~decide
        if not undecided.any():
            break
    return ok


def fit_circle_bounded(rim_xy: np.ndarray, bound_xy: np.ndarray, centre: np.ndarray,
                       radius_m: float) -> tuple[np.ndarray, float]:
    """Geometric least squares (Gauss-Newton) on `rim_xy`, with every point of `bound_xy` kept
    inside the circle (a penalty on the violated ones, then the radius grown to hold them all)."""
    c, r = np.asarray(centre, float).copy(), float(radius_m)
    w = math.sqrt(_BOUND_WEIGHT)
    for _ in range(_GN_ITERATIONS):
        if len(bound_xy):
            out = bound_xy[np.linalg.norm(bound_xy - c, axis=1) > r]
        else:
            out = bound_xy
        X = np.r_[rim_xy, out]
        wt = np.r_[np.ones(len(rim_xy)), np.full(len(out), w)]
        d = X - c
        rho = np.maximum(np.linalg.norm(d, axis=1), 1e-9)
        J = np.c_[-d / rho[:, None], -np.ones(len(X))] * wt[:, None]
        step, *_ = np.linalg.lstsq(J, -(rho - r) * wt, rcond=None)
        if not np.isfinite(step).all():
            break
        c, r = c + step[:2], r + float(step[2])
        if np.abs(step).max() < 1e-7:
            break
    if len(bound_xy) and np.isfinite(c).all():
        # What the penalty leaves outside (a millimetre or two), the radius takes in.
        r = max(r, float(np.linalg.norm(bound_xy - c, axis=1).max()))
    return c, r


def refine_round_top(hull: np.ndarray, centre: np.ndarray, radius_m: float, height_m: float,
                     view: DepthView | None, cfg: PerceptionConfig, rng: np.random.Generator):
    """(centre, radius, rim vertices used) of a round top; the hull fit (`centre`, `radius_m`) is
    kept when the rim evidence spans less than `rim_min_arc_deg` (too short an arc to fix a circle)."""
    ev = rim_evidence(hull, centre, height_m, view, cfg)
    rim = hull[ev]
    if len(rim) < 3 or arc_span_deg(rim, centre) < cfg.rim_min_arc_deg:
        return np.asarray(centre, float), float(radius_m), 0
    ext = float((hull.max(axis=0) - hull.min(axis=0)).max())
    fit = fit_circle_ransac(rim, cfg.circle_tol_m, cfg.circle_ransac_iterations, rng, r_min=0.3 * ext, r_max=1.5 * ext)
    if fit is None:
        return np.asarray(centre, float), float(radius_m), 0
    c, r, inl = fit
    if arc_span_deg(rim[inl], c) < cfg.rim_min_arc_deg:
        return np.asarray(centre, float), float(radius_m), 0
    # Lower bounds: the other hull vertices, unless they stand out of the circle by more than the
    # outline's tolerance (then they are not this top's outline: a stray return).
    others = hull[~ev]
    near = np.linalg.norm(others - c, axis=1) <= r + max(cfg.circle_tol_m, cfg.circle_tol_frac * r)
    bounds = np.r_[rim[~inl], others[near]]
    c2, r2 = fit_circle_bounded(rim[inl], bounds, c, r)
    if not (np.isfinite(c2).all() and 0.3 * ext <= r2 <= 1.5 * ext):
        return c, float(r), int(inl.sum())
    return c2, float(r2), int(inl.sum())
