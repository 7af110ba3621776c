"""Why perception scored as it did on a scene view: which seat each true positive found, where
each false positive sits against the true edges, and why each observed seat was missed.

Pure diagnosis for people reading `perceive --scene` and `experiment paper-table2` output; the
counts themselves come from `assist.evaluation.scoring`.
"""

from __future__ import annotations

import math

import numpy as np

from assist.evaluation.scoring import EDGE_TOL_M, Score, along_segment
from common.geometry import Pose2D, angle_diff, oriented_box_corners, polygons_overlap
from sim.visibility import observed_mask

# How far inside the edge the top is probed when asking whether the camera saw the edge: two
# centimetres is one grid cell of perception's edge confirmation (config/perception.yaml grid_cell_m).
_EDGE_PROBE_IN_M = 0.02
_EDGE_PROBE_SAMPLES = 31


def detection_box(location: Pose2D, truth) -> np.ndarray:
    """(4,2) footprint of the paper's box at a docking location (outer face on the edge)."""
    cfg = truth.config
    return oriented_box_corners(location.advanced(cfg.box_depth_m / 2).xy, location.yaw_rad,
                                cfg.box_depth_m, cfg.box_width_m)


def seat_key(seat) -> str:
    """The scorer's name of the edge a seat lies on: "<structure>.<side>" or "<structure>.round"."""
    return f"{seat.structure_id}.{seat.side}"


def match_seats(score_: Score, candidates, truth) -> dict:
    """Observed seat id -> index of the true positive whose box overlaps the seat's on the same
    edge (nearest first, each detection used once); seats left out were missed."""
    tps = [(l.index, l.where) for l in score_.labels if l.verdict == "tp"]
    pairs = []
    for s in truth.seats:
        if s.observed_fraction == 0.0:
            continue
        sbox = detection_box(s.location, truth)
        for i, where in tps:
            loc = candidates[i].location
            if where == seat_key(s) and polygons_overlap(sbox, detection_box(loc, truth), 1e-6):
                pairs.append((math.hypot(loc.x_m - s.location.x_m, loc.y_m - s.location.y_m), s.id, i))
    out, used = {}, set()
    for _, sid, i in sorted(pairs):
        if sid not in out and i not in used:
            out[sid] = i
            used.add(i)
    return out


def edge_in_view(seat, truth, top_height_m: float, ideal, camera) -> float:
    """Fraction of the table top's edge over the seat's box width that the noise-free frame saw
    (the top probed just inside the edge). Perception can only confirm an edge it sees, so a seat
    whose box was seen but whose edge was not (cut by the image border, say) is a miss by design."""
    cfg = truth.config
    k = (np.arange(_EDGE_PROBE_SAMPLES) + 0.5) / _EDGE_PROBE_SAMPLES - 0.5
    st = next(st for st in truth.structures if st.id == seat.structure_id)
    if st.boundary is not None:
        b = st.boundary
        r = b.radius_m - _EDGE_PROBE_IN_M
        ang = seat.angle_rad + k * cfg.box_width_m / b.radius_m
        xy = np.column_stack([b.center_xy[0] + r * np.cos(ang), b.center_xy[1] + r * np.sin(ang)])
    else:
        loc = seat.location
        h = loc.heading
        xy = loc.xy + _EDGE_PROBE_IN_M * h + (k * cfg.box_width_m)[:, None] * np.array([-h[1], h[0]])
    pts = np.column_stack([xy, np.full(len(xy), top_height_m)])
    return float(observed_mask(pts, ideal.depth_m, ideal.T_world_camera, ideal.intrinsics, camera.min_range_m,
                               camera.max_range_m, cfg.visibility_depth_tolerance_m).mean())


def nearest_true_edge(location: Pose2D, truth) -> dict | None:
    """Where a detection sits relative to the nearest true edge: its distance from the edge (m),
    its heading error from the inward normal (deg) and its position along the edge."""
    best = None
    for st in truth.structures:
        for e in st.edges:
            d, s = along_segment(location.xy, e.start_xy, e.end_xy, e.length_m)
            head = math.degrees(angle_diff(location.yaw_rad, math.atan2(e.normal_xy[1], e.normal_xy[0])))
            cand = {"edge": f"{st.id}.{e.side}", "distance_m": d, "heading_error_deg": head, "along_m": s,
                    "edge_length_m": e.length_m}
            if best is None or d < best["distance_m"]:
                best = cand
        b = st.boundary
        if b is not None:
            r = location.xy - np.array(b.center_xy)
            ang = math.atan2(r[1], r[0])
            d = abs(float(np.hypot(*r)) - b.radius_m)
            head = math.degrees(angle_diff(location.yaw_rad, ang + math.pi))
            cand = {"edge": f"{st.id}.round", "distance_m": d, "heading_error_deg": head,
                    "angle_deg": math.degrees(ang)}
            if best is None or d < best["distance_m"]:
                best = cand
    return best


def _on_perceived_edge(st, e, xy: np.ndarray) -> tuple[float, float]:
    """(distance from the perceived edge m, arc-length position along it) of a point."""
    if e.kind == "circle":
        r = xy - np.array(st.center_xy)
        return abs(float(np.hypot(*r)) - st.radius_m), st.radius_m * (math.atan2(r[1], r[0]) % (2 * math.pi))
    return along_segment(xy, e.start_xy, e.end_xy, max(float(np.hypot(*np.subtract(e.end_xy, e.start_xy))), 1e-9))


def _covered(intervals, s0: float, s1: float, period: float | None) -> float:
    """Length of [s0, s1] covered by `intervals` (wrapping with `period` on a circle)."""
    shifts = (0.0, period, -period) if period else (0.0,)
    return sum(max(0.0, min(b + k, s1) - max(a + k, s0)) for a, b in intervals for k in shifts)


def miss_reason(seat, judged, truth, pcfg) -> str:
    """Why an observed seat found no true positive, in a few words (stable text, for counting)."""
    cands, labels = judged.result.candidates, judged.score.labels
    w = truth.config.box_width_m
    near = [(float(np.hypot(*(c.location.xy - seat.location.xy))), i) for i, c in enumerate(cands)]
    near = [(d, i) for d, i in near if d < w]
    if near:
        lab = labels[min(near)[1]]
        return "a nearby detection took a neighbouring seat (fewer boxes placed than fit)" if lab.verdict == "tp" else \
            f"nearby detection {lab.verdict}: {lab.reason}"
    for r in judged.result.refusals:
        if r.code == "floor_space_blocked" and any(
                float(np.hypot(*(p.xy - seat.location.xy))) < w for p in r.locations):
            return "dropped: clear floor space blocked and knee space not seen free"
    on = [(*_on_perceived_edge(st, e, seat.location.xy), st, e) for st in judged.result.structures for e in st.edges]
    if not on:
        return "table top not perceived"
    d, s, st, e = min(on, key=lambda x: x[0])
    if d > 2 * EDGE_TOL_M:
        return "edge not perceived near the seat"
    period = e.length_m if e.kind == "circle" else None
    if period is None and (s - w / 2 < -EDGE_TOL_M or s + w / 2 > e.length_m + EDGE_TOL_M):
        return "box beyond the perceived end of the edge"
    seen = _covered(e.observed_intervals, s - w / 2, s + w / 2, period) / w
    if seen < pcfg.min_edge_support:
        return "edge not confirmed under the box (support below min_edge_support)"
    if _covered(e.free_intervals, s - pcfg.edge_step_m, s + pcfg.edge_step_m, period) == 0.0:
        return "edge confirmed, box judged not free (points in it)"
    return "edge confirmed and free, no location placed at the seat"


def seat_dict(seat, match: int | None, edge_seen: float | None = None) -> dict:
    loc = seat.location
    return {"id": seat.id, "structure_id": seat.structure_id, "side": seat.side, "x_m": loc.x_m, "y_m": loc.y_m,
            "yaw_rad": loc.yaw_rad, "observed_fraction": seat.observed_fraction, "unobserved": seat.unobserved,
            "edge_in_view": edge_seen, "floor_clear": seat.floor_clear, "dock_free": seat.dock_free,
            "found_by": match}


def diagnosis(judged, view, pcfg) -> dict:
    """Per false positive: reason, perception's status and offset from the nearest true edge; per
    missed (observed) seat: why, and how much of its edge the noise-free frame saw.
    `view`: assist.evaluation.perceive_scene.SceneView."""
    truth = view.truth
    cands = judged.result.candidates
    fps = []
    for l in judged.score.labels:
        if l.verdict == "fp":
            c = cands[l.index]
            fps.append({"index": l.index, "reason": l.reason, "method": c.method, "status": c.status,
                        "confidence": c.confidence, "x_m": c.location.x_m, "y_m": c.location.y_m,
                        "yaw_deg": math.degrees(c.location.yaw_rad),
                        "nearest_edge": nearest_true_edge(c.location, truth)})
    misses = [{"seat": s.id, "x_m": s.location.x_m, "y_m": s.location.y_m, "observed_fraction": s.observed_fraction,
               "edge_in_view": view.edge_in_view(s), "reason": miss_reason(s, judged, truth, pcfg)}
              for s in truth.seats if s.observed_fraction != 0.0 and s.id not in judged.matches]
    return {"false_positives": fps, "missed_seats": misses}
