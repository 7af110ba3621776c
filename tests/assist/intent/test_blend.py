"""Shared control: blending by confidence, confirmation, cancellation, and the user's last word."""

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from assist.intent.belief import initial_belief
from assist.intent.config import SharedControlConfig
from assist.intent.joystick import STOP, JoystickConfig, JoystickSample, VelocityCommand, to_velocity
from assist.intent.blend import BlendState, alpha_of, blend
from common.config import from_dict
from common.errors import ConfigError, InputError
from common.geometry import Pose2D
from intent_fixtures import Cand, cand

JC = JoystickConfig()
DT = 1.0 / JC.rate_hz
ORIGIN = Pose2D(0.0, 0.0, 0.0)




CANDS = [cand(3.0, 1.5, 0.0, "a"), cand(3.0, -1.5, 0.0, "b")]
TOWARD_A = VelocityCommand(0.5, 0.4)         # what a planner would command toward "a" (left, ahead)


def confident_belief():
    """Two tables; the user turned left for 2 s: committed to "a" with high confidence."""
    b = initial_belief(CANDS)
    for k in range(int(2.0 / DT)):
        b = b.update(ORIGIN, JoystickSample(k * DT, 0.0, 1.0), DT)
    assert b.committed == 0 and b.confidence > SharedControlConfig().confidence_high
    return b


def run(samples, belief, u_robot, state):
    out = []
    for s in samples:
        u, state = blend(s, u_robot, belief, state)
        out.append((u, state))
    return out


def hold(forward, turn, seconds, t0=0.0):
    return [JoystickSample(t0 + k * DT, forward, turn) for k in range(int(round(seconds / DT)))]


def test_alpha_ramp():
    c = SharedControlConfig()
    assert alpha_of(0.0, c) == 0.0 and alpha_of(c.confidence_low, c) == 0.0
    assert alpha_of(c.confidence_high, c) == pytest.approx(c.alpha_max) and alpha_of(1.0, c) == pytest.approx(c.alpha_max)
    xs = np.linspace(0, 1, 101)
    assert np.all(np.diff([alpha_of(x, c) for x in xs]) >= 0)


@settings(max_examples=50, deadline=None)
@given(st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1), st.floats(-2, 2), st.integers(2, 5))
def test_alpha_is_zero_and_the_user_drives_when_the_belief_is_uniform(f, w, v_r, w_r, n):
    cands = [cand(3.0, 1.5 * (i - n / 2), 0.0, f"s{i}") for i in range(n)]
    b = initial_belief(cands)
    assert np.allclose(b.posterior, 1 / n)
    s = JoystickSample(0.0, f, w)
    u, state = blend(s, VelocityCommand(v_r, w_r), b, BlendState())
    assert state.alpha == 0.0
    assert u == to_velocity(s, JC)


def test_blend_follows_the_policy_blending_formula():
    b = confident_belief()
    s = JoystickSample(0.0, 0.5, 0.0)
    u, state = blend(s, TOWARD_A, b, BlendState())
    a = alpha_of(b.confidence, SharedControlConfig())
    assert state.phase == "assisting" and state.alpha == pytest.approx(a) and a > 0
    v = to_velocity(s, JC)
    assert u.v_mps == pytest.approx((1 - a) * v.v_mps + a * TOWARD_A.v_mps)
    assert u.omega_radps == pytest.approx((1 - a) * v.omega_radps + a * TOWARD_A.omega_radps)


def test_released_stick_stops_the_chair_whatever_the_robot_wants():
    b = confident_belief()
    out = run(hold(0.6, 0.0, 0.5) + hold(0.0, 0.0, 0.5, t0=0.5), b, TOWARD_A, BlendState())
    assert out[10][0] != STOP
    assert all(u == STOP for u, _ in out[25:])
    assert out[-1][1].phase == "assisting"       # assistance resumes when the user pushes again


def test_strong_opposing_input_cancels_at_once_and_agreement_resumes():
    b = confident_belief()
    cfg = SharedControlConfig()
    out = run(hold(0.6, 0.2, 0.5), b, TOWARD_A, BlendState(cfg))
    assert out[-1][1].phase == "assisting"
    state = out[-1][1]
    against = JoystickSample(0.5, -0.8, -0.3)        # hard back and to the right
    u, state = blend(against, TOWARD_A, b, state)
    assert state.phase == "cancelled" and state.alpha == 0.0
    assert u == to_velocity(against, JC)             # the user's command, in this very step
    # While cancelled, even agreeing input is the user's alone until the agreement has held.
    agree = hold(0.6, 0.5, cfg.resume_hold_s + 0.2, t0=0.52)
    out = run(agree, b, TOWARD_A, state)
    k_resume = next(i for i, (_, s) in enumerate(out) if s.phase == "assisting")
    assert all(u == to_velocity(s, JC) for (u, _), s in zip(out[:k_resume], agree))
    assert k_resume * DT == pytest.approx(cfg.resume_hold_s, abs=1.5 * DT)


def test_weak_or_sideways_input_does_not_cancel():
    b = confident_belief()
    _, state = blend(JoystickSample(0.0, 0.6, 0.0), TOWARD_A, b, BlendState())
    # Weakly against it, and strongly at right angles to it (normalised robot command (0.625, 0.4)).
    for s in (JoystickSample(0.02, -0.3, -0.2), JoystickSample(0.04, 0.4 * 0.9, -0.625 * 0.9)):
        _, st_ = blend(s, TOWARD_A, b, state)
        assert st_.phase == "assisting"


def test_strong_input_across_the_robot_pauses_the_blend_for_that_step_only():
    b = confident_belief()
    _, state = blend(JoystickSample(0.0, 0.6, 0.0), TOWARD_A, b, BlendState())
    across = JoystickSample(0.04, 0.2, -0.9)                           # over 90 deg off, strong
    u, st_ = blend(across, TOWARD_A, b, state)
    assert st_.phase == "assisting" and st_.alpha == 0.0 and u == to_velocity(across, JC)
    along = JoystickSample(0.06, 0.6, 0.0)                            # agreeing again: blended at once
    u2, st2 = blend(along, TOWARD_A, b, st_)
    assert st2.alpha > 0.0 and u2 != to_velocity(along, JC)
    weak = JoystickSample(0.08, 0.2 * 0.4, -0.9 * 0.4)                 # as far off but weak: still blended
    _, st3 = blend(weak, TOWARD_A, b, st2)
    assert st3.alpha > 0.0


def test_confirm_mode_waits_for_a_held_forward_push():
    b = confident_belief()
    cfg = SharedControlConfig(mode="confirm")
    # A short push, a release, then a long one: only the long push confirms.
    samples = hold(0.7, 0.0, cfg.confirm_hold_s / 2) + hold(0.0, 0.0, 0.2, t0=0.5) + hold(0.7, 0.0, 2.0, t0=0.7)
    out = run(samples, b, TOWARD_A, BlendState(cfg))
    phases = [s.phase for _, s in out]
    first = phases.index("assisting")
    assert all(p == "waiting" for p in phases[:first])
    assert samples[first].t_s - 0.7 == pytest.approx(cfg.confirm_hold_s, abs=1.5 * DT)
    assert all(s.alpha == 0.0 for _, s in out[:first]) and out[-1][1].alpha > 0


def test_a_switch_latch_confirms_too():
    from assist.intent.joystick import SwitchInput
    b = confident_belief()
    cfg = SharedControlConfig(mode="confirm")
    sw, state = SwitchInput(), BlendState(cfg)
    for k in range(int(2.0 / DT)):
        s = sw.sample(k * DT, "forward" if k == 0 else None)
        _, state = blend(s, TOWARD_A, b, state)
    assert state.phase == "assisting"
    u, state = blend(sw.sample(2.0, "stop"), TOWARD_A, b, state)
    assert u == STOP


def test_off_mode_and_no_plan_pass_the_user_through():
    b = confident_belief()
    s = JoystickSample(0.0, 0.4, -0.3)
    u, state = blend(s, TOWARD_A, b, BlendState(SharedControlConfig(mode="off")))
    assert u == to_velocity(s, JC) and state.phase == "manual"
    u, state = blend(s, None, b, BlendState())
    assert u == to_velocity(s, JC) and state.alpha == 0.0


def test_a_new_commitment_clears_a_cancel():
    b = confident_belief()
    _, state = blend(JoystickSample(0.0, 0.6, 0.0), TOWARD_A, b, BlendState())
    _, state = blend(JoystickSample(0.02, -0.8, -0.3), TOWARD_A, b, state)
    assert state.phase == "cancelled"
    b2 = dataclasses.replace(b, commit_serial=b.commit_serial + 1)
    _, state = blend(JoystickSample(0.04, 0.6, 0.0), TOWARD_A, b2, state)
    assert state.phase == "assisting"


def test_output_respects_the_drive_profile():
    b = confident_belief()
    u, _ = blend(JoystickSample(0.0, 1.0, 0.0), VelocityCommand(3.0, 5.0), b, BlendState())
    assert u.v_mps <= JC.max_forward_mps and abs(u.omega_radps) <= JC.max_turn_radps


def test_bad_arguments_and_config():
    b = confident_belief()
    with pytest.raises(InputError, match="u_user"):
        blend(VelocityCommand(0.1, 0.0), TOWARD_A, b, BlendState())
    with pytest.raises(InputError, match="u_robot"):
        blend(JoystickSample(0, 0.5, 0), (0.5, 0.0), b, BlendState())
    with pytest.raises(ConfigError, match="confidence_high"):
        from_dict(SharedControlConfig, {"confidence_low": 0.9, "confidence_high": 0.8})
    with pytest.raises(ConfigError, match="mode"):
        from_dict(SharedControlConfig, {"mode": "autopilot"})


def test_a_forward_push_drives_the_plans_reverse_manoeuvre():
    b = confident_belief()
    backing = VelocityCommand(-0.3, 0.2)                 # a Reeds-Shepp cusp: the plan backs up
    push = hold(0.6, 0.0, 0.5)
    out = run(push, b, backing, BlendState())
    assert all(s.phase == "assisting" for _, s in out)
    assert all(u.v_mps < 0 for u, _ in out)              # the chair reverses, as planned
    # Without the rule the same push reads as input against the assistance.
    strict = SharedControlConfig(forward_is_consent=False)
    _, state = blend(push[0], backing, b, BlendState(strict))
    assert state.phase == "cancelled"
    # Pulling back hard while the plan drives forward still cancels.
    _, state = blend(JoystickSample(0.0, -0.9, 0.0), TOWARD_A, b, BlendState())
    assert state.phase == "cancelled"
