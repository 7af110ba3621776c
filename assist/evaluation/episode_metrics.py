"""What one autonomous episode measured, computed from its record (assist/docking/record.py), the
ground truth and the exact map: outcome, the true seat of the chosen location, final error against
that seat's exact dock pose, clearance, collisions, path, timing. The control code never sees this."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from assist.evaluation.truth_match import seat_for, within_dock_tolerance
from common.geometry import Pose2D, angle_diff


@dataclass(frozen=True)
class SeenLocation:
    """A docking location the episode perceived at its start, in the world frame (for pictures and reports)."""

    key: str
    location: Pose2D
    status: str        # free / unobserved
    confidence: float

    def to_dict(self) -> dict:
        return {"key": self.key, "location": self.location.to_dict(), "status": self.status,
                "confidence": self.confidence}


@dataclass(frozen=True)
class EpisodeResult:
    outcome: str
    reason: str
    success: bool                   # the truth's verdict: docked within tolerance of the true seat, no collision
    chosen: str | None              # candidate key
    chosen_location_world: Pose2D | None
    seat: str | None                # the oracle seat the chosen location stands for (assist/evaluation/truth_match.py)
    lateral_error_m: float | None   # true final pose vs that seat's exact dock pose, across the approach line
    longitudinal_error_m: float | None
    heading_error_deg: float | None
    min_clearance_m: float | None   # chair footprint to the nearest obstacle (exact map), over the track
    collisions: tuple = ()
    path_length_m: float = 0.0      # driven (true track)
    reverse_m: float = 0.0
    cusps: int = 0                  # gear changes driven
    duration_s: float = 0.0         # simulated
    wall_s: float = 0.0
    replans: int = 0
    tries: int = 0
    log: tuple = ()
    perception_ms_median: float | None = None
    planning_ms_median: float | None = None
    candidates_world: tuple = ()    # SeenLocation: what the first perception offered, world frame
    track: object = field(default=None, repr=False, compare=False)
    outside_free_m: float | None = None   # how far the chosen location lay outside its true free interval

    def to_dict(self) -> dict:
        d = {k: getattr(self, k) for k in self.__dataclass_fields__ if k != "track"}
        d["chosen_location_world"] = self.chosen_location_world.to_dict() if self.chosen_location_world else None
        d["collisions"] = [c.to_dict() for c in self.collisions]
        d["log"] = [list(e) for e in self.log]
        d["candidates_world"] = [c.to_dict() for c in self.candidates_world]
        return d


def _gear_changes(track, v_min_mps: float = 0.02) -> int:
    """Gear changes in the commands sent, ignoring speeds below `v_min_mps` (settling creep)."""
    signs = [1 if v > 0 else -1 for v, _ in track.cmd if abs(v) >= v_min_mps]
    return sum(1 for a, b in zip(signs, signs[1:]) if a != b)


def _driven(track) -> tuple[float, float]:
    if len(track.true) < 2:
        return 0.0, 0.0
    P = np.array(track.true)
    d = np.diff(P[:, :2], axis=0)
    step = np.hypot(d[:, 0], d[:, 1])
    fwd = np.cos(P[:-1, 2]) * d[:, 0] + np.sin(P[:-1, 2]) * d[:, 1]
    return float(step.sum()), float(step[fwd < 0].sum())


def episode_metrics(record, truth, stack, exact_validity_for=None) -> EpisodeResult:
    """The episode's figures against the ground truth. `exact_validity_for(poses)`: the footprint
    validity on the exact map covering the driven track (assist/evaluation/exact_map.py), for the
    clearance; None leaves the clearance out.

    `success` is the truth's verdict, never the chair's: it said docked, touched nothing, and its true
    final pose lies within the docking tolerance of the true seat's exact dock pose
    (truth_match.within_dock_tolerance)."""
    chair = stack.chair
    track = record.track
    chosen_world = record.chosen_o2w.compose(record.chosen.location) \
        if record.chosen is not None and record.chosen_o2w is not None else None
    ref = lat = lon = head = None
    if chosen_world is not None:
        ref = seat_for(truth, chosen_world, chair)
    if ref is not None:
        final = record.final_true.relative_to(ref.dock)
        lat, lon = final.y_m, final.x_m
        head = math.degrees(angle_diff(record.final_true.yaw_rad, ref.dock.yaw_rad))
    length, rev = _driven(track)
    clearance = None
    if exact_validity_for is not None and track.true:
        exact = exact_validity_for([Pose2D(*p) for p in track.true])
        clearance = min(exact.clearance_m(*p) for p in track.true)
    med = lambda xs: float(np.median(xs)) if xs else None  # noqa: E731
    o2w = record.candidates_o2w
    seen = tuple(SeenLocation(c.key, o2w.compose(c.location), c.status, c.confidence)
                 for c in record.candidates) if o2w is not None else ()
    return EpisodeResult(
        outcome=record.outcome, reason=record.reason,
        success=record.outcome == "docked" and not track.contacts and ref is not None
        and within_dock_tolerance(lat, lon, head, stack.episode, chair, stack.perception.box_depth_m),
        chosen=record.chosen.key if record.chosen else None, chosen_location_world=chosen_world,
        seat=ref.seat_id if ref else None, lateral_error_m=lat, longitudinal_error_m=lon, heading_error_deg=head,
        min_clearance_m=clearance, collisions=tuple(track.contacts), path_length_m=length, reverse_m=rev,
        cusps=_gear_changes(track), duration_s=record.duration_s, wall_s=record.wall_s, replans=record.replans,
        tries=record.tries, log=record.log, perception_ms_median=med(record.perception_ms),
        planning_ms_median=med(record.planning_ms), candidates_world=seen, track=track,
        outside_free_m=ref.outside_m if ref else None)
