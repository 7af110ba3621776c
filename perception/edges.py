"""III-C: corners and edges of rectangular tops; edge samples (Eq. 1) and which of them were seen.

Corners come from one of Table I's two methods: the minimum-area rectangle (default; its extents
are trimmed by a tiny quantile so that a few stray returns cannot push an edge out) or Hough lines
on the morphological boundary of the top's grid.

A camera sees part of a table. The rectangle fitted to the visible top spans what was seen, never
more; an edge sample is *confirmed* only where the top was seen just inside it and the camera saw
past it just outside (not the image border, not the range limit, not something in front), and
*unseeable* where no sensor could have (a top just outside would lie beyond the grazing angle of
its returns). Confirmed stretches carry docking locations, and so do the unseeable stretches of an
edge confirmed over at least one box width (`perception.docking`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from perception.config import PerceptionConfig
from perception.round_boundary import boundary_points
from perception.visibility import NO_RETURN_RANGE_FRACTION, DepthView

# Face points per 2.5 cm of edge to count it as seen (a 3 cm face at 3 m gives about 8 in the
# working set), and the longest extension: a desk or workbench is at most about 3 m long.
_FACE_MIN_POINTS = 2
_FACE_MAX_EXTENSION_M = 3.0


@dataclass(frozen=True, eq=False)
class EdgeGeom:
    """Samples along one edge: positions, tangents, inward normals and arc length s (metres)."""

    index: int
    kind: str
    s: np.ndarray
    xy: np.ndarray
    tangent: np.ndarray
    inward: np.ndarray
    length_m: float
    start: np.ndarray
    end: np.ndarray
    centre: np.ndarray | None = None
    radius_m: float | None = None

    def frame_at(self, s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(point, tangent, inward normal) at arc length s."""
        if self.kind == "circle":
            th = s / self.radius_m
            radial = np.array([math.cos(th), math.sin(th)])
            return self.centre + self.radius_m * radial, np.array([-radial[1], radial[0]]), -radial
        t = (self.end - self.start) / self.length_m
        return self.start + t * s, t, np.array([-t[1], t[0]])


def _order_ccw(c: np.ndarray) -> np.ndarray:
    m = c.mean(axis=0)
    ang = np.arctan2(c[:, 1] - m[1], c[:, 0] - m[0])
    return c[np.argsort(ang)]


def without_thin_strips(xy: np.ndarray, cell_m: float) -> np.ndarray:
    """The top's points after a morphological opening of its grid (3 x 3 cells): strips one or two
    cells wide hanging off it go (where a wall meets the view's edge beside a top, noisy wall points
    can pass for level ones and would stretch the rectangle), the top itself, tens of cells across,
    stays. All points are kept if the opening would remove most of them."""
    lo = xy.min(axis=0) - 2 * cell_m
    ij = np.floor((xy - lo) / cell_m).astype(np.int64)
    occ = np.zeros((int(ij[:, 1].max()) + 3, int(ij[:, 0].max()) + 3), np.uint8)
    occ[ij[:, 1], ij[:, 0]] = 1
    opened = cv2.morphologyEx(occ, cv2.MORPH_OPEN, np.ones((3, 3), np.uint8))
    keep = opened[ij[:, 1], ij[:, 0]] > 0
    return xy[keep] if keep.mean() >= 0.5 else xy


def rect_min_area(xy: np.ndarray, cfg: PerceptionConfig) -> np.ndarray:
    """Minimum-area rectangle's orientation, with extents from trimmed quantiles: (4, 2) CCW corners."""
    (_, _), (_, _), ang = cv2.minAreaRect(xy.astype(np.float32))
    th = math.radians(ang)
    u, v = np.array([math.cos(th), math.sin(th)]), np.array([-math.sin(th), math.cos(th)])
    q = cfg.rect_trim_fraction
    a_lo, a_hi = np.quantile(xy @ u, [q, 1 - q])
    b_lo, b_hi = np.quantile(xy @ v, [q, 1 - q])
    c = np.array([a_lo * u + b_lo * v, a_hi * u + b_lo * v, a_hi * u + b_hi * v, a_lo * u + b_hi * v])
    return _order_ccw(c)


def rect_hough(xy: np.ndarray, cfg: PerceptionConfig, hull_area_m2: float) -> np.ndarray:
    """Hough lines on the boundary (dilate, erode, subtract, 3x3) and their intersections: the
    strongest line, the strongest parallel one across the top, and the same for the perpendicular
    direction. Falls back to the minimum-area rectangle when a side has no line."""
    cell = max(cfg.grid_cell_m, 1.5 * math.sqrt(max(hull_area_m2, 1e-6) / max(len(xy), 1)))
    lo = xy.min(axis=0) - 3 * cell
    ij = np.floor((xy - lo) / cell).astype(np.int64)
    shape = (int(ij[:, 1].max()) + 4, int(ij[:, 0].max()) + 4)
    if shape[0] * shape[1] > 16_000_000:
        return rect_min_area(xy, cfg)
    g = np.zeros(shape, np.uint8)
    g[ij[:, 1], ij[:, 0]] = 255
    k3 = np.ones((3, 3), np.uint8)
    d = cv2.dilate(g, k3)
    boundary = cv2.subtract(d, cv2.erode(d, k3))
    (_, _), (w, h), _ = cv2.minAreaRect(xy.astype(np.float32))
    thr = max(8, int(0.25 * min(w, h) / cell))
    lines = cv2.HoughLines(boundary, 1, math.pi / 360, thr)
    if lines is None:
        return rect_min_area(xy, cfg)
    lines = lines[:60, 0, :]  # strongest first
    centre_px = np.array([(xy[:, 0].mean() - lo[0]) / cell - 0.5, (xy[:, 1].mean() - lo[1]) / cell - 0.5])
    th1 = float(lines[0, 1])
    metric = []
    for target, extent in ((th1, None), (th1 + math.pi / 2, None)):
        fam = []
        for rho, th in lines:
            dth = (th - target + math.pi / 2) % math.pi - math.pi / 2
            if abs(dth) < math.radians(5):
                # one side of the top, then the strongest line on the other side of the centre
                side = np.sign(rho - centre_px @ [math.cos(th), math.sin(th)])
                if not fam or (len(fam) == 1 and side != fam[0][2]):
                    fam.append((float(rho), float(th), side))
            if len(fam) == 2:
                break
        if len(fam) < 2:
            return rect_min_area(xy, cfg)
        for rho, th, side in fam:
            nvec = np.array([math.cos(th), math.sin(th)])
            # pixel line -> metres; the boundary ring lies half a cell outside the top's edge
            rho_m = cell * rho + cell * 0.5 * (nvec[0] + nvec[1]) + lo @ nvec - side * 0.5 * cell
            metric.append((nvec, rho_m))
    (n1, a0), (n1b, a1), (n2, b0), (n2b, b1) = metric
    corners = []
    for (na, ra), (nb, rb) in (((n1, a0), (n2, b0)), ((n1b, a1), (n2, b0)), ((n1b, a1), (n2b, b1)), ((n1, a0), (n2b, b1))):
        A = np.stack([na, nb])
        if abs(np.linalg.det(A)) < 1e-6:
            return rect_min_area(xy, cfg)
        corners.append(np.linalg.solve(A, [ra, rb]))
    return _order_ccw(np.array(corners))


def rect_edges(corners: np.ndarray, step_m: float) -> list[EdgeGeom]:
    """Four edges between consecutive CCW corners, sampled per Eq. (1); the table is on each edge's left."""
    return [_line_edge(i, corners[i], corners[(i + 1) % 4], step_m) for i in range(4)]


def _line_edge(index: int, a: np.ndarray, b: np.ndarray, step_m: float) -> EdgeGeom:
    L = float(np.linalg.norm(b - a))
    n = max(2, int(math.ceil(L / step_m)) + 1)
    lam = np.linspace(0.0, 1.0, n)
    t = (b - a) / max(L, 1e-9)
    return EdgeGeom(index, "line", lam * L, a + lam[:, None] * (b - a), np.tile(t, (n, 1)),
                    np.tile([-t[1], t[0]], (n, 1)), L, a, b)


def face_points(P: np.ndarray, height_m: float, cfg: PerceptionConfig) -> np.ndarray:
    """xy of the points that may lie on a top's edge face: 1 to 6 cm below its surface."""
    z = P[:, 2]
    return P[(z >= height_m - cfg.face_depth_m) & (z <= height_m - cfg.face_min_below_m), :2]


def extend_along_face(edge: EdgeGeom, face_xy: np.ndarray, cfg: PerceptionConfig):
    """Follow the top's front face past the ends of a straight edge.

    At grazing angles a depth camera loses the top itself (its far part returns nothing) while the
    top's edge face, which looks at the camera, is still seen. Points on the edge's line, just below
    the top's height, continuing past an end without a gap, extend the edge to where they stop.
    `face_xy` from `face_points`. Returns (edge, per-sample mask of the stretches seen only as face)."""
    t = (edge.end - edge.start) / max(edge.length_m, 1e-9)
    n = np.array([-t[1], t[0]])
    rel = face_xy - edge.start
    v = rel @ n
    u = rel[np.abs(v) <= cfg.face_band_m] @ t
    step = cfg.edge_step_m
    lo, hi = 0.0, edge.length_m
    for direction in (1, -1):
        pos = hi if direction > 0 else lo
        gap = 0.0
        while gap <= cfg.face_max_gap_m:
            a, b = (pos, pos + step) if direction > 0 else (pos - step, pos)
            if np.count_nonzero((u >= a) & (u < b)) >= _FACE_MIN_POINTS:
                gap = 0.0
                if direction > 0:
                    hi = b
                else:
                    lo = a
            else:
                gap += step
            pos += direction * step
            if abs(pos) > _FACE_MAX_EXTENSION_M + edge.length_m:
                break
    if lo == 0.0 and hi == edge.length_m:
        return edge, np.zeros(len(edge.s), bool)
    out = _line_edge(edge.index, edge.start + lo * t, edge.start + hi * t, step)
    s_old = out.s + lo
    return out, (s_old < 0.0) | (s_old > edge.length_m)


def circle_edge(centre: np.ndarray, radius_m: float, step_m: float) -> EdgeGeom:
    theta, xy = boundary_points(centre, radius_m, step_m)
    radial = np.c_[np.cos(theta), np.sin(theta)]
    start = centre + radius_m * np.array([1.0, 0.0])
    return EdgeGeom(0, "circle", theta * radius_m, xy, np.c_[-radial[:, 1], radial[:, 0]], -radial,
                    2 * math.pi * radius_m, start, start, centre, radius_m)


class TopGrid:
    """Occupancy of a structure's top on a grid, for "was the top seen here?" look-ups."""

    def __init__(self, xy: np.ndarray, cell_m: float, gap_m: float):
        self.cell = cell_m
        self.lo = xy.min(axis=0) - 2 * gap_m - cell_m
        ij = np.floor((xy - self.lo) / cell_m).astype(np.int64)
        pad = int(math.ceil(2 * gap_m / cell_m)) + 2
        occ = np.zeros((int(ij[:, 1].max()) + pad, int(ij[:, 0].max()) + pad), np.uint8)
        occ[ij[:, 1], ij[:, 0]] = 1
        k = 2 * int(math.ceil(gap_m / cell_m / 2)) + 1
        self.occ = cv2.dilate(occ, np.ones((k, k), np.uint8)) if k > 1 else occ

    def seen(self, xy: np.ndarray) -> np.ndarray:
        ij = np.floor((xy - self.lo) / self.cell).astype(np.int64)
        ok = (ij >= 0).all(axis=1) & (ij[:, 0] < self.occ.shape[1]) & (ij[:, 1] < self.occ.shape[0])
        out = np.zeros(len(xy), bool)
        out[ok] = self.occ[ij[ok, 1], ij[ok, 0]] > 0
        return out


# Outcomes of walking outward from an edge sample (`walk_out`).
CONTINUES, ENDED, HIDDEN, FADED, OUT_OF_VIEW = range(5)


def walk_out(xy: np.ndarray, outward: np.ndarray, height_m: float, view: DepthView, cfg: PerceptionConfig) -> np.ndarray:
    """Per start point (K, 2): what the camera shows past it along `outward` (K, 2) at `height_m`.

    Probes step out every `rim_probe_step_m` up to `edge_probe_m`, at full sensor resolution. While
    a probe's pixel measures about the probe's own depth (within the range tolerance), a surface is
    there: the top, its edge face, or something standing against it (a wall a few centimetres
    behind the edge cannot be told from the top going on). The first probe that does not decides:
    ENDED when the ray went on past it, or it has no return where a level surface would have
    returned (well inside the frame's range, below `edge_max_incidence_deg`); HIDDEN when something
    nearer stands in front of it; FADED when it has no return beyond the grazing angle (a top there
    would not have returned either); OUT_OF_VIEW when it leaves the image or the measured range.
    CONTINUES when every probe measured a surface."""
    steps = np.arange(cfg.rim_probe_step_m, cfg.edge_probe_m + 1e-9, cfg.rim_probe_step_m)
    n, k = len(xy), len(steps)
    if n == 0:
        return np.zeros(0, np.int64)
    # Every probe of every start point at once: (n, k) flattened row by row.
    pxy = (xy[:, None, :] + steps[None, :, None] * outward[:, None, :]).reshape(-1, 2)
    P = np.c_[pxy, np.full(len(pxy), height_m)]
    d = P - view.frame.t
    r = np.sqrt(np.einsum("ij,ij->i", d, d))
    tol = cfg.height_tol(r)
    z, m, inside = view.measured(P, with_inside=True, full=True)
    cos_inc = np.abs(d[:, 2]) / np.maximum(r, 1e-9)
    cos_limit = math.cos(math.radians(cfg.edge_max_incidence_deg))
    with np.errstate(invalid="ignore"):
        surface = np.isfinite(m) & (np.abs(m - z) <= tol)
        past = np.isfinite(m) & (m > z + tol)
        nearer = np.isfinite(m) & (m < z - tol)
    none = inside & ~np.isfinite(m)
    empty = none & (cos_inc > cos_limit) & (r < NO_RETURN_RANGE_FRACTION * view.max_range_m)
    code = np.select([~inside | (r > cfg.max_surface_range_m), past | empty, nearer, none & (cos_inc <= cos_limit)],
                     [OUT_OF_VIEW, ENDED, HIDDEN, FADED], OUT_OF_VIEW).reshape(n, k)
    off = ~surface.reshape(n, k)
    first = off.argmax(axis=1)   # the first probe that did not measure a surface
    return np.where(off.any(axis=1), code[np.arange(n), first], CONTINUES)


def edge_evidence(edge: EdgeGeom, height_m: float, top: TopGrid, view: DepthView | None,
                  cfg: PerceptionConfig) -> tuple[np.ndarray, np.ndarray]:
    """(confirmed, unseeable) per edge sample.

    confirmed: the top was seen just inside, and just outside the camera shows it ended
    (`walk_out` ENDED). unseeable: not confirmed only because of the sensor itself: a level surface
    just outside (and just inside, unless the top was seen there) would lie beyond the grazing angle
    at which the sensor still returns (FADED), so its "no return" neither confirms nor denies that
    the top goes on. Such a stretch is unknown, not "no edge". Not unseeable: samples cut off by the
    image border or the range limit (the view ends there and the top may go on), and samples hidden
    behind something nearer: what rises above a top just past its edge is most often a pushed-in
    chair's backrest, whose seat then stands in the knee space, hidden by the same backrest."""
    inside_xy = edge.xy + cfg.edge_probe_m * edge.inward
    inside = top.seen(inside_xy)
    if view is None:
        return inside, np.zeros(len(inside), bool)
    past = walk_out(edge.xy, -edge.inward, height_m, view, cfg)
    confirmed = inside & (past == ENDED)
    unseeable = (past == FADED) & inside
    ask = np.flatnonzero((past == FADED) & ~inside)   # the top not seen inside either: faded there too?
    if len(ask):
        unseeable[ask] = view.faded(np.c_[inside_xy[ask], np.full(len(ask), height_m)], cfg.edge_max_incidence_deg)
    return confirmed, unseeable


def uncontradicted(edge: EdgeGeom, height_m: float, view: DepthView | None, cfg: PerceptionConfig) -> np.ndarray:
    """Per sample: no camera ray passed through the top just inside the edge (which would show the
    top is not there). Unseen samples are not contradicted. Used for round tops, whose boundary a
    circle fitted over a wide arc fixes where it was not seen (the paper's Eq. 2, 3)."""
    if view is None:
        return np.ones(len(edge.s), bool)
    in_xy = edge.xy + cfg.edge_probe_m * edge.inward
    P = np.c_[in_xy, np.full(len(in_xy), height_m)]
    r = np.linalg.norm(P - view.frame.t, axis=1)
    z, m = view.measured(P)
    with np.errstate(invalid="ignore"):
        through = np.isfinite(m) & (m > z + cfg.height_tol(r))
    return ~through


def runs(mask: np.ndarray, s: np.ndarray, max_gap: int = 1) -> list[tuple[float, float]]:
    """Stretches (s0, s1) where `mask` holds, bridging gaps of up to `max_gap` samples."""
    m = mask.copy()
    idx = np.flatnonzero(m)
    if len(idx) == 0:
        return []
    for a, b in zip(idx[:-1], idx[1:]):
        if 1 < b - a <= max_gap + 1:
            m[a:b] = True
    out, start = [], None
    for i, v in enumerate(m):
        if v and start is None:
            start = i
        if (not v or i == len(m) - 1) and start is not None:
            end = i if v else i - 1
            out.append((float(s[start]), float(s[end])))
            start = None
    return out
