"""One structure from its top's points to its edges and docking candidates (III-B to III-E)."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from common.geometry import Pose2D
from common.robot import WheelchairConfig
from perception.config import PerceptionConfig
from perception.confidence import confidence, plane_quality
from perception.edges import (EdgeGeom, TopGrid, circle_edge, edge_evidence, extend_along_face, face_points, rect_edges,
                              rect_hough, rect_min_area, runs, uncontradicted, without_thin_strips)
from perception.objects import ObjectAnchor, find_objects, nearest_edge_point
from perception.rim_fit import refine_round_top
from perception.safe_locations import (BoxContext, box_corners, box_evidence, count_along_edge, count_in_boxes, floor_clear,
                                       free_intervals, pack, placements, seat_spacing, support_at)
from perception.shape import classify, polygon_area
from perception.surfaces import SurfacePatch
from perception.types import DockingCandidate, Edge, Structure
from perception.visibility import DepthView

# An edge is only partially observed when less than this fraction of it was confirmed, or when a
# neighbouring edge is mostly unconfirmed (its corner is then where the view ended, not a corner).
_PARTIAL_SUPPORT = 0.9
_NEIGHBOUR_SUPPORT = 0.5


@dataclass
class Scales:
    """Point-count thresholds in working points (eta-style counts scaled to resolution and subsampling)."""

    weight: float
    min_points: float
    box_max: float
    floor_max: float
    object_min: float


def floor_top_m(chair: WheelchairConfig, cfg: PerceptionConfig) -> float:
    """Highest point the chair or its seated user reaches, plus the configured margin."""
    return max(p.z1_m for p in chair.parts) + cfg.floor_clear_head_margin_m


def _context(P, ranges, patch_index, height, view, scales: Scales, cfg: PerceptionConfig,
             chair: WheelchairConfig, hull_xy: np.ndarray | None = None) -> BoxContext:
    """The points that can fall in this structure's boxes or clear floor spaces: near it, between
    the floor and the seated user's head, not its own top."""
    patch_xy = P[patch_index, :2]
    reach = cfg.floor_space_length_m + cfg.box_width_m
    lo, hi = patch_xy.min(axis=0) - reach, patch_xy.max(axis=0) + reach
    x, y = P[:, 0], P[:, 1]
    z_lo = min(cfg.box_floor_margin_m, cfg.floor_clear_min_height_m)  # the floor itself never counts
    top = floor_top_m(chair, cfg)
    z_hi = max(cfg.box_height_m, top)
    near = (x >= lo[0]) & (x <= hi[0]) & (y >= lo[1]) & (y <= hi[1]) & (P[:, 2] > z_lo) & (P[:, 2] < z_hi)
    near[patch_index] = False
    return BoxContext(P[near], ranges[near], height, scales.weight, scales.box_max, scales.floor_max, view,
                      cfg, top, hull_xy=hull_xy).with_box_points()


def _anchor_positions(anchors: list[ObjectAnchor], edges: list[EdgeGeom], cfg: PerceptionConfig) -> dict[int, list[float]]:
    out: dict[int, list[float]] = {}
    for a in anchors:
        i, s, _ = nearest_edge_point(edges, np.array(a.center_xy))
        e = edges[i]
        if e.kind == "line":
            lo = 0.5 * cfg.box_width_m + cfg.corner_clearance_m
            if e.length_m - lo < lo:
                continue
            s = float(np.clip(s, lo, e.length_m - lo))
        out.setdefault(i, []).append(s)
    return out


def _in_interval(a: float, c0: float, c1: float, period: float | None, slack: float) -> float | None:
    for shift in ((0.0, period, -period) if period else (0.0,)):
        if c0 - slack <= a + shift <= c1 + slack:
            return float(np.clip(a + shift, c0, c1))
    return None


def _disjoint(seats: list[tuple[float, bool]], spacing: float, period: float | None) -> list[tuple[float, bool]]:
    """Seats of one edge whose boxes do not overlap: two free stretches a few millimetres apart each
    get their seats, which may share the space of one chair. Anchors first, then along the edge."""
    out: list[tuple[float, bool]] = []
    for pos, is_anchor in sorted(seats, key=lambda x: (not x[1], x[0])):
        def gap(a: float) -> float:
            d = abs(pos - a)
            return min(d % period, period - d % period) if period else d
        if all(gap(a) >= spacing - 1e-9 for a, _ in out):
            out.append((pos, is_anchor))
    return sorted(out)


def dock_structure(sid: int, patch: SurfacePatch, P: np.ndarray, ranges: np.ndarray, view: DepthView | None,
                   scales: Scales, cfg: PerceptionConfig, chair: WheelchairConfig, rng: np.random.Generator,
                   lap=lambda stage: None):
    """(Structure, [DockingCandidate], object anchors) for one surface patch. `lap(stage)` is called
    as each stage ends (shape, edges, objects, locations) for the timings."""
    xy = P[patch.index, :2]
    H = patch.height_m
    shape = classify(xy, cfg, rng)
    if shape.shape == "circular":
        c, r, _ = refine_round_top(shape.hull, shape.center_xy, shape.radius_m, H, view, cfg, rng)
        shape = dataclasses.replace(shape, center_xy=c, radius_m=r)
    lap("shape")
    top = TopGrid(xy, cfg.cluster_cell_m, cfg.cluster_gap_m)
    if shape.shape == "circular":
        edges = [circle_edge(shape.center_xy, shape.radius_m, cfg.edge_step_m)]
        corners = None
    else:
        area = polygon_area(shape.hull)
        core = without_thin_strips(xy, cfg.cluster_cell_m)
        corners = rect_hough(core, cfg, area) if cfg.corner_method == "hough_lines" else rect_min_area(core, cfg)
        fxy = face_points(P, H, cfg)
        edges, face = zip(*(extend_along_face(e, fxy, cfg) for e in rect_edges(corners, cfg.edge_step_m)))
        edges = list(edges)
    evidence = [edge_evidence(e, H, top, view, cfg) for e in edges]
    confirmed = [c for c, _ in evidence]
    if shape.shape != "circular":
        confirmed = [c | f for c, f in zip(confirmed, face)]
    unseeable = [u & ~c for (_, u), c in zip(evidence, confirmed)]
    support = [float(c.mean()) if len(c) else 0.0 for c in confirmed]
    # Where boxes may go. On a round top, wherever no ray contradicts the fitted circle. On a
    # straight edge, its confirmed stretches, and the stretches beyond the sensor's grazing limit
    # of an edge confirmed over at least one box width: a top's edge is straight, so a seat-long
    # confirmed stretch fixes its line through them (as a circle fitted over a wide arc fixes a
    # round rim). Stretches cut by the view's end, or hidden behind something, are never usable.
    usable = [uncontradicted(e, H, view, cfg) if e.kind == "circle"
              else c | (u if sup * e.length_m >= cfg.box_width_m else False)
              for e, c, u, sup in zip(edges, confirmed, unseeable, support)]
    lap("edges")
    ctx = _context(P, ranges, patch.index, H, view, scales, cfg, chair, shape.hull)
    anchors = find_objects(P, patch, shape.hull, scales.object_min, cfg)
    anchor_s = _anchor_positions(anchors, edges, cfg)
    lap("objects")
    quality = plane_quality(patch.rms_m, cfg.plane_rms_scale_m)
    cam_xy = view.frame.t[:2] if view is not None else xy.mean(axis=0)
    out_edges, cands = [], []
    for i, e in enumerate(edges):
        s = placements(e, cfg)
        counts = count_along_edge(ctx, e, s)
        sup = support_at(e, usable[i], s, cfg.box_width_m)
        free = (counts <= scales.box_max) & (sup >= cfg.min_edge_support)
        period = e.length_m if e.kind == "circle" else None
        intervals = free_intervals(s, free, period)
        spacing = seat_spacing(e, cfg)
        seats: list[tuple[float, bool]] = []
        for c0, c1 in intervals:
            anchors_here = [v for v in (_in_interval(a, c0, c1, period, 0.5 * cfg.edge_step_m) for a in anchor_s.get(i, []))
                            if v is not None]
            full = period is not None and c1 - c0 >= period - 1e-9
            start = 0.0
            if full:  # a round top free all round: start the seats at the point facing the camera
                d = cam_xy - e.centre
                start = (math.atan2(d[1], d[0]) % (2 * math.pi)) * e.radius_m
            seats += pack(c0, c1, spacing, anchors_here, full, start)
        for pos, is_anchor in _disjoint(seats, spacing, period):
            cands.append(_candidate(sid, e, pos % e.length_m if period else pos, is_anchor, ctx, confirmed[i],
                                    quality, cfg, chair))
        if e.kind == "line":
            others = [support[(i - 1) % 4], support[(i + 1) % 4]]
            partial = support[i] < _PARTIAL_SUPPORT or min(others) < _NEIGHBOUR_SUPPORT
        else:
            partial = support[i] < _PARTIAL_SUPPORT
        out_edges.append(Edge(i, e.kind, tuple(map(float, e.start)), tuple(map(float, e.end)), float(e.length_m),
                              support[i], bool(partial), tuple(runs(confirmed[i], e.s)),
                              tuple((float(a), float(b)) for a, b in intervals), tuple(runs(unseeable[i], e.s))))
    structure = Structure(
        sid, shape.shape, float(H), int(round(len(patch.index) * scales.weight)), float(patch.rms_m), float(patch.tilt_deg),
        float(polygon_area(shape.hull)), tuple(tuple(map(float, v)) for v in shape.hull), tuple(out_edges),
        corners=tuple(tuple(map(float, c)) for c in corners) if corners is not None else None,
        center_xy=tuple(map(float, shape.center_xy)) if shape.center_xy is not None else None,
        radius_m=float(shape.radius_m) if shape.radius_m is not None else None)
    lap("locations")
    return structure, cands, anchors


def _candidate(sid: int, e: EdgeGeom, s: float, is_anchor: bool, ctx: BoxContext, confirmed: np.ndarray,
               quality: float, cfg: PerceptionConfig, chair: WheelchairConfig) -> DockingCandidate:
    p, t, n = e.frame_at(s)
    cnt = int(count_in_boxes(ctx, p[None], t[None], n[None])[0])
    obs, hidden = box_evidence(ctx, p, t, n)
    sup = float(support_at(e, confirmed, np.array([s]), cfg.box_width_m)[0])
    loc = Pose2D(float(p[0]), float(p[1]), math.atan2(n[1], n[0]))
    floor = floor_clear(ctx, p, t, n)
    return DockingCandidate(
        structure_id=sid, edge_index=e.index, location=loc, dock_pose=chair.dock_pose(loc),
        staging_pose=chair.staging_pose(loc), method="object" if is_anchor else "sequential",
        status="free" if obs >= cfg.free_min_observed_fraction else "unobserved",
        confidence=confidence(obs, sup, quality, floor), observed_fraction=obs, hidden_fraction=hidden, edge_support=sup,
        points_in_box=int(round(cnt * ctx.weight)), floor_clear=floor,
        box_corners=tuple(tuple(map(float, c)) for c in box_corners(p, t, n, cfg.box_width_m, cfg.box_depth_m)),
        arc_position_m=float(s))
