"""III-E: slide the ADA box under each edge, find the free stretches, place docking locations.

The box (h x w x d = 26 x 30 x 19 in) stands on the floor with its outer face on the edge and its
width along it, reaching d under the top. A placement is free when (almost) no point lies inside
it, between just above the floor and the box's top (the table top itself is above). The box
centre slides in 5 mm steps (`sweep_step_m`). Each free stretch gets as many locations as
disjoint boxes fit in it, with the slack shared equally before, between and after them, so a user
can choose where along a long desk to sit; object anchors (from objects on the top) are kept and
the rest of the stretch is filled around them. In front of each location the ADA clear floor
space is checked up to the seated user's head.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from perception.config import PerceptionConfig
from perception.edges import EdgeGeom
from perception.shape import inside_convex
from perception.visibility import DepthView


@dataclass(frozen=True, eq=False)
class BoxContext:
    """Points around one structure (gravity frame) that can fall in its boxes or floor spaces."""

    P: np.ndarray
    ranges: np.ndarray
    height_m: float
    weight: float
    max_in_box: float       # working points allowed inside a free box
    max_in_floor: float
    view: DepthView | None
    cfg: PerceptionConfig
    floor_top_m: float = 1.5           # the clear floor space is checked up to this height
    box_xy: np.ndarray | None = None   # xy of the points at box height (filled by `with_box_points`)
    floor_P: np.ndarray | None = None  # the points that may stand in a clear floor space, and their
    floor_tol: np.ndarray | None = None  # height tolerances (filled by `with_box_points`)
    hull_xy: np.ndarray | None = None  # the top's counter-clockwise convex hull (what stands beneath it)

    def with_box_points(self) -> "BoxContext":
        zlo, zhi = self.box_z_range()
        z = self.P[:, 2]
        sel = (z > zlo) & (z < zhi)
        tol = self.cfg.height_tol(self.ranges)
        fsel = (z > np.maximum(self.cfg.floor_clear_min_height_m, tol)) & (z < self.floor_top_m)
        return dataclasses.replace(self, box_xy=self.P[sel, :2], floor_P=self.P[fsel], floor_tol=tol[fsel])

    def box_z_range(self) -> tuple[np.ndarray, np.ndarray]:
        cfg = self.cfg
        tol = cfg.height_tol(self.ranges)
        lo = np.maximum(cfg.box_floor_margin_m, tol)
        hi = np.minimum(cfg.box_height_m, self.height_m - tol)
        return lo, hi


def box_corners(p: np.ndarray, t: np.ndarray, n: np.ndarray, width_m: float, depth_m: float) -> np.ndarray:
    """(4, 2) footprint of a box whose outer face is centred at p, reaching depth_m along n."""
    hw = 0.5 * width_m * t
    return np.array([p - hw, p + hw, p + hw + depth_m * n, p - hw + depth_m * n])


def count_in_boxes(ctx: BoxContext, p: np.ndarray, t: np.ndarray, n: np.ndarray, Q: np.ndarray | None = None) -> np.ndarray:
    """Working points inside each of M boxes (outer-face centres p, tangents t, inward normals n: (M, 2)),
    each grown by `box_margin_m` to the sides and inward (the error of the location itself).
    `Q`: the candidate points' xy (default: all at box height)."""
    return _count_boxes(box_points_xy(ctx) if Q is None else Q, p, t, n, ctx.cfg)


def _count_boxes(Q: np.ndarray, p: np.ndarray, t: np.ndarray, n: np.ndarray, cfg: PerceptionConfig) -> np.ndarray:
    if len(Q) == 0 or len(p) == 0:
        return np.zeros(len(p), np.int64)
    out = np.zeros(len(p), np.int64)
    m = cfg.box_margin_m
    for a in range(0, len(p), 64):
        rel = Q[None, :, :] - p[a:a + 64, None, :]
        along = np.einsum("mkj,mj->mk", rel, n[a:a + 64])
        lateral = np.einsum("mkj,mj->mk", rel, t[a:a + 64])
        inside = (along >= 0) & (along <= cfg.box_depth_m + m) & (np.abs(lateral) <= 0.5 * cfg.box_width_m + m)
        out[a:a + 64] = inside.sum(axis=1)
    return out


def box_points_xy(ctx: BoxContext) -> np.ndarray:
    """(K, 2) positions of the points at box height (above the floor margin, below the box top and the surface)."""
    if ctx.box_xy is not None:
        return ctx.box_xy
    zlo, zhi = ctx.box_z_range()
    return ctx.P[(ctx.P[:, 2] > zlo) & (ctx.P[:, 2] < zhi), :2]


def count_along_edge(ctx: BoxContext, edge: EdgeGeom, s: np.ndarray) -> np.ndarray:
    """Points inside the box at each centre position s along an edge: the paper's sequential strips.
    Straight edges: one projection and a sorted search. Round ones (s a uniform grid round the
    circle, as `placements` gives): the arc of box positions each point blocks, counted on the grid."""
    Q = box_points_xy(ctx)
    cfg = ctx.cfg
    if len(s) == 0:
        return np.zeros(0, np.int64)
    if edge.kind == "circle":
        return _circle_counts(Q, edge, s, cfg)
    t = (edge.end - edge.start) / max(edge.length_m, 1e-9)
    n = np.array([-t[1], t[0]])
    rel = Q - edge.start
    v = rel @ n
    u = np.sort((rel @ t)[(v >= 0.0) & (v <= cfg.box_depth_m + cfg.box_margin_m)])
    half = 0.5 * cfg.box_width_m + cfg.box_margin_m
    return np.searchsorted(u, s + half, side="right") - np.searchsorted(u, s - half, side="left")


def _circle_counts(Q: np.ndarray, edge: EdgeGeom, s: np.ndarray, cfg: PerceptionConfig) -> np.ndarray:
    """`count_in_boxes` for boxes round a circle at the uniform arc positions s[j] = j L / len(s).

    A point at distance rho and angle phi from the centre lies in the box at angle theta when, with
    D = phi - theta, R - rho cos D lies in [0, d + m] (depth) and |rho sin D| <= w / 2 + m (width):
    |D| between acos(R / rho) (0 inside the rim) and min(acos((R - d - m) / rho), asin((w/2 + m) / rho)).
    Each point so blocks one or two arcs of theta, summed on the grid with a difference array."""
    R, L = float(edge.radius_m), float(edge.length_m)
    inner = R - cfg.box_depth_m - cfg.box_margin_m
    hw = 0.5 * cfg.box_width_m + cfg.box_margin_m
    if inner <= 0.0:  # every box reaches past the centre: test each box directly
        p, t, n = frames_at(edge, s)
        return _count_boxes(Q, p, t, n, cfg)
    d = Q - edge.centre
    rho = np.sqrt(np.einsum("ij,ij->i", d, d))
    keep = (rho >= inner) & (rho <= math.hypot(R, hw) + 1e-9)
    rho, phi = rho[keep], np.arctan2(d[keep, 1], d[keep, 0])
    if len(rho) == 0:
        return np.zeros(len(s), np.int64)
    with np.errstate(invalid="ignore", divide="ignore"):
        d_max = np.minimum(np.arccos(np.clip(inner / rho, -1.0, 1.0)), np.arcsin(np.clip(hw / rho, 0.0, 1.0)))
        d_min = np.where(rho > R, np.arccos(np.clip(R / rho, -1.0, 1.0)), 0.0)
    ok = d_max >= d_min
    rho, phi, d_max, d_min = rho[ok], phi[ok], d_max[ok], d_min[ok]
    two = d_min > 0
    lo = np.r_[phi - d_max, phi[two] + d_min[two]]
    hi = np.r_[np.where(two, phi - d_min, phi + d_max), phi[two] + d_max[two]]
    nj = len(s)
    h = L / nj
    j0 = np.ceil(lo * R / h - 1e-9).astype(np.int64)
    j1 = np.floor(hi * R / h + 1e-9).astype(np.int64)
    cnt = j1 - j0 + 1
    ok = cnt > 0
    j0, cnt = j0[ok] % nj, np.minimum(cnt[ok], nj)
    diff = np.zeros(nj + 1, np.int64)
    end = j0 + cnt
    np.add.at(diff, j0, 1)
    np.add.at(diff, np.minimum(end, nj), -1)
    wrap = end > nj
    np.add.at(diff, np.zeros(int(wrap.sum()), np.int64), 1)
    np.add.at(diff, end[wrap] - nj, -1)
    return np.cumsum(diff[:nj])


def placements(edge: EdgeGeom, cfg: PerceptionConfig) -> np.ndarray:
    """Box-centre positions s along the edge, every `sweep_step_m` or a little less: the box stays
    within a straight edge (corners excluded); round a circle a uniform grid from angle 0."""
    step = cfg.sweep_step_m
    if edge.kind == "circle":
        n = max(8, int(math.ceil(edge.length_m / step)))
        return np.arange(n) * (edge.length_m / n)
    lo = 0.5 * cfg.box_width_m + cfg.corner_clearance_m
    hi = edge.length_m - lo
    if hi < lo - 1e-9:
        return np.zeros(0)
    n = int(math.ceil(max(hi - lo, 0.0) / step - 1e-9)) + 1
    return np.array([0.5 * (lo + hi)]) if n == 1 else np.linspace(lo, hi, n)


def frames_at(edge: EdgeGeom, s: np.ndarray):
    pts, ts, ns = zip(*(edge.frame_at(float(v)) for v in s)) if len(s) else ((), (), ())
    return np.array(pts).reshape(-1, 2), np.array(ts).reshape(-1, 2), np.array(ns).reshape(-1, 2)


def support_at(edge: EdgeGeom, confirmed: np.ndarray, s: np.ndarray, width_m: float) -> np.ndarray:
    """Fraction of the edge under each box's width (centres s) that is confirmed edge. Each edge
    sample stands for the stretch halfway to its neighbours, so the fraction changes smoothly as
    the box slides (no flicker at the 2.5 cm sample spacing)."""
    if len(s) == 0 or len(edge.s) == 0:
        return np.zeros(len(s))
    h = edge.length_m / len(edge.s) if edge.kind == "circle" else edge.length_m / max(len(edge.s) - 1, 1)
    d = edge.s[None, :] - s[:, None]
    if edge.kind == "circle":
        d = (d + 0.5 * edge.length_m) % edge.length_m - 0.5 * edge.length_m
    half = 0.5 * width_m
    cover = np.clip(np.minimum(d + 0.5 * h, half) - np.maximum(d - 0.5 * h, -half), 0.0, None)
    total = cover.sum(axis=1)
    return np.where(total > 0, (cover * confirmed[None, :]).sum(axis=1) / np.maximum(total, 1e-12), 0.0)


def seat_spacing(edge: EdgeGeom, cfg: PerceptionConfig) -> float:
    """Arc length between neighbouring disjoint boxes: the box width on a straight edge; on a circle
    the angle at which the boxes' inner corners stop overlapping."""
    if edge.kind != "circle":
        return cfg.box_width_m
    dtheta = 2.0 * math.atan2(0.5 * cfg.box_width_m, edge.radius_m - cfg.box_depth_m)
    return edge.radius_m * dtheta


def free_intervals(s: np.ndarray, free: np.ndarray, period: float | None = None) -> list[tuple[float, float]]:
    """Runs of free placements as (first, last) centre positions; on a circle (period set) runs may wrap."""
    if len(s) == 0 or not free.any():
        return []
    if period is not None and free.all():
        return [(float(s[0]), float(s[0]) + period)]
    order = np.arange(len(s))
    if period is not None:
        first_blocked = int(np.flatnonzero(~free)[0])
        order = np.roll(order, -first_blocked)
    out, start = [], None
    ss = s[order] + (period if period is not None else 0.0) * (order < order[0])
    ff = free[order]
    for i in range(len(order)):
        if ff[i] and start is None:
            start = i
        if (not ff[i] or i == len(order) - 1) and start is not None:
            end = i if ff[i] else i - 1
            out.append((float(ss[start]), float(ss[end])))
            start = None
    return out


def spread(c0: float, c1: float, spacing: float) -> list[float]:
    """Centres of as many disjoint boxes as fit in the centre interval [c0, c1], with equal gaps
    between them and at both ends (the ground truth's convention: the free length is split into
    k + 1 equal gaps around k boxes)."""
    if c1 < c0 - 1e-9:
        return []
    k = int(math.floor(max(c1 - c0, 0.0) / spacing + 1e-9)) + 1
    gap = (c1 - c0 - (k - 1) * spacing) / (k + 1)
    return [c0 + gap * (i + 1) + spacing * i for i in range(k)]


def pack(c0: float, c1: float, spacing: float, anchors: list[float], full_circle: bool = False,
         start: float = 0.0) -> list[tuple[float, bool]]:
    """Positions of disjoint boxes in the centre interval [c0, c1], keeping `anchors`: (s, is_anchor).
    The stretches left between anchors are filled by `spread`."""
    keep: list[float] = []
    for a in sorted(anchors):
        if c0 - 1e-9 <= a <= c1 + 1e-9 and (not keep or a - keep[-1] >= spacing - 1e-9):
            keep.append(a)
    if full_circle:
        period = c1 - c0
        k = int(math.floor(period / spacing + 1e-9))
        if k < 1:
            return [(keep[0] if keep else start, bool(keep))]
        base = keep[0] if keep else start
        return [(base + i * period / k, i == 0 and bool(keep)) for i in range(k)]
    out = [(a, True) for a in keep]
    bounds = [c0 - spacing] + keep + [c1 + spacing]
    for lo, hi in zip(bounds[:-1], bounds[1:]):
        out += [(v, False) for v in spread(lo + spacing, hi - spacing, spacing)]
    return sorted(out)


def box_samples(p: np.ndarray, t: np.ndarray, n: np.ndarray, cfg: PerceptionConfig) -> np.ndarray:
    """Sample points filling one box volume (gravity frame)."""
    n_lat = max(2, int(math.ceil(cfg.box_width_m / 0.1)) + 1)
    lat = ((np.arange(n_lat) + 0.5) / n_lat - 0.5) * cfg.box_width_m
    dep = (np.arange(cfg.box_samples_depth) + 0.5) / cfg.box_samples_depth * cfg.box_depth_m
    z0 = cfg.box_floor_margin_m
    hgt = z0 + (np.arange(cfg.box_samples_height) + 0.5) / cfg.box_samples_height * (cfg.box_height_m - z0)
    L, D, Z = np.meshgrid(lat, dep, hgt, indexing="ij")
    xy = p + L.reshape(-1, 1) * t + D.reshape(-1, 1) * n
    return np.c_[xy, Z.reshape(-1)]


def box_evidence(ctx: BoxContext, p, t, n) -> tuple[float, float]:
    """(observed, hidden beneath the top): the fractions of the box volume that camera rays reached,
    and that something standing beneath the top hid. A sample is hidden beneath the top when its pixel
    measured a nearer surface that lies, along the ray, under the top's footprint (within the edge's
    error, `face_band_m`) and below the top and its edge face: a pedestal, a panel, a leg or a
    pushed-in chair seen in front of the box, whose far side the camera cannot see. The top itself
    hides the space under it from a camera above it, which says nothing about what stands there."""
    if ctx.view is None:
        return 0.0, 0.0
    cfg = ctx.cfg
    S = box_samples(p, t, n, cfg)
    cam = ctx.view.frame.t
    r = np.linalg.norm(S - cam, axis=1)
    z, m = ctx.view.measured(S)
    tol = cfg.height_tol(r)
    with np.errstate(invalid="ignore"):
        seen = np.isfinite(m) & (m >= z - tol)
        hid = np.isfinite(m) & (m < z - tol) & (z > 1e-3)
    if not hid.any() or ctx.hull_xy is None or len(ctx.hull_xy) < 3:
        return float(seen.mean()), 0.0
    O = cam + (S[hid] - cam) * (m[hid] / z[hid])[:, None]  # the surface that hid each sample
    below_top = O[:, 2] < ctx.height_m - cfg.face_depth_m - cfg.height_tol(r[hid] * m[hid] / z[hid])
    beneath = below_top & inside_convex(ctx.hull_xy, O[:, :2], cfg.face_band_m)
    return float(seen.mean()), float(beneath.sum() / len(S))


def floor_clear(ctx: BoxContext, p, t, n) -> bool | None:
    """ADA clear floor space (30 x 48 in) in front of the edge where the chair will stand: False when
    something stands there that the chair or its user could hit (from just above the floor up to
    `floor_top_m`, the top of the seated user), None when that floor was not seen. The structure's
    own top and edge face, at its height and within `face_band_m` of the edge (the edge's own
    error), are not obstacles."""
    cfg = ctx.cfg
    if ctx.floor_P is None:
        ctx = ctx.with_box_points()
    Pf, tol = ctx.floor_P, ctx.floor_tol
    rel = Pf[:, :2] - p
    out = -(rel @ n)
    lat = rel @ t
    z = Pf[:, 2]
    inside = (out > 0) & (out <= cfg.floor_space_length_m) & (np.abs(lat) <= 0.5 * cfg.floor_space_width_m)
    own_top = (out <= cfg.face_band_m) & (z >= ctx.height_m - cfg.face_depth_m - tol) & (z <= ctx.height_m + tol)
    inside &= ~own_top
    if inside.sum() > ctx.max_in_floor:
        return False
    if ctx.view is None:
        return None
    a = (np.arange(8) + 0.5) / 8 * cfg.floor_space_length_m
    b = ((np.arange(5) + 0.5) / 5 - 0.5) * cfg.floor_space_width_m
    A, B = np.meshgrid(a, b, indexing="ij")
    xy = p - A.reshape(-1, 1) * n + B.reshape(-1, 1) * t
    S = np.c_[xy, np.zeros(len(xy))]
    r = np.linalg.norm(S - ctx.view.frame.t, axis=1)
    seen = ctx.view.observed(S, cfg.height_tol(r)).mean()
    return True if seen >= cfg.floor_clear_min_observed else None
