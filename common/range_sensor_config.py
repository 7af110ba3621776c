"""Range sensors round the wheelchair's base: their datasheet model, where they are mounted, the
rays that stand in for each sensor's cone, and what one reading holds.

Shared by the simulator (sim/range_sensors.py casts the rays in PyBullet) and the control code
(assist/docking/range_sensing.py turns readings into map rays and a speed limit), which never sees
the simulator: a `RangeReading` carries everything the control side needs to interpret it.
Numbers and their datasheet sources are in config/range_sensors.yaml.

Sensor frame: x along the cone's axis, y left, z up. A mount turns it by `yaw_deg` about the base's
z axis and tilts the axis up by `pitch_deg` (positive looks up).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from common.config import FieldProblem, param


@dataclass(frozen=True)
class RangeSensorModel:
    """One range-sensor part as its datasheet describes it (see config/range_sensors.yaml)."""

    name: str = "ST VL53L1X"
    min_range_m: float = param(0.04, ge=0.0, le=1.0, doc="closer targets read as this")
    max_range_m: float = param(3.6, gt=0.0, le=10.0, doc="farthest echo reported; beyond, no echo")
    free_range_m: float = param(0.8, gt=0.0, le=10.0, doc="a no-echo reading vouches for free space this far")
    half_angle_deg: float = param(13.5, gt=0.0, le=45.0, doc="half the full field of view")
    rate_hz: float = param(9.5, gt=0.0, le=100.0, doc="measurements per second")
    sigma_m: float = param(0.010, ge=0.0, le=0.5, doc="range noise, constant part (1 sigma)")
    sigma_per_m: float = param(0.0, ge=0.0, le=0.2, doc="range noise growing with the range (1 sigma per metre)")
    resolution_m: float = param(0.001, ge=0.0, le=0.1, doc="reported range step; 0 leaves it continuous")
    dropout_probability: float = param(0.06, ge=0.0, le=1.0, doc="a target in range reported as no echo")
    rings: int = param(2, ge=1, le=8, doc="rings of rays round the axis approximating the cone")
    rays_per_ring: int = param(8, ge=4, le=64)

    def check(self):
        if self.max_range_m <= self.min_range_m:
            raise FieldProblem("max_range_m", "must exceed min_range_m")
        if not self.min_range_m < self.free_range_m <= self.max_range_m:
            raise FieldProblem("free_range_m", "must lie above min_range_m and not beyond max_range_m")

    @property
    def half_angle_rad(self) -> float:
        return math.radians(self.half_angle_deg)

    @property
    def period_s(self) -> float:
        return 1.0 / self.rate_hz

    def sigma_at_m(self, range_m: float) -> float:
        """Range noise (1 sigma) at `range_m`."""
        return self.sigma_m + self.sigma_per_m * range_m


@dataclass(frozen=True)
class RangeSensorMount:
    """Where one sensor sits on the base (frame: drive-axle midpoint on the floor, x forward, z up)."""

    name: str
    x_m: float = param()
    y_m: float = param()
    z_m: float = param(gt=0.0, le=1.5)
    yaw_deg: float = param(ge=-180.0, le=180.0, doc="axis heading, counter-clockwise from forward")
    pitch_deg: float = param(0.0, ge=-45.0, le=45.0, doc="axis elevation, positive looks up")

    @property
    def yaw_rad(self) -> float:
        return math.radians(self.yaw_deg)

    @property
    def pitch_rad(self) -> float:
        return math.radians(self.pitch_deg)

    @property
    def position_m(self) -> np.ndarray:
        return np.array([self.x_m, self.y_m, self.z_m])

    def rotation(self) -> np.ndarray:
        """3x3 matrix turning sensor-frame directions into the base frame: pitch up, then yaw."""
        cy, sy = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        cp, sp = math.cos(self.pitch_rad), math.sin(self.pitch_rad)
        yaw = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
        pitch_up = np.array([[cp, 0.0, -sp], [0.0, 1.0, 0.0], [sp, 0.0, cp]])
        return yaw @ pitch_up


@dataclass(frozen=True)
class RangeSensorsConfig:
    """config/range_sensors.yaml: one sensor model and the sensors round the base."""

    model: RangeSensorModel = param(default_factory=RangeSensorModel)
    sensors: tuple[RangeSensorMount, ...] = param(default_factory=tuple)

    def check(self):
        names = [s.name for s in self.sensors]
        if len(set(names)) != len(names):
            raise FieldProblem("sensors", f"names must be unique, got {names}")
        h = self.model.half_angle_deg
        for i, s in enumerate(self.sensors):
            lower_rad = math.radians(s.pitch_deg - h)
            # A single range cannot tell the floor from an obstacle, so the cone must not reach it.
            if lower_rad < 0.0 and s.z_m / math.sin(-lower_rad) <= self.model.max_range_m:
                raise FieldProblem(f"sensors[{i}]", f"{s.name}: the cone's lower edge ({s.pitch_deg - h:.1f} deg) "
                                   f"meets the floor within max_range_m; tilt it up or mount it higher")
            if s.pitch_deg + h >= 90.0:
                raise FieldProblem(f"sensors[{i}]", f"{s.name}: the cone reaches past the vertical")


@dataclass(frozen=True)
class RangeReading:
    """One sensor's measurement: `range_m` to the nearest echo, or None when it reported no target.

    It carries its sensor's geometry, so a reader needs nothing else to interpret it: `sigma_m` is
    the part's range noise (1 sigma) at this range. `time_s` is when it was measured: the sensor
    ranges at its own rate, and a reading stays current for one `period_s`."""

    name: str
    range_m: float | None
    mount: RangeSensorMount
    half_angle_rad: float
    max_range_m: float
    free_range_m: float
    period_s: float
    time_s: float
    sigma_m: float = 0.0

    @property
    def echo(self) -> bool:
        return self.range_m is not None


def cone_directions(half_angle_rad: float, rings: int, rays_per_ring: int) -> np.ndarray:
    """(1 + rings * rays_per_ring, 3) unit vectors in the sensor frame: the axis first, then rings
    at half_angle * i / rings. Each ring starts straight down and goes round through left, so the
    outer ring holds the cone's lower edge exactly (the ray that would meet the floor first)."""
    out = [np.array([1.0, 0.0, 0.0])]
    phase = -math.pi / 2 + 2 * math.pi * np.arange(rays_per_ring) / rays_per_ring
    for i in range(1, rings + 1):
        a = half_angle_rad * i / rings
        out.extend(np.column_stack([np.full(rays_per_ring, math.cos(a)), math.sin(a) * np.cos(phase),
                                    math.sin(a) * np.sin(phase)]))
    return np.asarray(out)
