"""Intent inference: the turn evidence (a turn of the stick toward a location is evidence for it at
once, before the chair has made any progress toward it). The shipped belief leaves it off
(config/intent.yaml says why); these tests turn it on at the weight the sweep measured."""

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from assist.intent.belief import initial_belief
from assist.intent.config import IntentConfig
from assist.intent.joystick import JoystickConfig, JoystickSample, to_velocity
from common.config import from_dict
from common.errors import ConfigError
from common.geometry import Pose2D
from intent_fixtures import cand

JC = JoystickConfig()
DT = 1.0 / JC.rate_hz
ORIGIN = Pose2D(0.0, 0.0, 0.0)
OFF = IntentConfig(turn_toward_nats_per_s=0.0)
ON = dataclasses.replace(OFF, turn_toward_nats_per_s=2.5)


def step_pose(pose, s):
    v = to_velocity(s, JC)
    return Pose2D(pose.x_m + v.v_mps * DT * math.cos(pose.yaw_rad),
                  pose.y_m + v.v_mps * DT * math.sin(pose.yaw_rad), pose.yaw_rad + v.omega_radps * DT)


def run(b, cmds, pose=ORIGIN):
    t = 0.0
    for f, w, n in cmds:
        for _ in range(n):
            s = JoystickSample(t, f, w)
            b = b.update(pose, s, DT)
            pose = step_pose(pose, s)
            t += DT
    return b


def test_a_turn_toward_a_location_raises_it_before_any_progress():
    # Lined up with "ahead" (3 m straight on); "left" is 90 deg to the left. The chair has driven
    # 0.96 m at "ahead" for 2 s (committed); then the user turns left on the spot for 1 s.
    cands = [cand(3.0, 0.0, 0.0, "ahead"), cand(0.0, 3.0, math.pi / 2, "left")]
    after = {}
    for name, cfg in (("on", ON), ("off", OFF)):
        b = run(initial_belief(cands, cfg), [(0.6, 0.0, int(2.0 / DT))])
        assert b.committed == 0
        after[name] = run(b, [(0.0, 0.8, int(1.0 / DT))], pose=Pose2D(0.96, 0.0, 0.0))
    assert after["on"].top == 1 and after["on"].posterior[1] > 0.5
    assert after["off"].top == 0                     # progress alone has not got there yet
    assert after["on"].posterior[1] > 2 * after["off"].posterior[1]


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(st.floats(1.0, 6.0), st.floats(0.2, 3.0), st.floats(-math.pi, math.pi)), min_size=1, max_size=3),
       st.lists(st.tuples(st.floats(-1.0, 1.0), st.floats(-1.0, 1.0), st.integers(1, 40)), min_size=1, max_size=5))
def test_mirrored_turns_give_mirrored_beliefs(half, cmds):
    # Locations mirrored across the chair's heading line (y -> -y): turning right gives the
    # mirror image of the belief that turning left gives.
    cands = []
    for x, y, yaw in half:
        cands += [cand(x, y, yaw, "left"), cand(x, -y, -yaw, "right")]
    p = run(initial_belief(cands, ON), cmds).posterior
    q = run(initial_belief(cands, ON), [(f, -w, n) for f, w, n in cmds]).posterior
    assert np.allclose(p[0::2], q[1::2], atol=1e-9) and np.allclose(p[1::2], q[0::2], atol=1e-9)


def test_turn_evidence_is_capped_like_the_rest():
    # Even a strong turn weight gains no location more than the evidence cap per second.
    cfg = dataclasses.replace(ON, turn_toward_nats_per_s=50.0)
    cands = [cand(3.0, 0.0, 0.0, "a"), cand(0.0, 3.0, math.pi / 2, "b"), cand(0.0, -3.0, -math.pi / 2, "c")]
    b0 = initial_belief(cands, cfg)
    rates = b0._evidence_rates(ORIGIN, JoystickSample(0.0, 0.0, 1.0))
    assert np.all(np.abs(rates) <= cfg.max_evidence_nats_per_s + 1e-12)
    p = run(b0, [(0.0, 1.0, int(5.0 / DT))]).posterior
    assert p.min() > 0 and math.log(p.max() / p.min()) <= 2 * cfg.max_log_odds + 1e-9


@pytest.mark.parametrize("data, field", [
    ({"turn_toward_nats_per_s": -1.0}, "turn_toward_nats_per_s"),
    ({"turn_gain_per_rad": 0.0}, "turn_gain_per_rad"),
    ({"turn_lag_s": 3.0}, "turn_lag_s"),
])
def test_bad_turn_evidence_config_names_the_field(data, field):
    with pytest.raises(ConfigError) as e:
        from_dict(IntentConfig, data)
    assert e.value.field == field
