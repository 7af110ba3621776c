"""The simulated range sensors round the base: walls read at their distance within the datasheet's
noise, nothing in range reads no echo, dropouts at the configured rate, never the chair itself."""

from __future__ import annotations

import dataclasses

import numpy as np
import pybullet as p
import pytest

from common.config import from_dict, load_stage
from common.errors import ConfigError, InputError
from common.geometry import Pose2D
from common.range_sensor_config import RangeReading, RangeSensorMount, RangeSensorsConfig
from sim.range_sensors import RangeSensorArray, base_transform, observe
from sim.wheelchair import GROUP_CHAIR
from sim.world import World

CFG = load_stage(RangeSensorsConfig, "range_sensors")
MODEL = CFG.model
REAR = ("rear_left", "rear_centre", "rear_right")
THICK_M = 0.10


def _wall_x(make_scene, face_x_m: float, behind: bool):
    """A wall across x whose face toward the origin is at x = face_x_m."""
    x = face_x_m - THICK_M / 2 if behind else face_x_m + THICK_M / 2
    return make_scene(walls=[{"id": "wall", "x0_m": x, "y0_m": -4.0, "x1_m": x, "y1_m": 4.0,
                              "thickness_m": THICK_M, "height_m": 2.0}])


def _measure(w: World, n: int, seed: int = 0, array: RangeSensorArray | None = None) -> list[tuple[RangeReading, ...]]:
    arr = array or RangeSensorArray(CFG)
    rng = np.random.default_rng(seed)
    T = base_transform(w.client, w.chair.body_id)
    return [arr.measure(w.client, T, rng, 0.0) for _ in range(n)]


def _by_name(sets, name):
    return [r.range_m for s in sets for r in s if r.name == name]


def test_the_shipped_config_has_sensors_round_the_base_and_none_sees_the_floor():
    assert len(CFG.sensors) == 7
    assert {s.name for s in CFG.sensors} >= set(REAR) | {"front_left", "front_right", "side_left", "side_right"}
    # Tilted up by the half-angle: the cone's lower edge is level.
    assert all(s.pitch_deg == MODEL.half_angle_deg for s in CFG.sensors)


def test_the_loader_refuses_a_cone_that_meets_the_floor():
    bad = {"sensors": [{"name": "low", "x_m": -0.5, "y_m": 0.0, "z_m": 0.12, "yaw_deg": 180.0, "pitch_deg": 0.0}]}
    with pytest.raises(ConfigError, match="meets the floor"):
        from_dict(RangeSensorsConfig, bad)
    with pytest.raises(ConfigError, match="unique"):
        from_dict(RangeSensorsConfig, {"sensors": [bad["sensors"][0] | {"pitch_deg": 13.5}] * 2})


@pytest.mark.parametrize("distance_m", [0.35, 1.0, 2.5])
def test_a_wall_behind_is_read_at_its_distance_within_the_datasheet_noise(make_scene, distance_m):
    x_sensor = CFG.sensors[[s.name for s in CFG.sensors].index("rear_centre")].x_m
    with World(_wall_x(make_scene, x_sensor - distance_m, behind=True)) as w:
        arr = RangeSensorArray(CFG)
        truth = arr.nearest_m(w.client, base_transform(w.client, w.chair.body_id))
        sets = _measure(w, 300, array=arr)
    names = [s.name for s in CFG.sensors]
    for name in REAR:
        # The cone's lower edge is level, so its nearest point on a wall square to it lies at the distance.
        assert truth[names.index(name)] == pytest.approx(distance_m, abs=1e-6)
        got = np.array([r for r in _by_name(sets, name) if r is not None])
        err = got - distance_m
        assert np.all(np.abs(err) <= 5 * MODEL.sigma_m + MODEL.resolution_m)
        assert abs(err.mean()) < 0.003
        # The datasheet's +/- 20 mm band holds about 95 % of readings (2 sigma).
        assert np.mean(np.abs(err) <= 0.020) > 0.9
    for name in ("front_left", "front_right"):
        assert set(_by_name(sets, name)) == {None}
    # The side cones' rear edges (13.9 deg behind abeam) meet the 8 m wall only far out.
    for name in ("side_left", "side_right"):
        assert all(r is None or r > 2.0 for r in _by_name(sets, name))


def test_a_wall_beside_the_chair_is_read_by_the_side_sensor(make_scene, chair_cfg):
    side = CFG.sensors[[s.name for s in CFG.sensors].index("side_left")]
    gap_m = 0.6
    y = side.y_m + gap_m + THICK_M / 2
    scene = make_scene(walls=[{"id": "wall", "x0_m": -3.0, "y0_m": y, "x1_m": 3.0, "y1_m": y,
                               "thickness_m": THICK_M, "height_m": 2.0}])
    with World(scene) as w:
        sets = _measure(w, 200, seed=3)
    got = np.array([r for r in _by_name(sets, "side_left") if r is not None])
    assert len(got) > 150
    assert np.all(np.abs(got - gap_m) <= 5 * MODEL.sigma_m + MODEL.resolution_m)
    assert set(_by_name(sets, "side_right")) == {None}


def test_nothing_in_range_reads_no_echo(empty_scene):
    with World(empty_scene) as w:
        arr = RangeSensorArray(CFG)
        assert np.all(np.isinf(arr.nearest_m(w.client, base_transform(w.client, w.chair.body_id))))
        sets = _measure(w, 50, array=arr)
    assert all(r.range_m is None and not r.echo for s in sets for r in s)


def test_dropouts_come_at_the_configured_rate(make_scene):
    with World(_wall_x(make_scene, -1.5, behind=True)) as w:
        sets = _measure(w, 2000, seed=7)
    rear = [r for name in REAR for r in _by_name(sets, name)]
    frac = np.mean([r is None for r in rear])
    sd = np.sqrt(MODEL.dropout_probability * (1 - MODEL.dropout_probability) / len(rear))
    assert abs(frac - MODEL.dropout_probability) < 4 * sd


def test_observe_clamps_to_the_part_s_range_and_is_reproducible():
    rng = np.random.default_rng(1)
    quiet = dataclasses.replace(MODEL, sigma_m=0.0, dropout_probability=0.0)
    assert observe(np.array([0.01, 1.2345, MODEL.max_range_m + 0.1, np.inf]), quiet, rng) == \
        [MODEL.min_range_m, pytest.approx(1.234, abs=1e-12), None, None]
    a = observe(np.full(5, 1.0), MODEL, np.random.default_rng(9))
    assert a == observe(np.full(5, 1.0), MODEL, np.random.default_rng(9))


def test_the_chair_s_own_body_never_reads(make_scene):
    """A sensor at the back looking forward through the whole chair (base, shins, footrest) reads
    the wall 3 m ahead, even with the chair's links made to accept every ray; the same rays without
    the sensors' mask then stop on the chair."""
    through = RangeSensorMount("through", -0.50, 0.0, 0.30, 0.0, MODEL.half_angle_deg)
    cfg = dataclasses.replace(CFG, sensors=(through,))
    with World(_wall_x(make_scene, 2.5, behind=False)) as w:
        c, body = w.client, w.chair.body_id
        for link in range(-1, p.getNumJoints(body, physicsClientId=c)):
            p.setCollisionFilterGroupMask(body, link, GROUP_CHAIR, -1, physicsClientId=c)
        arr = RangeSensorArray(cfg)
        T = base_transform(c, body)
        assert arr.nearest_m(c, T)[0] == pytest.approx(3.0, abs=1e-6)
        froms = np.repeat(arr.origins_base @ T[:3, :3].T + T[:3, 3], arr.rays_per_sensor, axis=0)
        tos = froms + arr.dirs_base.reshape(-1, 3) @ T[:3, :3].T * MODEL.max_range_m
        unmasked = p.rayTestBatch(froms.tolist(), tos.tolist(), physicsClientId=c)
        assert sum(h[0] == body for h in unmasked) >= arr.rays_per_sensor // 2


def test_world_readings_come_at_the_sensor_rate_and_carry_their_geometry(make_scene):
    with World(_wall_x(make_scene, -1.0, behind=True)) as w:
        rng = np.random.default_rng(0)
        first = w.range_readings(rng)
        assert w.range_readings(rng) is first                 # within a period: the same reading
        times = set()
        for _ in range(50):                                   # 1 s of a 50 Hz control loop
            w.step(round(0.02 / w.time_step_s))
            times.add(w.range_readings(rng)[0].time_s)
        assert len(times) in (9, 10)                          # 9.5 Hz
        r = next(x for x in w.range_readings(rng) if x.name == "rear_centre")
        assert r.mount.x_m == -0.50 and r.max_range_m == MODEL.max_range_m
        assert r.half_angle_rad == pytest.approx(np.radians(13.5)) and r.period_s == pytest.approx(1 / 9.5)
        w.teleport(Pose2D(0.0, 0.0, np.pi))                   # now facing the wall: the rear sees nothing
        after = w.range_readings(rng)
        assert after is not first and {x.range_m for x in after if x.name in REAR} == {None}
        with pytest.raises(InputError):
            w.range_readings(None)
