"""Frozen data passed out of the planner: contacts, paths, trajectories, docking plans.

Arrays inside these dataclasses are made read-only so a plan cannot change after it was checked.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from common.geometry import Pose2D, wrap_angle


def _frozen(a, dtype=float) -> np.ndarray:
    a = np.array(a, dtype=dtype)
    a.setflags(write=False)
    return a


@dataclass(frozen=True)
class Contact:
    """One occupied cell a body part touches."""

    part: str
    layer: str          # "low" or "high"
    x_m: float          # centre of the occupied cell
    y_m: float
    label: str = ""     # what the cell holds, when the map knows (polygon maps)


@dataclass(frozen=True, eq=False)
class Path:
    """A sampled Reeds-Shepp path of the base origin.

    `directions[k]` is the gear (+1 forward, -1 reverse) of the motion from sample k to k+1 (the last
    sample repeats the one before); `curvature_1pm[k]` is d(yaw)/d(distance travelled) on that stretch.
    A cusp is a sample where the gear changes. `approach_index` is the sample where the straight final
    approach (staging -> dock) begins; it equals the last index when the path has none.
    """

    poses: np.ndarray            # (N,3) x, y, yaw
    s_m: np.ndarray              # (N,) distance travelled
    directions: np.ndarray       # (N,) int8 +1 / -1
    curvature_1pm: np.ndarray    # (N,)
    cusp_indices: tuple[int, ...]
    approach_index: int
    waypoints: tuple[Pose2D, ...]
    source: str = ""             # "direct-rs", "direct-dubins", or the OMPL planner's name

    def __post_init__(self):
        object.__setattr__(self, "poses", _frozen(self.poses))
        object.__setattr__(self, "s_m", _frozen(self.s_m))
        object.__setattr__(self, "directions", _frozen(self.directions, np.int8))
        object.__setattr__(self, "curvature_1pm", _frozen(self.curvature_1pm))
        n = len(self.poses)
        if self.poses.ndim != 2 or self.poses.shape[1] != 3 or n < 1:
            raise ValueError("Path.poses must be (N,3) with N >= 1")
        if not (len(self.s_m) == len(self.directions) == len(self.curvature_1pm) == n):
            raise ValueError("Path arrays must all have one entry per pose")
        if not 0 <= self.approach_index <= n - 1:
            raise ValueError("Path.approach_index out of range")

    @property
    def length_m(self) -> float:
        return float(self.s_m[-1])

    @property
    def reverse_length_m(self) -> float:
        ds = np.diff(self.s_m)
        return float(ds[self.directions[:-1] < 0].sum())

    @property
    def cusps(self) -> int:
        return len(self.cusp_indices)

    @property
    def start(self) -> Pose2D:
        return Pose2D(*self.poses[0])

    @property
    def end(self) -> Pose2D:
        return Pose2D(*self.poses[-1])

    def cost(self, reverse_weight: float, cusp_penalty_m: float) -> float:
        return self.length_m + reverse_weight * self.reverse_length_m + cusp_penalty_m * self.cusps

    def summary(self) -> dict:
        return {"length_m": round(self.length_m, 4), "reverse_length_m": round(self.reverse_length_m, 4),
                "cusps": self.cusps, "samples": len(self.poses), "source": self.source}


@dataclass(frozen=True)
class TrajectorySample:
    t_s: float
    x_m: float
    y_m: float
    yaw_rad: float
    v_mps: float          # signed: negative when reversing
    omega_radps: float
    direction: int

    @property
    def pose(self) -> Pose2D:
        return Pose2D(self.x_m, self.y_m, self.yaw_rad)


@dataclass(frozen=True)
class Piece:
    """A stretch of the trajectory timed by one Ruckig move (split at cusps and at the staging pose)."""

    kind: str               # "forward", "reverse" or "approach"
    direction: int
    t0_s: float
    duration_s: float
    length_m: float
    v_cap_mps: float        # the speed limit used: the kind's v_max, lowered so |omega| <= omega_max
    a_max_mps2: float
    j_max_mps3: float
    v_start_mps: float      # speed (magnitude) at the piece's start and end
    v_end_mps: float


@dataclass(frozen=True, eq=False)
class Trajectory:
    """Time-stamped states at the controller rate; the last sample is exactly the end of the path.

    `v_mps`, `accel_mps2`, `jerk_mps3` are signed along the chair's x axis (negative when reversing
    and speeding up); `omega_radps` is the yaw rate. `yaw_rad` is wrapped to [-pi, pi).
    """

    t_s: np.ndarray
    x_m: np.ndarray
    y_m: np.ndarray
    yaw_rad: np.ndarray
    v_mps: np.ndarray
    omega_radps: np.ndarray
    accel_mps2: np.ndarray
    jerk_mps3: np.ndarray
    direction: np.ndarray
    pieces: tuple[Piece, ...]
    _yaw_unwrapped: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        for name in ("t_s", "x_m", "y_m", "yaw_rad", "v_mps", "omega_radps", "accel_mps2", "jerk_mps3"):
            object.__setattr__(self, name, _frozen(getattr(self, name)))
        object.__setattr__(self, "direction", _frozen(self.direction, np.int8))
        object.__setattr__(self, "_yaw_unwrapped", _frozen(np.unwrap(self.yaw_rad)))
        n = len(self.t_s)
        if n < 1 or any(len(getattr(self, k)) != n for k in ("x_m", "y_m", "yaw_rad", "v_mps", "omega_radps",
                                                            "accel_mps2", "jerk_mps3", "direction")):
            raise ValueError("Trajectory arrays must be non-empty and of equal length")
        if n > 1 and np.any(np.diff(self.t_s) <= 0):
            raise ValueError("Trajectory.t_s must increase strictly")

    @property
    def duration_s(self) -> float:
        return float(self.t_s[-1])

    @property
    def poses(self) -> np.ndarray:
        return np.stack([self.x_m, self.y_m, self.yaw_rad], 1)

    def index_at(self, t_s: float) -> int:
        """Index of the last sample at or before t (clamped to the trajectory)."""
        return int(np.clip(np.searchsorted(self.t_s, t_s, side="right") - 1, 0, len(self.t_s) - 1))

    def at_time(self, t_s: float) -> TrajectorySample:
        """State at time t, linearly interpolated between samples (clamped to [0, duration])."""
        if not math.isfinite(t_s):
            raise ValueError(f"time must be finite, got {t_s!r}")
        t = min(max(float(t_s), 0.0), self.duration_s)
        k = self.index_at(t)
        if k >= len(self.t_s) - 1:
            k, w = len(self.t_s) - 1, 0.0
            k1 = k
        else:
            k1 = k + 1
            w = (t - self.t_s[k]) / (self.t_s[k1] - self.t_s[k])
        lerp = lambda a: float(a[k] + w * (a[k1] - a[k]))  # noqa: E731
        return TrajectorySample(t, lerp(self.x_m), lerp(self.y_m), float(wrap_angle(lerp(self._yaw_unwrapped))),
                                lerp(self.v_mps), lerp(self.omega_radps), int(self.direction[k]))

    sample = at_time

    def summary(self) -> dict:
        return {"duration_s": round(self.duration_s, 3), "samples": len(self.t_s),
                "max_speed_mps": round(float(np.abs(self.v_mps).max()), 4),
                "max_omega_radps": round(float(np.abs(self.omega_radps).max()), 4),
                "pieces": [{"kind": p.kind, "t0_s": round(p.t0_s, 3), "duration_s": round(p.duration_s, 3),
                            "length_m": round(p.length_m, 4), "v_cap_mps": round(p.v_cap_mps, 4)} for p in self.pieces]}


@dataclass(frozen=True, eq=False)
class DockingPlan:
    """A timed, checked path from the start through the staging pose to the dock pose."""

    start: Pose2D
    staging: Pose2D
    dock: Pose2D
    path: Path
    trajectory: Trajectory
    cost: float
    timings_ms: dict
    candidates: int           # paths considered (direct curves and OMPL solutions)

    @property
    def planner(self) -> str:
        return self.path.source

    def summary(self) -> dict:
        return {"planner": self.planner, "cost": round(self.cost, 4), **self.path.summary(),
                "duration_s": round(self.trajectory.duration_s, 3), "candidates": self.candidates,
                "time_ms": {k: round(v, 3) for k, v in self.timings_ms.items()},
                "start": self.start.to_dict(), "staging": self.staging.to_dict(), "dock": self.dock.to_dict(),
                "waypoints": [w.to_dict() for w in self.path.waypoints],
                "trajectory": self.trajectory.summary()}
