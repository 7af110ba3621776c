"""Joystick mapping, unicycle kinematics, sampling clock and the switch interface."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from assist.intent.config import IntentStageConfig, load_intent_config
from assist.intent.joystick import (JoystickConfig, JoystickSample, SwitchConfig, SwitchInput, VelocityCommand,
                             apply_dead_zone, clip_velocity, is_input, normalised, sample_times, to_velocity,
                             unicycle_step)
from common.config import from_dict
from common.errors import ConfigError, InputError
from common.geometry import Pose2D

JC = JoystickConfig()
axis = st.floats(-1.0, 1.0, allow_nan=False)


def test_dead_zone_reads_as_released_and_stops():
    s = JoystickSample(0.0, 0.6 * JC.dead_zone, -0.6 * JC.dead_zone)
    assert not is_input(s, JC)
    assert to_velocity(s, JC).is_stop


def test_full_deflection_gives_the_drive_profile_speeds():
    assert to_velocity(JoystickSample(0.0, 1.0, 0.0), JC) == VelocityCommand(JC.max_forward_mps, 0.0)
    assert to_velocity(JoystickSample(0.0, -1.0, 0.0), JC) == VelocityCommand(-JC.max_reverse_mps, 0.0)
    assert to_velocity(JoystickSample(0.0, 0.0, 1.0), JC) == VelocityCommand(0.0, JC.max_turn_radps)
    assert to_velocity(JoystickSample(0.0, 0.0, -1.0), JC).omega_radps == -JC.max_turn_radps


@given(axis, axis)
def test_dead_zone_keeps_direction_and_stays_in_range(f, t):
    out = apply_dead_zone(f, t, JC.dead_zone)
    assert all(-1.0 <= c <= 1.0 for c in out)
    if math.hypot(f, t) > JC.dead_zone + 1e-6 and math.hypot(f, t) <= 1.0:
        # Same direction, shorter (rescaled from the rim of the dead zone).
        assert math.isclose(math.atan2(out[1], out[0]), math.atan2(t, f), abs_tol=1e-9)
        assert math.hypot(*out) <= math.hypot(f, t) + 1e-12


@given(st.floats(0.0, 2 * math.pi))
def test_dead_zone_output_rises_continuously_from_its_rim(angle):
    c, s = math.cos(angle), math.sin(angle)
    rs = np.linspace(0.0, 1.0, 201)
    mags = [math.hypot(*apply_dead_zone(r * c, r * s, JC.dead_zone)) for r in rs]
    assert np.all(np.diff(mags) >= -1e-12)          # monotone along a ray
    assert np.max(np.abs(np.diff(mags))) < 0.01      # no jump at the rim
    assert mags[-1] == pytest.approx(1.0)


@pytest.mark.parametrize("bad", [dict(forward=1.2), dict(turn=-1.5), dict(forward=math.nan), dict(t_s=math.inf),
                                 dict(turn="left")])
def test_bad_samples_are_rejected_with_the_axis_named(bad):
    kw = dict(t_s=0.0, forward=0.0, turn=0.0) | bad
    with pytest.raises(InputError, match=next(iter(bad))):
        JoystickSample(**kw)


def test_normalised_and_clip_use_the_drive_profile():
    assert np.allclose(normalised(VelocityCommand(-JC.max_reverse_mps, JC.max_turn_radps / 2), JC), [-1.0, 0.5])
    c = clip_velocity(VelocityCommand(5.0, -9.0), JC)
    assert c == VelocityCommand(JC.max_forward_mps, -JC.max_turn_radps)


def test_unicycle_straight_and_full_circle():
    p = Pose2D(1.0, 2.0, math.pi / 2)
    q = unicycle_step(p, VelocityCommand(0.5, 0.0), 2.0)
    assert (q.x_m, q.y_m, q.yaw_rad) == pytest.approx((1.0, 3.0, math.pi / 2))
    w = 0.8
    back = unicycle_step(p, VelocityCommand(0.6, w), 2 * math.pi / w)
    assert back.xy == pytest.approx(p.xy, abs=1e-9)
    # Radius v / w: the farthest point of the circle is 2 v / w from the start.
    half = unicycle_step(p, VelocityCommand(0.6, w), math.pi / w)
    assert np.hypot(*(half.xy - p.xy)) == pytest.approx(2 * 0.6 / w)


@settings(max_examples=50)
@given(st.floats(-1, 1), st.floats(-2, 2), st.floats(0.01, 2.0), st.floats(0.01, 2.0), st.floats(-math.pi, math.pi))
def test_unicycle_steps_compose(v, w, t1, t2, yaw):
    p = Pose2D(0.3, -0.2, yaw)
    cmd = VelocityCommand(v, w)
    a = unicycle_step(unicycle_step(p, cmd, t1), cmd, t2)
    b = unicycle_step(p, cmd, t1 + t2)
    assert a.xy == pytest.approx(b.xy, abs=1e-6)
    assert math.isclose(math.cos(a.yaw_rad - b.yaw_rad), 1.0, abs_tol=1e-9)


def test_sample_clock_is_fixed_rate_without_drift():
    t = sample_times(3600.0, 50.0)
    assert len(t) == 180000
    assert t[-1] == (180000 - 1) / 50.0
    assert np.allclose(np.diff(t), 0.02)
    assert len(sample_times(1.0, 50.0, t0_s=5.0)) == 50 and sample_times(1.0, 50.0, t0_s=5.0)[0] == 5.0
    with pytest.raises(InputError):
        sample_times(1.0, 0.0)


def test_switch_forward_latches_until_stop():
    sw = SwitchInput(SwitchConfig())
    assert sw.sample(0.0, "forward").forward == pytest.approx(0.6)
    assert sw.sample(0.1, None).forward == pytest.approx(0.6)        # still latched after release
    s = sw.sample(0.2, "left")                                        # momentary turn while driving
    assert (s.forward, s.turn) == pytest.approx((0.6, 0.5))
    assert sw.sample(0.3, None).turn == 0.0
    assert sw.sample(0.4, "stop") == JoystickSample(0.4, 0.0, 0.0)
    assert sw.sample(0.5, None).forward == 0.0 and not sw.latched


def test_switch_opposite_only_releases_the_latch():
    sw = SwitchInput()
    sw.sample(0.0, "forward")
    sw.sample(0.1, None)
    held = [sw.sample(0.2 + 0.1 * k, "reverse") for k in range(5)]    # sip held: a stop, not reversing
    assert all(s.forward == 0.0 for s in held)
    sw.sample(0.8, None)
    assert sw.sample(0.9, "reverse").forward == pytest.approx(-0.5)   # a fresh press reverses (momentary)
    assert sw.sample(1.0, None).forward == 0.0


def test_switch_second_press_toggles_a_latch_off():
    sw = SwitchInput()
    sw.sample(0.0, "forward")
    sw.sample(0.1, None)
    assert sw.sample(0.2, "forward").forward == 0.0
    assert sw.sample(0.3, None).forward == 0.0


def test_switch_bad_command_and_bad_config():
    with pytest.raises(InputError, match="unknown command"):
        SwitchInput().sample(0.0, "jump")
    with pytest.raises(ConfigError, match="turn_mode"):
        from_dict(SwitchConfig, {"forward_mode": "latching", "reverse_mode": "latching", "turn_mode": "latching"})


def test_joystick_config_limits_name_the_field():
    with pytest.raises(ConfigError, match="dead_zone"):
        from_dict(JoystickConfig, {"dead_zone": 1.0})
    with pytest.raises(ConfigError, match="max_forward_mps"):
        from_dict(JoystickConfig, {"max_forward_mps": -0.1})


def test_shipped_intent_config_loads():
    cfg = load_intent_config()
    assert isinstance(cfg, IntentStageConfig)
    assert cfg.joystick.rate_hz > 0 and 0 <= cfg.shared_control.alpha_max <= 1
