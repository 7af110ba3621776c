"""Score perceived docking locations against the ground-truth oracle (docs/architecture.md, "Perception:
what is reported, and how it is scored").

A detection is a true positive when it lies within `edge_tol_m` of a true edge (or round
boundary), its heading is within `heading_tol_deg` of that edge's inward normal (toward the
centre of a round table), and the paper's box at the detection is free in the true geometry.
Within one free interval the true positives are the largest set of such detections whose boxes
do not overlap, at most the interval's seat count; the rest are duplicates. A detection whose
box hits something, that lies on no true edge, or whose box leaves the edge (a corner) is a
false positive. Each observed seat not found is a false negative; each blocked stretch with no
detection on it is a true negative. Blocked stretches at the two ends of a straight edge that
only the structure's own legs block are its corners, which the method excludes by design, and
are not counted. Seats, and detections, whose box the camera did not see at all are counted
apart as unobserved.

The clear floor space in front of a location does not enter these counts (a seat is its box). It is
judged beside them: every true positive and duplicate carries the oracle's ADA clear-floor flag at
its own location (`sim.oracle.clear_floor_blockers`), to compare with perception's `floor_clear`.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from common.geometry import Pose2D, angle_diff, oriented_box_corners, polygons_overlap
from sim.oracle import GroundTruth, StructureTruth, clear_floor_blockers, placement_blockers
from sim.solids import Solid
from sim.visibility import box_samples, observed_fraction

EDGE_TOL_M = 0.10
HEADING_TOL_DEG = 10.0


@dataclass(frozen=True)
class Label:
    """What one detection was judged to be."""

    index: int
    verdict: str            # tp, fp, duplicate, unobserved
    reason: str             # e.g. "seat", "off_edge", "blocked by table:leg", "corner"
    structure_id: str | None = None
    where: str | None = None  # "<structure>.<side>" or "<structure>.round"
    floor_clear_truth: bool | None = None  # tp / duplicate: the oracle's ADA clear floor space there is free


@dataclass(frozen=True)
class Score:
    tp: int
    fp: int
    tn: int
    fn: int
    duplicates: int
    seats: int               # all true seats
    unobserved_seats: int
    unobserved_detections: int
    labels: tuple[Label, ...] = field(default=())

    @property
    def safe_locations(self) -> int:
        """Seats the camera saw: the paper's '# safe locations'."""
        return self.seats - self.unobserved_seats

    @property
    def precision(self) -> float | None:
        return self.tp / (self.tp + self.fp) if self.tp + self.fp else None

    @property
    def recall(self) -> float | None:
        return self.tp / (self.tp + self.fn) if self.tp + self.fn else None

    def to_dict(self) -> dict:
        return {"tp": self.tp, "fp": self.fp, "tn": self.tn, "fn": self.fn, "duplicates": self.duplicates,
                "seats": self.seats, "safe_locations": self.safe_locations, "unobserved_seats": self.unobserved_seats,
                "unobserved_detections": self.unobserved_detections, "precision": self.precision,
                "recall": self.recall, "labels": [l.__dict__ for l in self.labels]}


@dataclass(frozen=True)
class _Place:
    """A detection's place on a true edge: which interval (or None) and position along it."""

    key: str
    pos: float            # metres along a straight edge, radians round a boundary
    interval: int | None  # index into the edge's free intervals


def along_segment(xy: np.ndarray, start_xy, end_xy, length_m: float) -> tuple[float, float]:
    """(distance of the point `xy` from the segment, its position along the segment from the start), metres."""
    p0, p1 = np.array(start_xy), np.array(end_xy)
    t = (p1 - p0) / length_m
    s = float(np.dot(xy - p0, t))
    return float(np.hypot(*(xy - (p0 + np.clip(s, 0.0, length_m) * t)))), s


def _on_structure(st: StructureTruth, loc: Pose2D, tol_m: float, tol_rad: float):
    """Best (distance, _Place) of `loc` on this structure's edges, or None."""
    best = None
    for e in st.edges:
        d, s = along_segment(loc.xy, e.start_xy, e.end_xy, e.length_m)
        if d > tol_m or abs(angle_diff(loc.yaw_rad, math.atan2(e.normal_xy[1], e.normal_xy[0]))) > tol_rad:
            continue
        iv = next((i for i, f in enumerate(e.free) if f.start_m - tol_m <= s <= f.end_m + tol_m), None)
        if best is None or d < best[0]:
            best = (d, _Place(f"{st.id}.{e.side}", s, iv))
    b = st.boundary
    if b is not None:
        r = loc.xy - np.array(b.center_xy)
        d = abs(float(np.hypot(*r)) - b.radius_m)
        ang = math.atan2(r[1], r[0])
        if d <= tol_m and abs(angle_diff(loc.yaw_rad, ang + math.pi)) <= tol_rad:
            atol = tol_m / b.radius_m
            iv = next((i for i, f in enumerate(b.free) if b.full_circle or
                       _in_arc(ang, f.start_rad - atol, f.end_rad + atol)), None)
            if best is None or d < best[0]:
                best = (d, _Place(f"{st.id}.round", ang, iv))
    return best


def _in_arc(a: float, lo: float, hi: float) -> bool:
    return (a - lo) % (2 * math.pi) <= (hi - lo)


def _counted_blocked(st: StructureTruth) -> list[tuple[str, float, float]]:
    out = []
    for e in st.edges:
        for k, b in enumerate(e.blocked):
            own_legs = all(n.startswith(f"{st.id}:leg") for n in b.blockers)
            at_end = k == 0 and not (e.free and e.free[0].start_m < b.start_m) or \
                k == len(e.blocked) - 1 and not (e.free and e.free[-1].end_m > b.end_m)
            if not (own_legs and at_end):
                out.append((f"{st.id}.{e.side}", b.start_m, b.end_m))
    if st.boundary is not None:
        out += [(f"{st.id}.round", b.start_rad, b.end_rad) for b in st.boundary.blocked]
    return out


def score(detections, truth: GroundTruth, solids: list[Solid], *, visibility=None,
          edge_tol_m: float = EDGE_TOL_M, heading_tol_deg: float = HEADING_TOL_DEG) -> Score:
    """Score `detections` (objects with a `.location` Pose2D) against `truth` (sim.oracle).

    `visibility`: optional (depth_m, T_world_camera, intrinsics, min_range_m, max_range_m) of the
    noise-free frame; with it, detections and seats whose box the camera saw nothing of are
    counted apart. Seats use the oracle's `observed_fraction` when it was set with `observe()`.
    """
    cfg = truth.config
    detections = list(detections)
    tol_rad = math.radians(heading_tol_deg)
    labels: list[Label] = []
    per_interval: dict[tuple[str, int], list[tuple[float, int, Pose2D]]] = {}
    placed: list[tuple[str, float, int]] = []
    unobs_det = 0
    for i, det in enumerate(detections):
        loc: Pose2D = det.location
        if visibility is not None:
            depth, T, K, rmin, rmax = visibility
            pts = box_samples(loc, cfg.box_width_m, cfg.box_depth_m, cfg.box_height_m, cfg.visibility_samples)
            if observed_fraction(pts, depth, T, K, rmin, rmax, cfg.visibility_depth_tolerance_m) == 0.0:
                labels.append(Label(i, "unobserved", "box not seen"))
                unobs_det += 1
                continue
        best = None
        for st in truth.structures:
            hit = _on_structure(st, loc, edge_tol_m, tol_rad)
            if hit and (best is None or hit[0] < best[0][0]):
                best = (hit, st)
        if best is None:
            labels.append(Label(i, "fp", "off_edge"))
            continue
        (_, place), st = best
        placed.append((place.key, place.pos, i))
        blockers = placement_blockers(solids, loc, cfg)
        if blockers:
            labels.append(Label(i, "fp", "blocked by " + ", ".join(blockers), st.id, place.key))
        elif place.interval is None:
            labels.append(Label(i, "fp", "corner", st.id, place.key))
        else:
            per_interval.setdefault((place.key, place.interval), []).append((place.pos, i, loc))
            labels.append(Label(i, "tp", "seat", st.id, place.key))  # may become a duplicate below
    verdict = {l.index: l for l in labels}
    tp = dup = fn = unobs_seats = 0
    for st in truth.structures:
        groups = [(f"{st.id}.{e.side}", k, f.seats) for e in st.edges for k, f in enumerate(e.free)]
        if st.boundary is not None:
            groups += [(f"{st.id}.round", k, f.seats) for k, f in enumerate(st.boundary.free)]
        seats_by_group = _seats_by_group(st)
        for key, k, n_seats in groups:
            chosen: list[np.ndarray] = []
            for pos, i, loc in sorted(per_interval.get((key, k), []), key=lambda x: x[0]):
                box = oriented_box_corners(loc.advanced(cfg.box_depth_m / 2).xy, loc.yaw_rad,
                                           cfg.box_depth_m, cfg.box_width_m)
                if len(chosen) < n_seats and not any(polygons_overlap(box, c, 1e-6) for c in chosen):
                    chosen.append(box)
                else:
                    verdict[i] = Label(i, "duplicate", "interval already full", st.id, key)
            seats = seats_by_group.get((key, k), [])
            unseen = sum(1 for s in seats if s.observed_fraction == 0.0)
            unobs_seats += unseen
            tp += len(chosen)
            dup += sum(1 for pos, i, loc in per_interval.get((key, k), []) if verdict[i].verdict == "duplicate")
            fn += max(0, n_seats - unseen - len(chosen))
    # Only a false positive is "on" a blocked stretch: a true positive or duplicate is free in the
    # true geometry, even where it lies within the position tolerance of the stretch (e.g. exactly
    # at the end of the free interval next to it).
    wrong = [(k, p) for k, p, i in placed if verdict[i].verdict == "fp"]
    tn = 0
    for st in truth.structures:
        for key, a, b in _counted_blocked(st):
            hit = any(k == key and (_in_arc(p, a, b) if key.endswith(".round") else a <= p <= b) for k, p in wrong)
            tn += 0 if hit else 1
    fp = sum(1 for l in verdict.values() if l.verdict == "fp")
    for i, l in verdict.items():
        if l.verdict in ("tp", "duplicate"):
            verdict[i] = dataclasses.replace(l, floor_clear_truth=not clear_floor_blockers(solids, detections[i].location,
                                                                                           cfg))
    return Score(tp, fp, tn, fn, dup, len(truth.seats), unobs_seats, unobs_det,
                 tuple(verdict[i] for i in sorted(verdict)))


def floor_agreement(candidates, labels) -> dict:
    """Perception's clear-floor verdict on the true positives against the oracle's ADA flag at the
    same locations: how many TPs the oracle finds blocked (`tp_floor_blocked_truth`) and perception
    reported blocked (`tp_floor_blocked`); `agree` (both the same), `missed_block` (perception clear,
    the oracle blocked: the unsafe disagreement), `extra_block` (perception blocked, the oracle clear;
    perception checks up to the seated user's head, the oracle below the knee height) and
    `unseen` (perception did not see that floor)."""
    out = dict.fromkeys(("tp_floor_blocked_truth", "tp_floor_blocked", "agree", "missed_block", "extra_block",
                         "unseen"), 0)
    for l in labels:
        if l.verdict != "tp":
            continue
        mine, true = candidates[l.index].floor_clear, l.floor_clear_truth
        out["tp_floor_blocked_truth"] += true is False
        out["tp_floor_blocked"] += mine is False
        if mine is None:
            out["unseen"] += 1
        elif mine == true:
            out["agree"] += 1
        elif mine:
            out["missed_block"] += 1
        else:
            out["extra_block"] += 1
    return out


def _seats_by_group(st: StructureTruth) -> dict[tuple[str, int], list]:
    out: dict[tuple[str, int], list] = {}
    for s in st.seats:
        if s.offset_m is not None:
            e = next(e for e in st.edges if e.side == s.side)
            k = next((i for i, f in enumerate(e.free) if f.start_m - 1e-6 <= s.offset_m <= f.end_m + 1e-6), None)
            key = f"{st.id}.{s.side}"
        else:
            b = st.boundary
            k = next((i for i, f in enumerate(b.free) if b.full_circle or _in_arc(s.angle_rad, f.start_rad - 1e-6,
                                                                                    f.end_rad + 1e-6)), None)
            key = f"{st.id}.round"
        if k is not None:
            out.setdefault((key, k), []).append(s)
    return out
