"""Simulated range sensors round the wheelchair's base: each sensor's cone is a bundle of rays cast
with PyBullet's `rayTestBatch`, and the reading is the nearest hit with the datasheet's noise,
resolution and dropouts (config/range_sensors.yaml).

The chair never sees itself: `rayTestBatch` takes a `collisionFilterMask` and tests only bodies
whose collision group shares a bit with it (pybullet's quickstart guide). The floor and every
static body of the scene carry GROUP_FLOOR or GROUP_FURNITURE (sim/wheelchair.set_static_group),
the chair's links only chair groups, so the mask below skips every link of the chair however a
sensor is mounted. (Today's chair links also refuse PyBullet's default ray group, their masks
naming only the floor and furniture; the mask keeps that from being an accident.
tests/sim/test_range_sensors.py looks through a chair that accepts every ray.)
"""

from __future__ import annotations

import numpy as np
import pybullet as p

from common.errors import InputError
from common.range_sensor_config import RangeReading, RangeSensorModel, RangeSensorsConfig, cone_directions
from sim.wheelchair import GROUP_FLOOR, GROUP_FURNITURE

RAY_MASK = GROUP_FLOOR | GROUP_FURNITURE


class RangeSensorArray:
    """The sensors of one config, their rays fixed in the base frame; `measure` casts them."""

    def __init__(self, cfg: RangeSensorsConfig):
        if not isinstance(cfg, RangeSensorsConfig):
            raise InputError(f"RangeSensorArray: expected a RangeSensorsConfig, got {type(cfg).__name__}")
        self.cfg = cfg
        m = cfg.model
        cone = cone_directions(m.half_angle_rad, m.rings, m.rays_per_ring)
        self.rays_per_sensor = len(cone)
        # (S, 3) mount points and (S, K, 3) unit ray directions, base frame.
        self.origins_base = np.array([s.position_m for s in cfg.sensors]).reshape(-1, 3)
        self.dirs_base = np.array([cone @ s.rotation().T for s in cfg.sensors]).reshape(-1, len(cone), 3)

    def nearest_m(self, client: int, T_world_base: np.ndarray) -> np.ndarray:
        """(S,) distance from each sensor to the nearest hit inside its cone, inf when nothing lies
        within max_range_m. Noise-free: the geometry the readings are drawn from."""
        S, K = self.dirs_base.shape[:2]
        if S == 0:
            return np.zeros(0)
        R, t = T_world_base[:3, :3], T_world_base[:3, 3]
        origins = self.origins_base @ R.T + t
        dirs = self.dirs_base.reshape(-1, 3) @ R.T
        froms = np.repeat(origins, K, axis=0)
        tos = froms + dirs * self.cfg.model.max_range_m
        hits = p.rayTestBatch(froms.tolist(), tos.tolist(), collisionFilterMask=RAY_MASK, physicsClientId=client)
        frac = np.array([h[2] if h[0] >= 0 else np.inf for h in hits], dtype=float)
        return frac.reshape(S, K).min(axis=1) * self.cfg.model.max_range_m

    def measure(self, client: int, T_world_base: np.ndarray, rng: np.random.Generator,
                time_s: float) -> tuple[RangeReading, ...]:
        """One reading per sensor with the chair's base at `T_world_base` (4x4, world from base)."""
        if not isinstance(rng, np.random.Generator):
            raise InputError("range sensors: pass rng=np.random.default_rng(seed); their noise and dropouts need it")
        true_m = self.nearest_m(client, np.asarray(T_world_base, dtype=float))
        ranges = observe(true_m, self.cfg.model, rng)
        m = self.cfg.model
        return tuple(RangeReading(s.name, r, s, m.half_angle_rad, m.max_range_m, m.free_range_m, m.period_s,
                                  float(time_s), m.sigma_at_m(r) if r is not None else 0.0)
                     for s, r in zip(self.cfg.sensors, ranges))


def observe(true_m: np.ndarray, model: RangeSensorModel, rng: np.random.Generator) -> list[float | None]:
    """Readings from true nearest distances (inf: nothing in range): Gaussian noise of sigma
    `sigma_m + sigma_per_m * d`, kept within [min_range_m, max_range_m] (the part reports nothing
    outside), rounded to the resolution; with probability `dropout_probability` a target in range
    is reported as no echo. The same number of draws every call, so one sensor's luck does not
    shift the others' noise."""
    d = np.asarray(true_m, dtype=float)
    noise = rng.standard_normal(d.shape)
    dropped = rng.random(d.shape) < model.dropout_probability
    out: list[float | None] = []
    for di, ni, drop in zip(d.tolist(), noise.tolist(), dropped.tolist()):
        if not np.isfinite(di) or di > model.max_range_m or drop:
            out.append(None)
            continue
        r = max(di, model.min_range_m) + ni * model.sigma_at_m(di)
        r = min(max(r, model.min_range_m), model.max_range_m)
        if model.resolution_m > 0.0:
            r = round(r / model.resolution_m) * model.resolution_m
        out.append(float(r))
    return out


class RangeSensors:
    """The sensors on one chair as the control code reads them: they range on their own at the
    model's rate, and between measurements the last one is read again (as reading the part's
    result register would give)."""

    def __init__(self, cfg: RangeSensorsConfig):
        self.array = RangeSensorArray(cfg)
        self._last: tuple[RangeReading, ...] | None = None
        self._due_s = 0.0

    def latest(self, client: int, T_world_base: np.ndarray, rng: np.random.Generator,
               now_s: float) -> tuple[RangeReading, ...]:
        if self._last is None or now_s >= self._due_s - 1e-9:
            self._last = self.array.measure(client, T_world_base, rng, now_s)
            # Due on the sensors' own clock, so a caller ticking at another rate still gets the
            # model's rate on average; after a pause (or a first call late) the clock restarts now.
            self._due_s += self.array.cfg.model.period_s
            if self._due_s <= now_s:
                self._due_s = now_s + self.array.cfg.model.period_s
        return self._last

    def forget(self) -> None:
        """The chair was put somewhere else: the next read measures afresh."""
        self._last = None


def base_transform(client: int, body_id: int) -> np.ndarray:
    """4x4 T_world_base of a body as it stands now (the chair's tilt on its casters included); its
    base link's inertial frame is the base frame (sim/wheelchair.load_wheelchair checks)."""
    pos, quat = p.getBasePositionAndOrientation(body_id, physicsClientId=client)
    T = np.eye(4)
    T[:3, :3] = np.array(p.getMatrixFromQuaternion(quat)).reshape(3, 3)
    T[:3, 3] = pos
    return T
