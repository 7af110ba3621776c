"""The safety filter on blended commands: it only ever slows the chair, and never into the map."""

import math
import sys
from pathlib import Path

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "planning"))
from planning_helpers import CHAIR, box, grid_of  # noqa: E402

from assist.intent.joystick import VelocityCommand  # noqa: E402
from assist.docking.safety_filter import filter_command, sweep  # noqa: E402
from common.geometry import Pose2D  # noqa: E402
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
