"""The small frozen dataclasses perception hands to the rest of dockassist (all JSON-ready via to_dict)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from common.geometry import Pose2D


def _r(v, nd=4):
    """Round floats for JSON (millimetre-level output, readable)."""
    if v is None:
        return None
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (int, np.integer)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        return round(float(v), nd) if math.isfinite(v) else None
    if isinstance(v, (list, tuple, np.ndarray)):
        return [_r(x, nd) for x in v]
    return v


@dataclass(frozen=True)
class CameraIntrinsics:
    """Pinhole intrinsics of the depth image in pixels (u = fx x / z + cx, column index)."""

    fx: float
    fy: float
    cx: float
    cy: float
    width_px: int
    height_px: int

    def __post_init__(self):
        for n in ("fx", "fy", "cx", "cy"):
            v = getattr(self, n)
            if not isinstance(v, (int, float, np.floating, np.integer)) or not math.isfinite(v):
                raise ValueError(f"CameraIntrinsics.{n} must be a finite number, got {v!r}")
        if self.fx <= 0 or self.fy <= 0:
            raise ValueError("CameraIntrinsics: fx and fy must be positive")
        if int(self.width_px) < 1 or int(self.height_px) < 1:
            raise ValueError("CameraIntrinsics: width_px and height_px must be positive")

    def to_dict(self) -> dict:
        return {"fx": self.fx, "fy": self.fy, "cx": self.cx, "cy": self.cy,
                "width_px": int(self.width_px), "height_px": int(self.height_px)}


@dataclass(frozen=True)
class Edge:
    """One straight edge of a rectangular top (kind "line") or the whole boundary of a round one ("circle").

    `support` is the fraction of the edge's length confirmed as a real edge: inside it the top was seen,
    and the camera saw past it (not cut by the image border, the range limit or something in front).
    `observed_intervals` are the confirmed stretches as arc-length (s0, s1) from `start_xy`
    (for a circle: counter-clockwise from angle 0). `partial` marks an edge whose true length is unknown
    because one of its ends was not seen as a corner. `unseeable_intervals` are the stretches no sensor
    could have confirmed (a top there would lie beyond the grazing angle of its returns); on a straight
    edge confirmed over at least a box width they carry locations, as the edge's line runs on."""

    index: int
    kind: Literal["line", "circle"]
    start_xy: tuple[float, float]
    end_xy: tuple[float, float]
    length_m: float
    support: float
    partial: bool
    observed_intervals: tuple[tuple[float, float], ...] = ()
    free_intervals: tuple[tuple[float, float], ...] = ()
    unseeable_intervals: tuple[tuple[float, float], ...] = ()

    def to_dict(self) -> dict:
        return {"index": self.index, "kind": self.kind, "start_xy": _r(self.start_xy), "end_xy": _r(self.end_xy),
                "length_m": _r(self.length_m), "support": _r(self.support, 3), "partial": self.partial,
                "observed_intervals": _r(self.observed_intervals), "free_intervals": _r(self.free_intervals),
                "unseeable_intervals": _r(self.unseeable_intervals)}


@dataclass(frozen=True)
class Structure:
    """A candidate docking surface: a horizontal top at table height (III-A), with its shape (III-B)
    and outline (III-C / III-D) in the output frame."""

    id: int
    shape: Literal["rectangular", "circular"]
    height_m: float
    n_points: int
    plane_rms_m: float
    tilt_deg: float
    area_m2: float
    hull_xy: tuple[tuple[float, float], ...]
    edges: tuple[Edge, ...]
    corners: tuple[tuple[float, float], ...] | None = None
    center_xy: tuple[float, float] | None = None
    radius_m: float | None = None

    def to_dict(self) -> dict:
        d = {"id": self.id, "shape": self.shape, "height_m": _r(self.height_m), "n_points": self.n_points,
             "plane_rms_m": _r(self.plane_rms_m, 5), "tilt_deg": _r(self.tilt_deg, 2), "area_m2": _r(self.area_m2, 3),
             "edges": [e.to_dict() for e in self.edges]}
        if self.shape == "rectangular":
            d["corners"] = _r(self.corners)
        else:
            d["center_xy"], d["radius_m"] = _r(self.center_xy), _r(self.radius_m)
        return d


@dataclass(frozen=True)
class DockingCandidate:
    """A safe docking location under an edge (III-E) with its observation evidence.

    `location`: the edge point at the middle of the box's outer face; yaw points under the table.
    `status`: "free" when enough of the box volume was seen empty, "unobserved" when the camera's
    rays did not reach it (no points block it, but it was not seen either: never silently safe).
    `floor_clear`: the ADA clear floor space in front of the edge (30 x 48 in, up to the seated
    user's head) seen free (True), seen blocked (False: the knee space may be free, but the chair
    cannot stand in front of it; confidence 0) or not seen (None).
    `hidden_fraction`: the share of the box volume hidden behind something standing beneath the top
    (a pedestal, a panel, a leg or a pushed-in chair seen in front of it)."""

    structure_id: int
    edge_index: int
    location: Pose2D
    dock_pose: Pose2D
    staging_pose: Pose2D
    method: Literal["sequential", "object"]
    status: Literal["free", "unobserved"]
    confidence: float
    observed_fraction: float
    edge_support: float
    points_in_box: int
    floor_clear: bool | None
    box_corners: tuple[tuple[float, float], ...]
    arc_position_m: float = 0.0
    hidden_fraction: float = 0.0

    def to_dict(self) -> dict:
        return {"structure_id": self.structure_id, "edge_index": self.edge_index,
                "x_m": _r(self.location.x_m), "y_m": _r(self.location.y_m), "yaw_rad": _r(self.location.yaw_rad),
                "method": self.method, "status": self.status, "confidence": _r(self.confidence, 3),
                "observed_fraction": _r(self.observed_fraction, 3),
                "hidden_fraction": _r(self.hidden_fraction, 3), "edge_support": _r(self.edge_support, 3),
                "points_in_box": self.points_in_box, "floor_clear": self.floor_clear,
                "dock_pose": {k: _r(v) for k, v in self.dock_pose.to_dict().items()},
                "staging_pose": {k: _r(v) for k, v in self.staging_pose.to_dict().items()},
                "box_corners": _r(self.box_corners), "arc_position_m": _r(self.arc_position_m)}


@dataclass(frozen=True)
class Refusal:
    """Why perception could not (fully) answer: a stable machine `code` and a sentence for people."""

    code: str
    message: str
    # The locations the refusal concerns, where there are some (floor_space_blocked: those dropped).
    locations: tuple = ()

    def to_dict(self) -> dict:
        d = {"code": self.code, "message": self.message}
        if self.locations:
            d["locations"] = [{"x_m": p.x_m, "y_m": p.y_m, "yaw_rad": p.yaw_rad} for p in self.locations]
        return d


@dataclass(frozen=True)
class FrameInfo:
    """The output frame and how it was obtained.

    source: "world" (pose given), "floor" (floor plane estimated from the cloud), "height_pitch"
    (from the given camera height and pitch) or "unverified" (none of these: heights unknown)."""

    source: Literal["world", "floor", "height_pitch", "unverified"]
    description: str
    T_frame_camera: tuple[tuple[float, ...], ...]
    camera_height_m: float | None = None
    camera_pitch_deg: float | None = None

    def to_dict(self) -> dict:
        return {"source": self.source, "description": self.description, "T_frame_camera": _r(self.T_frame_camera, 6),
                "camera_height_m": _r(self.camera_height_m), "camera_pitch_deg": _r(self.camera_pitch_deg, 2)}


@dataclass(frozen=True)
class PerceptionResult:
    structures: tuple[Structure, ...]
    candidates: tuple[DockingCandidate, ...]
    refusals: tuple[Refusal, ...]
    frame: FrameInfo
    timings_ms: dict = field(default_factory=dict)
    n_points_in: int = 0
    n_points_used: int = 0
    min_points_effective: float = 0.0

    @property
    def refusal_codes(self) -> tuple[str, ...]:
        return tuple(r.code for r in self.refusals)

    def to_dict(self) -> dict:
        return {"frame": self.frame.to_dict(),
                "structures": [s.to_dict() for s in self.structures],
                "locations": [c.to_dict() for c in self.candidates],
                "refusals": [r.to_dict() for r in self.refusals],
                "timings_ms": {k: _r(v, 2) for k, v in self.timings_ms.items()},
                "n_points_in": self.n_points_in, "n_points_used": self.n_points_used,
                "min_points_effective": _r(self.min_points_effective, 1)}
