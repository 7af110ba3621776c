"""Range readings on the control side: rays for the map in the odometry frame, and a speed limit
that brakes before what the sensors facing the motion report."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from assist.docking.range_sensing import (NOISE_SIGMAS, free_travel_m, merge_nearest, mount_origin,
                                          range_speed_limit_mps, reading_rays, stopping_distance_m)
from assist.docking.safety_filter import filter_command
from assist.intent.joystick import VelocityCommand
from common.config import from_dict, load_stage
from common.errors import InputError
from common.geometry import Pose2D
from common.range_sensor_config import RangeReading, RangeSensorsConfig, cone_directions
from common.robot import WheelchairConfig
from sim.scene import Scene
from sim.world import World

CFG = load_stage(RangeSensorsConfig, "range_sensors")
M = CFG.model
CHAIR = load_stage(WheelchairConfig, "wheelchair")
MOUNT = {s.name: s for s in CFG.sensors}
REAR = ("rear_left", "rear_centre", "rear_right")
H = M.half_angle_rad


def reading(name: str, range_m: float | None, time_s: float = 0.0) -> RangeReading:
    return RangeReading(name, range_m, MOUNT[name], H, M.max_range_m, M.free_range_m, M.period_s, time_s,
                        M.sigma_m if range_m is not None else 0.0)


def _unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _axis_odom(name: str, odom: Pose2D) -> np.ndarray:
    m = MOUNT[name]
    yaw, pitch = odom.yaw_rad + m.yaw_rad, m.pitch_rad
    return np.array([math.cos(yaw) * math.cos(pitch), math.sin(yaw) * math.cos(pitch), math.sin(pitch)])


# ----------------------------------------------------------------------------- rays for the map
def test_no_echo_is_free_rays_across_the_cone_from_the_mount():
    odom = Pose2D(1.0, 2.0, math.pi / 2)
    o, e, hit = reading_rays([reading("rear_left", None)], odom, rings=1, rays_per_ring=8)
    # rear_left sits at (-0.50, 0.25, 0.12) on the base; turned 90 degrees that is (-0.25, -0.50).
    assert o.shape == e.shape == (9, 3) and hit.shape == (9,)
    assert np.allclose(o, [0.75, 1.5, 0.12])
    assert not hit.any()
    assert np.allclose(np.linalg.norm(e - o, axis=1), M.free_range_m)
    ang = np.arccos(np.clip(_unit(e - o) @ _axis_odom("rear_left", odom), -1, 1))
    assert ang.max() == pytest.approx(H) and ang.min() == pytest.approx(0.0, abs=1e-9)
    assert e[:, 2].min() == pytest.approx(0.12)               # the lower edge runs level


def test_an_echo_is_a_hit_at_the_range_on_the_cone_s_top_edge_and_free_short_of_it():
    odom = Pose2D(-0.3, 0.4, 0.7)
    r = 1.3
    o, e, hit = reading_rays([reading("rear_centre", r)], odom, rings=2, rays_per_ring=8)
    assert hit.sum() == 1 and np.allclose(o, mount_origin(odom, reading("rear_centre", r)))
    d = e - o
    top = d[hit][0]
    assert np.linalg.norm(top) == pytest.approx(r)
    assert math.asin(top[2] / r) == pytest.approx(MOUNT["rear_centre"].pitch_rad + H)
    assert math.atan2(top[1], top[0]) == pytest.approx(math.atan2(*_axis_odom("rear_centre", odom)[[1, 0]]))
    # The hit lies as high as any point of the cone at that range can.
    cone = cone_directions(H, 6, 24) @ MOUNT["rear_centre"].rotation().T
    assert o[0, 2] + top[2] >= o[0, 2] + r * cone[:, 2].max() - 1e-9
    # The free rays stay inside the cone and end at the hit's horizontal distance.
    free = d[~hit]
    ang = np.arccos(np.clip(_unit(free) @ _axis_odom("rear_centre", odom), -1, 1))
    assert ang.max() <= H + 1e-9
    assert np.all(np.linalg.norm(free, axis=1) <= r + 1e-9)
    assert np.allclose(np.hypot(free[:, 0], free[:, 1]), np.hypot(top[0], top[1]))


@settings(max_examples=60, deadline=None)
@given(st.lists(st.one_of(st.none(), st.floats(M.min_range_m, M.max_range_m)), min_size=7, max_size=7),
       st.floats(-5, 5), st.floats(-5, 5), st.floats(-math.pi, math.pi))
def test_every_ray_starts_at_its_mount_and_no_ray_passes_its_reading(ranges, x, y, yaw):
    odom = Pose2D(x, y, yaw)
    readings = [reading(s.name, r) for s, r in zip(CFG.sensors, ranges)]
    o, e, hit = reading_rays(readings, odom)
    k = 0
    for rd in readings:
        n = 9
        assert np.allclose(o[k:k + n], mount_origin(odom, rd))
        lengths = np.linalg.norm(e[k:k + n] - o[k:k + n], axis=1)
        if rd.range_m is None:
            assert not hit[k:k + n].any() and np.allclose(lengths, rd.free_range_m)
        else:
            assert hit[k:k + n].sum() == 1 and np.all(lengths <= rd.range_m + 1e-9)
            assert lengths[hit[k:k + n]][0] == pytest.approx(rd.range_m)
        k += n
    assert k == len(o)


def test_rays_of_nothing_and_bad_input():
    o, e, hit = reading_rays([], Pose2D(0, 0, 0))
    assert o.shape == (0, 3) and e.shape == (0, 3) and hit.shape == (0,) and hit.dtype == bool
    with pytest.raises(InputError):
        reading_rays([(1.0, 2.0)], Pose2D(0, 0, 0))
    with pytest.raises(InputError):
        reading_rays([reading("rear_left", 1.0)], (0, 0, 0))


# ----------------------------------------------------------------------------- the speed limit
def test_free_travel_counts_only_sensors_facing_the_motion():
    behind = [reading("rear_centre", 0.3)]
    # The cone's nearest horizontal reach (its top edge), at the edge of its horizontal span.
    rho = (0.3 - NOISE_SIGMAS * M.sigma_m) * math.cos(MOUNT["rear_centre"].pitch_rad + H)
    span = math.asin(math.sin(H) / math.cos(MOUNT["rear_centre"].pitch_rad))
    assert free_travel_m(behind, -1, CHAIR) == pytest.approx(-MOUNT["rear_centre"].x_m + rho * math.cos(span)
                                                             - CHAIR.rear_m)
    assert free_travel_m(behind, 1, CHAIR) == math.inf
    assert free_travel_m([reading("side_left", 0.05), reading("side_right", 0.05)], 1, CHAIR) == math.inf
    assert range_speed_limit_mps(behind, 0.0, CHAIR, 0.8) == math.inf      # a turn on the spot
    assert range_speed_limit_mps(behind, 0.5, CHAIR, 0.8) == math.inf
    v = range_speed_limit_mps(behind, -0.5, CHAIR, 0.8)
    assert stopping_distance_m(v, 0.8, M.period_s) == pytest.approx(free_travel_m(behind, -1, CHAIR))
    # No echo vouches only for the free range; an echo at the outline stops the chair.
    assert free_travel_m([reading("rear_centre", None)], -1, CHAIR) == pytest.approx(
        -MOUNT["rear_centre"].x_m + M.free_range_m * math.cos(2 * H) * math.cos(span) - CHAIR.rear_m)
    assert range_speed_limit_mps([reading("rear_centre", M.min_range_m)], -0.1, CHAIR, 0.8) == 0.0
    with pytest.raises(InputError):
        free_travel_m(behind, 0, CHAIR)


def _wall_readings(x_base: float, wall_x: float, rng, noisy: bool, t_s: float) -> list[RangeReading]:
    """What the rear sensors of a chair at (x_base, 0, yaw 0) read of a wall across x = wall_x behind
    it: the nearest point of a finely sampled cone, with the model's noise and dropouts if asked."""
    out = []
    cone = cone_directions(H, 12, 48)
    for name in REAR:
        m = MOUNT[name]
        d = cone @ m.rotation().T
        back = d[:, 0] < -1e-9
        true = ((x_base + m.x_m - wall_x) / -d[back, 0]).min()
        r = true + (rng.normal(0.0, M.sigma_m) if noisy else 0.0)
        if true > M.max_range_m or (noisy and rng.random() < M.dropout_probability):
            r = None
        else:
            r = min(max(r, M.min_range_m), M.max_range_m)
        out.append(RangeReading(name, r, m, H, M.max_range_m, M.free_range_m, M.period_s, t_s,
                                M.sigma_m if r is not None else 0.0))
    return out


@pytest.mark.parametrize("noisy", [False, True])
def test_a_reversing_chair_brakes_before_a_wall_behind(noisy):
    """The user holds full reverse toward a wall 1.5 m behind; readings at 9.5 Hz, a 50 Hz loop,
    the chair slows at most at the braking deceleration. It stops short of the wall, and close."""
    rng = np.random.default_rng(4)
    wall_x, a, dt = -CHAIR.rear_m - 1.5, 0.8, 0.02
    x = v = t = 0.0
    next_read, prev, held, min_gap = 0.0, (), (), math.inf
    while t < 20.0:
        if t >= next_read - 1e-9:
            new = _wall_readings(x, wall_x, rng, noisy, t)
            held, prev = merge_nearest(prev, new), new
            next_read += M.period_s
        u, _ = filter_command(VelocityCommand(-0.4, 0.0), Pose2D(x, 0.0, 0.0), None, a, 0.5, ranges=held,
                              chair=CHAIR)
        v = max(u.v_mps, v - a * dt) if u.v_mps < v else max(u.v_mps, v - 0.3 * dt)  # brake at a, speed up at 0.3
        x += v * dt
        t += dt
        min_gap = min(min_gap, x - CHAIR.rear_m - wall_x)
    assert min_gap > 0.0
    assert abs(v) < 1e-3 and 0.02 < min_gap < 0.10


@settings(max_examples=300, deadline=None)
@given(st.lists(st.one_of(st.none(), st.floats(M.min_range_m, M.max_range_m)), min_size=7, max_size=7),
       st.floats(-0.8, 0.8), st.floats(-1.0, 1.0), st.floats(0.3, 1.5))
def test_a_limited_command_stops_within_the_nearest_echo_in_its_direction(ranges, v, w, decel):
    readings = [reading(s.name, r) for s, r in zip(CFG.sensors, ranges)]
    out, limited = filter_command(VelocityCommand(v, w), Pose2D(0.0, 0.0, 0.0), None, decel, 0.5,
                                  ranges=readings, chair=CHAIR)
    assert abs(out.v_mps) <= abs(v) + 1e-12 and out.v_mps * v >= 0.0 and out.omega_radps * w >= 0.0
    if abs(v) < 1e-9:
        return
    s = 1 if v > 0 else -1
    ahead = CHAIR.front_m if s > 0 else CHAIR.rear_m
    nearest = math.inf
    for rd in readings:
        m = rd.mount
        if rd.range_m is None or s * math.cos(m.yaw_rad) <= 1e-9:
            continue
        reach = rd.range_m * math.cos(m.pitch_rad)          # the echo on the cone's axis, as far as it can be
        px, py = m.x_m + reach * math.cos(m.yaw_rad), m.y_m + reach * math.sin(m.yaw_rad)
        if abs(py) <= CHAIR.half_width_m:
            nearest = min(nearest, max(0.0, s * px - ahead))
    assert stopping_distance_m(out.v_mps, decel, M.period_s) <= nearest + 1e-9
    assert limited == (out != VelocityCommand(v, w))


def test_merge_nearest_holds_an_echo_through_one_dropout():
    held = merge_nearest([reading("rear_centre", 0.5, 0.0)], [reading("rear_centre", None, 0.1)])
    assert held[0].range_m == 0.5
    assert merge_nearest([reading("rear_centre", None)], [reading("rear_centre", 0.7)])[0].range_m == 0.7
    assert merge_nearest([reading("rear_centre", 0.9)], [reading("rear_centre", 0.6)])[0].range_m == 0.6
    assert merge_nearest((), [reading("rear_left", None)])[0].range_m is None


def test_in_the_simulator_the_range_limit_stops_a_reversing_chair_short_of_a_wall():
    """The whole chain: World.range_readings, held against the last reading, into filter_command,
    the chair's motors in PyBullet. Held in full reverse toward a wall 1.5 m behind (nothing in the
    map), the chair stops 3-4 cm short of it; without the sensors it drives into it."""
    face = -CHAIR.rear_m - 1.5
    scene = from_dict(Scene, {"name": "wall_behind", "walls": [{"id": "wall", "x0_m": face - 0.05, "y0_m": -3.0,
                                                                "x1_m": face - 0.05, "y1_m": 3.0,
                                                                "thickness_m": 0.1, "height_m": 2.0}]})
    for sensed in (True, False):
        with World(scene) as w:
            rng, prev, held, closest, touched = np.random.default_rng(0), (), (), math.inf, False
            for _ in range(300):                                  # 6 s at 50 Hz
                new = w.range_readings(rng)
                if not prev or new[0].time_s != prev[0].time_s:
                    held, prev = merge_nearest(prev, new), new
                u, _ = filter_command(VelocityCommand(-0.4, 0.0), w.odometry(), None, 0.8, 0.5,
                                      ranges=held if sensed else None, chair=CHAIR)
                w.drive(u.v_mps, u.omega_radps)
                w.step(round(0.02 / w.time_step_s))
                closest = min(closest, w.true_pose().x_m - CHAIR.rear_m - face)
                touched |= bool(w.contacts())
        if sensed:
            assert not touched and 0.02 < closest < 0.06
        else:
            assert touched
