"""The safety filter on blended commands: it only ever slows the chair, and never into the map."""

import math
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "planning"))
from planning_helpers import CHAIR, box, grid_of  # noqa: E402

from assist.intent.joystick import VelocityCommand  # noqa: E402
from assist.docking.safety_filter import filter_command, sweep  # noqa: E402
from common.config import load_stage  # noqa: E402
from common.errors import InputError  # noqa: E402
from common.geometry import Pose2D  # noqa: E402
from common.range_sensor_config import RangeReading, RangeSensorsConfig  # noqa: E402
from planning.validity import StateValidity  # noqa: E402

# A wall (a 0.3 m thick box to the knee height) across x = 5 m.
WALL = StateValidity(grid_of([box(5.15, 4.0, 0.3, 6.0, label="wall")]), CHAIR)
DECEL, LOOK = 0.8, 0.5


def test_sweep_follows_the_arc():
    p = sweep(Pose2D(0.0, 0.0, 0.0), 0.5, 0.5, 4 * math.pi, step_s=4 * math.pi / 100)   # a circle of radius 1
    assert np.allclose(p[-1], [0.0, 0.0, 2 * math.pi], atol=1e-9)
    assert np.allclose(np.hypot(p[:, 0], p[:, 1] - 1.0), 1.0)


def test_free_motion_passes_unchanged_and_a_motion_into_the_wall_is_stopped():
    far = Pose2D(2.0, 4.0, 0.0)
    u = VelocityCommand(0.6, 0.0)
    assert filter_command(u, far, WALL, DECEL, LOOK) == (u, False)
    near = Pose2D(5.0 - CHAIR.front_m - 0.1, 4.0, 0.0)                # the footrest 10 cm from the wall
    out, limited = filter_command(u, near, WALL, DECEL, LOOK)
    assert limited and out.v_mps < u.v_mps
    assert WALL.is_valid(*sweep(near, out.v_mps, out.omega_radps, out.v_mps / DECEL + LOOK)[-1])
    back = VelocityCommand(-0.3, 0.0)                                 # reversing away is not limited
    assert filter_command(back, near, WALL, DECEL, LOOK) == (back, False)


@settings(max_examples=80, deadline=None)
@given(st.floats(2.5, 4.6), st.floats(-math.pi, math.pi), st.floats(-0.8, 0.8), st.floats(-1.0, 1.0))
def test_the_filter_only_slows_and_what_it_lets_through_is_free(x, yaw, v, w):
    pose = Pose2D(x, 4.0, yaw)
    if not WALL.is_valid(pose.x_m, pose.y_m, pose.yaw_rad):
        return
    u = VelocityCommand(v, w)
    out, limited = filter_command(u, pose, WALL, DECEL, LOOK)
    assert abs(out.v_mps) <= abs(v) + 1e-12 and abs(out.omega_radps) <= abs(w) + 1e-12
    assert out.v_mps * v >= 0.0 and out.omega_radps * w >= 0.0           # never the other way
    if (out.v_mps, out.omega_radps) != (0.0, 0.0):
        poses = sweep(pose, out.v_mps, out.omega_radps, abs(out.v_mps) / DECEL + LOOK)
        assert all(WALL.is_valid(*p) for p in poses.tolist())
    assert limited == (out != u)


# ----------------------------------------------------------------------------- with range sensors
RANGE_CFG = load_stage(RangeSensorsConfig, "range_sensors")
MOUNTS = {s.name: s for s in RANGE_CFG.sensors}


def _reading(name, range_m):
    m = RANGE_CFG.model
    return RangeReading(name, range_m, MOUNTS[name], m.half_angle_rad, m.max_range_m, m.free_range_m, m.period_s,
                        0.0, m.sigma_m if range_m is not None else 0.0)


@settings(max_examples=80, deadline=None)
@given(st.floats(2.5, 4.6), st.floats(-math.pi, math.pi), st.floats(-0.8, 0.8), st.floats(-1.0, 1.0))
def test_without_ranges_the_filter_is_the_map_check_alone(x, yaw, v, w):
    """ranges=None (the shared-control loop's call) and ranges that constrain nothing give the
    same answer as before the range sensors existed."""
    pose, u = Pose2D(x, 4.0, yaw), VelocityCommand(v, w)
    before = filter_command(u, pose, WALL, DECEL, LOOK)
    assert filter_command(u, pose, WALL, DECEL, LOOK, ranges=None) == before
    assert filter_command(u, pose, WALL, DECEL, LOOK, ranges=()) == before
    # Echoes far off to the sides constrain neither way at these speeds.
    sides = [_reading("side_left", 0.5), _reading("side_right", 0.5)]
    assert filter_command(u, pose, WALL, DECEL, LOOK, ranges=sides) == before


def test_an_echo_behind_slows_reversing_only():
    pose = Pose2D(2.0, 4.0, 0.0)                                     # far from the map's wall
    behind = [_reading("rear_centre", 0.25)]
    back, fwd = VelocityCommand(-0.4, 0.3), VelocityCommand(0.6, 0.0)
    out, limited = filter_command(back, pose, WALL, DECEL, LOOK, ranges=behind)
    assert limited and -0.4 < out.v_mps < 0.0
    assert out.omega_radps / out.v_mps == pytest.approx(back.omega_radps / back.v_mps)   # same curvature
    assert filter_command(fwd, pose, WALL, DECEL, LOOK, ranges=behind) == (fwd, False)
    # At the outline it stops; the map check still runs after the range limit.
    assert filter_command(back, pose, WALL, DECEL, LOOK, ranges=[_reading("rear_centre", 0.04)]) == \
        (VelocityCommand(0.0, 0.0), True)
    near = Pose2D(5.0 - CHAIR.front_m - 0.1, 4.0, 0.0)
    out, limited = filter_command(fwd, near, WALL, DECEL, LOOK, ranges=behind)
    assert limited and out == filter_command(fwd, near, WALL, DECEL, LOOK)[0]


def test_ranges_need_a_footprint():
    u = VelocityCommand(-0.2, 0.0)
    with pytest.raises(InputError):
        filter_command(u, Pose2D(0, 0, 0), None, DECEL, LOOK, ranges=[_reading("rear_centre", 0.5)])
    out, limited = filter_command(u, Pose2D(0, 0, 0), None, DECEL, LOOK, ranges=[_reading("rear_centre", 0.5)],
                                  chair=CHAIR)
    assert not limited and out == u
