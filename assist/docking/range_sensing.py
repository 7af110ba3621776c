"""The range sensors round the base, read by the control code: rays for the obstacle map, and the
speed the chair may keep toward what they see.

Readings arrive as plain data (`common.range_sensor_config.RangeReading`: the range or no echo,
with the sensor's mount and cone), so nothing here knows where they came from. A reading says
that its whole cone is free up to the range, and that something lies at the range somewhere on
the cone's cap; no echo says the cone is free as far as the part vouches for (`free_range_m`, the
datasheet's range for a dark target: config/range_sensors.yaml).
"""

from __future__ import annotations

import math
from typing import Iterable, Sequence

import numpy as np

from common.errors import InputError
from common.geometry import Pose2D, wrap_angle
from common.range_sensor_config import RangeReading, cone_directions
from common.robot import WheelchairConfig

_EMPTY_RAYS = (np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0, dtype=bool))
# The speed limit takes an echo this many sigmas of its noise nearer than read: one reading in 740
# is longer than that. Without it a chair held in reverse toward a wall crept into it on the noise
# (17 of 20 seeded runs of the test's wall, 0.6 cm deep at most, with 1 cm sigma).
NOISE_SIGMAS = 3.0


def _checked(readings) -> tuple[RangeReading, ...]:
    out = tuple(readings)
    for r in out:
        if not isinstance(r, RangeReading):
            raise InputError(f"range readings: expected RangeReading items, got {type(r).__name__}")
    return out


def _odom_rotation(odom: Pose2D, reading: RangeReading) -> np.ndarray:
    """Sensor frame to odometry frame (the chair is taken as standing level)."""
    c, s = math.cos(odom.yaw_rad), math.sin(odom.yaw_rad)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) @ reading.mount.rotation()


def mount_origin(odom: Pose2D, reading: RangeReading) -> np.ndarray:
    """The sensor's position in the odometry frame."""
    m = reading.mount
    c, s = math.cos(odom.yaw_rad), math.sin(odom.yaw_rad)
    return np.array([odom.x_m + c * m.x_m - s * m.y_m, odom.y_m + s * m.x_m + c * m.y_m, m.z_m])


def reading_rays(readings: Iterable[RangeReading], odom: Pose2D, rings: int = 1,
                 rays_per_ring: int = 8) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The readings as map evidence in the odometry frame: (origins (N,3), ends (N,3), hit (N,) bool),
    the arrays `OccupancyGrid.with_rays` takes. Every ray starts at its sensor's mount.

    No echo: rays across the cone (its axis and `rings` rings of `rays_per_ring`), free to
    `free_range_m`. An echo at range r: one hit ray along the top edge of the cone, ending at r,
    and free rays across the rest of the cone ending at that hit's horizontal distance.

    Why the top edge: the echo's direction inside the cone is unknown, and a table top caught by
    the cone's upper part, placed lower, would put an obstacle into the map's low layer beneath the
    table, where the footrest and knees must go when docking (approaching a 0.74 m table, the
    front sensors read its underside at 1.32 m along their top edge from 0.9 m before the edge
    on; with the hit there it lies at 0.71 m, in the high layer, where the top is). At the top
    edge it can only lie higher than what echoed; a wall or a leg, which stands through the whole
    cone, still lands in the low layer when near (within 1.2 m with the shipped mounts) and is
    placed a little closer than it is (r cos 27 deg). The free rays stop at that distance so that
    no ray of the same reading clears the cell its hit marks. The default pattern (the axis and
    one ring of 8) is a subset of the simulator's rays, so in simulation no free ray passes
    through what the sensor's own rays missed."""
    readings = _checked(readings)
    if not isinstance(odom, Pose2D):
        raise InputError(f"reading_rays: expected the odometry pose as a Pose2D, got {type(odom).__name__}")
    if not readings:
        return _EMPTY_RAYS
    origins, ends, hits = [], [], []
    for r in readings:
        R = _odom_rotation(odom, r)
        o = mount_origin(odom, r)
        dirs = cone_directions(r.half_angle_rad, rings, rays_per_ring) @ R.T
        if r.range_m is None:
            lengths, hit = np.full(len(dirs), r.free_range_m), np.zeros(len(dirs), dtype=bool)
        else:
            top = R @ np.array([math.cos(r.half_angle_rad), 0.0, math.sin(r.half_angle_rad)])
            keep = np.linalg.norm(dirs - top, axis=1) > 1e-9
            dirs = np.vstack([dirs[keep], top])
            reach = r.range_m * math.hypot(top[0], top[1])
            horizontal = np.maximum(np.hypot(dirs[:, 0], dirs[:, 1]), 1e-12)
            lengths = np.minimum(r.range_m, reach / horizontal)
            lengths[-1] = r.range_m
            hit = np.zeros(len(dirs), dtype=bool)
            hit[-1] = True
        origins.append(np.repeat(o[None, :], len(dirs), axis=0))
        ends.append(o + dirs * lengths[:, None])
        hits.append(hit)
    return np.vstack(origins), np.vstack(ends), np.concatenate(hits)


def stopping_distance_m(speed_mps: float, brake_decel_mps2: float, period_s: float) -> float:
    """Travel before the chair stands still: one sensor period at speed (the reading may be that
    old, and the next one that far off), then braking at `brake_decel_mps2`."""
    v = abs(speed_mps)
    return v * v / (2.0 * brake_decel_mps2) + v * period_s


def _speed_for_distance(distance_m: float, brake_decel_mps2: float, period_s: float) -> float:
    """The largest speed whose stopping distance fits in `distance_m` (inverse of the above)."""
    if distance_m <= 0.0:
        return 0.0
    if math.isinf(distance_m):
        return math.inf
    a, t = brake_decel_mps2, period_s
    return a * (math.sqrt(t * t + 2.0 * distance_m / a) - t)


def _cap_azimuths(r: RangeReading, rho: float, half_width_m: float) -> list[float]:
    """Azimuths (base frame) on the cone's horizontal span where the gap to the chair's outline can
    be smallest: the span's ends, straight ahead and behind, and the crossings of the chair's sides."""
    m = r.mount
    span = math.asin(min(1.0, math.sin(r.half_angle_rad) / max(math.cos(m.pitch_rad), 1e-9)))
    cands = [m.yaw_rad - span, m.yaw_rad + span]
    for az in (0.0, math.pi):
        if abs(wrap_angle(az - m.yaw_rad)) <= span:
            cands.append(az)
    for side in (half_width_m, -half_width_m):
        q = (side - m.y_m) / rho
        if abs(q) <= 1.0:
            for az in (math.asin(q), math.pi - math.asin(q)):
                if abs(wrap_angle(az - m.yaw_rad)) <= span:
                    cands.append(az)
    return cands


def free_travel_m(readings: Iterable[RangeReading], direction: int, chair: WheelchairConfig) -> float:
    """How far the chair's outline may go straight forward (`direction` +1) or back (-1) before it
    could meet what the sensors facing that way report: an echo, or for no echo the range the
    sensor vouches for. inf when no sensor faces that way or nothing they could see is in the way.

    Conservative in the unknowns of a single range: the echo is taken NOISE_SIGMAS of its noise
    nearer than read, put at the smallest horizontal distance any point of the cone at that range
    has, and at every azimuth of the cone's span that lies within the chair's width. Arcs are
    taken as straight (the map check of the safety filter follows the arc)."""
    if direction not in (1, -1):
        raise InputError(f"free_travel_m: direction must be +1 (forward) or -1 (back), got {direction!r}")
    ahead = chair.front_m if direction > 0 else chair.rear_m
    behind = chair.rear_m if direction > 0 else chair.front_m
    hw = chair.half_width_m
    best = math.inf
    for r in _checked(readings):
        m = r.mount
        if direction * math.cos(m.yaw_rad) <= 1e-9:
            continue
        slant = _seen_free_m(r) if r.range_m is None else max(0.0, r.range_m - NOISE_SIGMAS * r.sigma_m)
        steepest = max(abs(m.pitch_rad - r.half_angle_rad), abs(m.pitch_rad + r.half_angle_rad))
        rho = slant * math.cos(min(steepest, math.pi / 2))
        for az in _cap_azimuths(r, rho, hw):
            px, py = m.x_m + rho * math.cos(az), m.y_m + rho * math.sin(az)
            if abs(py) <= hw + 1e-9 and direction * px >= -behind:
                best = min(best, max(0.0, direction * px - ahead))
    return best


def range_speed_limit_mps(readings: Sequence[RangeReading], v_mps: float, chair: WheelchairConfig,
                          brake_decel_mps2: float) -> float:
    """The largest forward speed (for v > 0; backward for v < 0) whose stopping distance fits in the
    free travel the facing sensors report (`free_travel_m`); inf for a turn on the spot or when
    nothing constrains it."""
    if not (brake_decel_mps2 > 0.0 and math.isfinite(brake_decel_mps2)):
        raise InputError(f"range_speed_limit_mps: brake_decel_mps2 must be a positive number, got {brake_decel_mps2!r}")
    readings = _checked(readings)
    if abs(v_mps) < 1e-9 or not readings:
        return math.inf
    direction = 1 if v_mps > 0 else -1
    period = max(r.period_s for r in readings)
    return _speed_for_distance(free_travel_m(readings, direction, chair), brake_decel_mps2, period)


def merge_nearest(older: Sequence[RangeReading], newer: Sequence[RangeReading]) -> tuple[RangeReading, ...]:
    """Per sensor, the nearer of two successive readings (no echo counts as its free range).

    A dropout reports no echo with a wall in range (6 % of readings with the shipped model); held
    against the previous reading, one dropout does not lift the speed limit for a sensor period.
    The cost is a stale near echo for one period once the chair has turned away."""
    old = {r.name: r for r in _checked(older)}
    out = []
    for r in _checked(newer):
        o = old.get(r.name)
        out.append(o if o is not None and _seen_free_m(o) < _seen_free_m(r) else r)
    return tuple(out)


def _seen_free_m(r: RangeReading) -> float:
    return r.range_m if r.range_m is not None else r.free_range_m
