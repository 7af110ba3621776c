"""III-E: slide the ADA box under each edge, find the free stretches, place docking locations.

The box (h x w x d = 26 x 30 x 19 in) stands on the floor with its outer face on the edge and its
width along it, reaching d under the top. A placement is free when (almost) no point lies inside
it, between just above the floor and the box's top (the table top itself is above). Each free
stretch gets as many locations as disjoint boxes fit in it, so a user can choose where along a
long desk to sit; object anchors (from objects on the top) are kept and the rest of the stretch
is filled around them.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from perception.config import PerceptionConfig
from perception.edges import EdgeGeom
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
    box_xy: np.ndarray | None = None   # xy of the points at box height (filled by `with_box_points`)

    def with_box_points(self) -> "BoxContext":
        zlo, zhi = self.box_z_range()
        sel = (self.P[:, 2] > zlo) & (self.P[:, 2] < zhi)
        return dataclasses.replace(self, box_xy=self.P[sel, :2])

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
    cfg = ctx.cfg
    if Q is None:
        Q = box_points_xy(ctx)
    if len(Q) == 0 or len(p) == 0:
        return np.zeros(len(p), np.int64)
    out = np.zeros(len(p), np.int64)
    for a in range(0, len(p), 64):
        rel = Q[None, :, :] - p[a:a + 64, None, :]
        along = np.einsum("mkj,mj->mk", rel, n[a:a + 64])
        lateral = np.einsum("mkj,mj->mk", rel, t[a:a + 64])
        m = cfg.box_margin_m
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
    Straight edges: one projection and a sorted search. Round ones: exact tests on the points of the
    annulus the boxes can reach."""
    Q = box_points_xy(ctx)
    cfg = ctx.cfg
    if len(s) == 0:
        return np.zeros(0, np.int64)
    if edge.kind == "circle":
        rad = np.sqrt(np.einsum("ij,ij->i", Q - edge.centre, Q - edge.centre))
        outer = math.hypot(edge.radius_m, 0.5 * cfg.box_width_m + cfg.box_margin_m)
        Q = Q[(rad >= edge.radius_m - cfg.box_depth_m - cfg.box_margin_m - 1e-6) & (rad <= outer + 1e-6)]
        p, t, n = frames_at(edge, s)
        return count_in_boxes(ctx, p, t, n, Q)
    t = (edge.end - edge.start) / max(edge.length_m, 1e-9)
    n = np.array([-t[1], t[0]])
    rel = Q - edge.start
    v = rel @ n
    u = np.sort((rel @ t)[(v >= 0.0) & (v <= cfg.box_depth_m + cfg.box_margin_m)])
    half = 0.5 * cfg.box_width_m + cfg.box_margin_m
    return np.searchsorted(u, s + half, side="right") - np.searchsorted(u, s - half, side="left")


def placements(edge: EdgeGeom, cfg: PerceptionConfig) -> np.ndarray:
    """Box-centre positions s along the edge: the box stays within a straight edge (corners excluded)."""
    if edge.kind == "circle":
        return edge.s.copy()
    lo = 0.5 * cfg.box_width_m + cfg.corner_clearance_m
    hi = edge.length_m - lo
    if hi < lo - 1e-9:
        return np.zeros(0)
    n = int(math.floor(max(hi - lo, 0.0) / cfg.edge_step_m + 1e-9)) + 1
    return np.array([0.5 * (lo + hi)]) if n == 1 else np.linspace(lo, hi, n)


def frames_at(edge: EdgeGeom, s: np.ndarray):
    pts, ts, ns = zip(*(edge.frame_at(float(v)) for v in s)) if len(s) else ((), (), ())
    return np.array(pts).reshape(-1, 2), np.array(ts).reshape(-1, 2), np.array(ns).reshape(-1, 2)


def support_at(edge: EdgeGeom, confirmed: np.ndarray, s: np.ndarray, width_m: float) -> np.ndarray:
    """Fraction of the edge samples under each box's width that are confirmed edge."""
    d = np.abs(edge.s[None, :] - s[:, None])
    if edge.kind == "circle":
        d = np.minimum(d, edge.length_m - d)
    under = d <= 0.5 * width_m
    cnt = under.sum(axis=1)
    return np.where(cnt > 0, (under & confirmed[None, :]).sum(axis=1) / np.maximum(cnt, 1), 0.0)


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


def pack(c0: float, c1: float, spacing: float, anchors: list[float], full_circle: bool = False,
         start: float = 0.0) -> list[tuple[float, bool]]:
    """Positions of disjoint boxes in the centre interval [c0, c1], keeping `anchors`: (s, is_anchor)."""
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
        g0, g1 = lo + spacing, hi - spacing
        if g1 < g0 - 1e-9:
            continue
        k = int(math.floor((g1 - g0) / spacing + 1e-9)) + 1
        first = g0 + 0.5 * ((g1 - g0) - (k - 1) * spacing)
        out += [(first + i * spacing, False) for i in range(k)]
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


def observed_fraction(ctx: BoxContext, p, t, n) -> float:
    if ctx.view is None:
        return 0.0
    S = box_samples(p, t, n, ctx.cfg)
    r = np.linalg.norm(S - ctx.view.frame.t, axis=1)
    return float(ctx.view.observed(S, ctx.cfg.height_tol(r)).mean())


def floor_clear(ctx: BoxContext, p, t, n) -> bool | None:
    """ADA clear floor space (30 x 48 in) in front of the edge where the chair will stand: False when
    something between the floor and knee height stands there, None when that floor was not seen."""
    cfg = ctx.cfg
    rel = ctx.P[:, :2] - p
    out = -(rel @ n)
    lat = rel @ t
    tol = cfg.height_tol(ctx.ranges)
    z = ctx.P[:, 2]
    inside = (out > 0) & (out <= cfg.floor_space_length_m) & (np.abs(lat) <= 0.5 * cfg.floor_space_width_m)
    inside &= (z > np.maximum(cfg.floor_clear_min_height_m, tol)) & (z < cfg.floor_clear_max_height_m)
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
