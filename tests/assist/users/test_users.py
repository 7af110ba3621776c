"""Scripted users: YAML loading and validation, and each kind's behaviour."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from assist.intent.joystick import JoystickConfig, to_velocity
from assist.users.scripted import SegmentsUser, SteeringUser, make_user, resolve_target
from assist.users.specs import (NoInputUserSpec, Segment, SegmentsUserSpec, SteeringUserSpec, TargetChange, TargetSpec,
                                load_user, shipped_users, user_from_dict)
from common.errors import ConfigError, InputError
from common.geometry import Pose2D
from intent_fixtures import cand

JC = JoystickConfig()
DT = 1.0 / JC.rate_hz




# A desk facing -x at x = 3 with two places on its front edge, and a table to the left facing -y.
CANDS = [cand(3.0, 0.6, 0.0, "desk"), cand(3.0, -0.6, 0.0, "desk"), cand(0.5, 3.5, math.pi / 2, "table")]


def drive(user, cands, start, seconds, seed=0):
    """Unicycle integration of the user's commands (Euler at the joystick rate)."""
    rng = np.random.default_rng(seed)
    pose, out = start, []
    for k in range(int(seconds / DT)):
        s = user.command(k * DT, pose, cands, rng)
        v = to_velocity(s, JC)
        pose = Pose2D(pose.x_m + v.v_mps * DT * math.cos(pose.yaw_rad),
                      pose.y_m + v.v_mps * DT * math.sin(pose.yaw_rad), pose.yaw_rad + v.omega_radps * DT)
        out.append((s, pose))
    return out


def test_every_shipped_user_loads_and_runs():
    names = shipped_users()
    assert {"idle", "steer_steady", "change_mind", "forward_then_left"} <= set(names)
    for name in names:
        user = make_user(load_user(name))
        samples = [user.command(k * DT, Pose2D(0, 0, 0), CANDS, np.random.default_rng(1)) for k in range(100)]
        assert all(-1 <= s.forward <= 1 and -1 <= s.turn <= 1 for s in samples)


def test_unknown_user_name_lists_the_shipped_ones():
    with pytest.raises(ConfigError, match="steer_steady"):
        load_user("no_such_user")


@pytest.mark.parametrize("data, field", [
    ({"description": "x"}, "kind"),
    ({"kind": "teleport"}, "kind"),
    ({"kind": "steer", "noise_std": -0.1}, "noise_std"),
    ({"kind": "steer", "duty": 1.5}, "duty"),
    ({"kind": "steer", "reaction_dealy_s": 0.2}, "reaction_dealy_s"),
    ({"kind": "steer", "target": {"index": -1}}, "target.index"),
    ({"kind": "steer", "changes": [{"at_s": 5, "target": {"index": 1}}, {"at_s": 2}]}, "changes[1].at_s"),
    ({"kind": "steer", "cruise": 0.2, "min_forward": 0.3}, "min_forward"),
    ({"kind": "segments", "segments": []}, "segments"),
    ({"kind": "segments", "segments": [{"t0_s": 0, "t1_s": 2}, {"t0_s": 1, "t1_s": 3}]}, "segments[1].t0_s"),
    ({"kind": "segments", "segments": [{"t0_s": 2, "t1_s": 1}]}, "segments[0].t1_s"),
    ({"kind": "segments", "segments": [{"t0_s": 0, "t1_s": 1, "forward": 2}]}, "segments[0].forward"),
])
def test_bad_user_yaml_names_the_field(tmp_path, data, field):
    import yaml
    p = tmp_path / "u.yaml"
    p.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError) as e:
        load_user(p)
    assert e.value.field == field and str(p) in str(e.value)


def test_typo_gets_a_suggestion_and_broken_yaml_is_reported(tmp_path):
    with pytest.raises(ConfigError, match="did you mean 'reaction_delay_s'"):
        user_from_dict({"kind": "steer", "reaction_dealy_s": 0.2})
    p = tmp_path / "bad.yaml"
    p.write_text("kind: steer\nnoise_std: [0.1\n")
    with pytest.raises(ConfigError, match="not valid YAML"):
        load_user(p)
    p.write_text("- just\n- a list\n")
    with pytest.raises(ConfigError, match="mapping"):
        load_user(p)


def test_segments_user_holds_each_segment_and_releases_between():
    u = SegmentsUser(user_from_dict({"kind": "segments", "segments": [
        {"t0_s": 1.0, "t1_s": 2.0, "forward": 0.5, "turn": -0.2}, {"t0_s": 3.0, "t1_s": 4.0, "turn": 0.7}]}))
    at = {t: u.command(t, Pose2D(0, 0, 0), [], None) for t in (0.5, 1.0, 1.99, 2.0, 2.5, 3.5, 4.0)}
    assert (at[1.0].forward, at[1.0].turn) == (0.5, -0.2) and at[1.99].forward == 0.5
    assert (at[3.5].forward, at[3.5].turn) == (0.0, 0.7)
    for t in (0.5, 2.0, 2.5, 4.0):
        assert (at[t].forward, at[t].turn) == (0.0, 0.0)


def test_no_input_user_never_deflects():
    u = make_user(NoInputUserSpec())
    assert all(u.command(k * DT, Pose2D(0, 0, 0), CANDS, np.random.default_rng(0)).deflection == 0 for k in range(50))


def test_resolve_target_by_index_structure_and_point():
    assert resolve_target(TargetSpec(index=2), CANDS) == 2
    assert resolve_target(TargetSpec(structure="desk", index=1), CANDS) == 1
    assert resolve_target(TargetSpec(structure="table"), CANDS) == 2
    assert resolve_target(TargetSpec(near_xy_m=(3.1, -0.5)), CANDS) == 1
    with pytest.raises(InputError, match="structure 'sofa'.*desk, table"):
        resolve_target(TargetSpec(structure="sofa"), CANDS)
    with pytest.raises(InputError, match="index 5"):
        resolve_target(TargetSpec(index=5), CANDS)


@pytest.mark.parametrize("target", [0, 1, 2])
def test_steering_user_reaches_its_target(target):
    spec = SteeringUserSpec(target=TargetSpec(index=target), noise_std=0.05)
    run = drive(SteeringUser(spec), CANDS, Pose2D(0.0, 0.0, 0.0), 25.0)
    end = run[-1][1]
    loc = CANDS[target].location
    assert np.hypot(*(end.xy - loc.xy)) < spec.stop_distance_m + 0.1
    assert abs(math.remainder(end.yaw_rad - loc.yaw_rad, 2 * math.pi)) < math.radians(15)
    assert run[-1][0].deflection == 0.0         # and lets go of the stick there


def test_steering_user_goes_around_the_table_edge_from_behind():
    # Start behind the desk's edge line: the straight line to the staging pose crosses the edge.
    c = cand(3.0, 0.0, 0.0, "desk")
    run = drive(SteeringUser(SteeringUserSpec()), [c], Pose2D(4.2, 0.1, math.pi), 30.0)
    assert not [p for _, p in run if abs(p.y_m) < 0.38 and 2.95 < p.x_m < 3.05]   # never through the edge
    assert max(abs(p.y_m) for _, p in run) > 0.5                                 # went round an end
    assert np.hypot(*(run[-1][1].xy - c.location.xy)) < 0.35


def test_same_seed_same_commands_different_seed_different():
    spec = load_user("steer_tremor")
    a = [s for s, _ in drive(make_user(spec), CANDS, Pose2D(0, 0, 0), 5.0, seed=3)]
    b = [s for s, _ in drive(make_user(spec), CANDS, Pose2D(0, 0, 0), 5.0, seed=3)]
    c = [s for s, _ in drive(make_user(spec), CANDS, Pose2D(0, 0, 0), 5.0, seed=4)]
    assert a == b and a != c


def test_reaction_delay_postpones_the_first_input():
    for delay in (0.0, 0.5, 1.2):
        run = drive(SteeringUser(SteeringUserSpec(reaction_delay_s=delay)), CANDS, Pose2D(0, 0, 0), 3.0)
        first = next(k for k, (s, _) in enumerate(run) if s.deflection > 0)
        assert first * DT == pytest.approx(delay, abs=DT + 1e-9)


def test_duty_cycle_sets_the_share_of_time_with_input():
    # A target far away so the clean command never stops; 400 s is about 100 on/off cycles.
    far = [cand(200.0, 0.0, 0.0, "far")]
    for duty in (0.3, 0.7):
        u = SteeringUser(SteeringUserSpec(duty=duty, input_period_s=4.0, reaction_delay_s=0.0))
        rng = np.random.default_rng(11)
        # The pose creeps along so that the user never finds the chair stalled.
        on = np.mean([u.command(k * DT, Pose2D(0.3 * k * DT, 0, 0), far, rng).deflection > 0 for k in range(int(400 / DT))])
        assert abs(on - duty) < 0.12


def test_tremor_shows_at_its_frequency():
    far = [cand(200.0, 0.0, 0.0, "far")]
    u = SteeringUser(SteeringUserSpec(tremor_amplitude=0.2, tremor_frequency_hz=6.0, reaction_delay_s=0.0))
    rng = np.random.default_rng(0)
    turn = np.array([u.command(k * DT, Pose2D(0, 0, 0), far, rng).turn for k in range(int(10 / DT))])
    spec = np.abs(np.fft.rfft(turn - turn.mean()))
    freqs = np.fft.rfftfreq(len(turn), DT)
    assert freqs[np.argmax(spec)] == pytest.approx(6.0, abs=0.2)
    assert np.ptp(turn) == pytest.approx(0.4, abs=0.02)


@settings(max_examples=25, deadline=None)
@given(st.floats(0, 1), st.floats(0, 1), st.integers(0, 2**31 - 1))
def test_commands_always_within_full_deflection(noise, tremor, seed):
    u = SteeringUser(SteeringUserSpec(noise_std=noise, tremor_amplitude=tremor, reaction_delay_s=0.0))
    rng = np.random.default_rng(seed)
    for k in range(50):
        s = u.command(k * DT, Pose2D(0.1 * k, 0, 0.05 * k), CANDS, rng)
        assert -1 <= s.forward <= 1 and -1 <= s.turn <= 1


def test_user_keeps_its_target_when_perception_reorders_and_moves_it():
    u = SteeringUser(SteeringUserSpec(target=TargetSpec(index=0)))
    rng = np.random.default_rng(0)
    u.command(0.0, Pose2D(0, 0, 0), CANDS, rng)
    assert u.goal.location == CANDS[0].location
    nudged = [cand(3.05, -0.62, 0.02, "desk"), cand(0.5, 3.5, math.pi / 2, "table"), cand(2.96, 0.64, -0.03, "desk")]
    u.command(DT, Pose2D(0, 0, 0), nudged, rng)
    assert u.goal.location == nudged[2].location      # the same physical place, now listed third


def test_user_with_no_candidates_waits_and_then_steers():
    u = SteeringUser(SteeringUserSpec(reaction_delay_s=0.0))
    rng = np.random.default_rng(0)
    assert u.command(0.0, Pose2D(0, 0, 0), [], rng).deflection == 0.0
    assert u.command(DT, Pose2D(0, 0, 0), CANDS, rng).deflection > 0.0


def test_change_of_mind_switches_the_goal_at_its_time():
    spec = SteeringUserSpec(target=TargetSpec(index=0), changes=(TargetChange(2.0, TargetSpec(index=2)),))
    u = SteeringUser(spec)
    rng = np.random.default_rng(0)
    goals = [u.command(k * DT, Pose2D(0, 0, 0), CANDS, rng) and u.goal for k in range(int(3 / DT))]
    switch = next(k for k, g in enumerate(goals) if g.location == CANDS[2].location)
    assert switch * DT == pytest.approx(2.0, abs=DT)
    assert all(g.location == CANDS[0].location for g in goals[:switch])



def test_every_user_field_is_documented():
    import dataclasses
    from pathlib import Path
    from assist.users.specs import Segment
    doc = (Path(__file__).resolve().parents[3] / "docs" / "users.md").read_text()
    for cls in (SegmentsUserSpec, SteeringUserSpec, NoInputUserSpec, Segment, TargetSpec, TargetChange):
        for f in dataclasses.fields(cls):
            assert f"`{f.name}`" in doc or f".{f.name}`" in doc, f"{cls.__name__}.{f.name} is not in docs/users.md"


def test_user_stopped_askew_backs_out_and_tries_again():
    """Arriving 10 deg askew (a start that leaves no room to straighten), the user backs out straight,
    steers in again, and stops for good once square or out of retries."""
    c = cand(3.0, 0.0, 0.0, "desk")
    spec = SteeringUserSpec(retries=2, accept_heading_deg=2.0, accept_lateral_m=0.03, back_off_m=0.6)
    user = SteeringUser(spec)
    start = Pose2D(2.55, 0.08, math.radians(-10))       # already within the stop distance, askew
    run = drive(user, [c], start, 40.0)
    fwd = np.array([s.forward for s, _ in run])
    assert (fwd < -0.1).any()                          # it reversed...
    k_back = int(np.argmax(fwd < -0.1))
    assert (fwd[k_back:] > 0.1).any()                  # ...then drove in again
    assert user.attempts >= 2
    end = run[-1][1]
    rel = end.relative_to(c.location)
    assert user.attempts == 3 or (abs(rel.y_m) <= 0.03 and abs(math.degrees(rel.yaw_rad)) <= 2.0)
    assert run[-1][0].deflection == 0.0


def test_user_square_on_arrival_does_not_retry():
    c = cand(3.0, 0.0, 0.0, "desk")
    user = SteeringUser(SteeringUserSpec(retries=2))
    run = drive(user, [c], Pose2D(0.5, 0.0, 0.0), 25.0)
    assert user.attempts == 1
    assert min(s.forward for s, _ in run) >= 0.0        # never reversed


def test_finished_means_done_for_good():
    assert make_user(NoInputUserSpec()).finished(0.0)
    seg = make_user(SegmentsUserSpec(segments=(Segment(0.0, 2.0, forward=0.5),)))
    assert not seg.finished(1.0) and seg.finished(2.0)
    # An intermittent steering user resting between bursts is not finished; one at the target is.
    c = cand(3.0, 0.0, 0.0, "desk")
    user = SteeringUser(SteeringUserSpec(duty=0.5, input_period_s=2.0))
    rng = np.random.default_rng(0)
    pose, rests, t = Pose2D(0.5, 0.0, 0.0), 0, 0.0
    for k in range(int(40.0 / DT)):
        t = k * DT
        s = user.command(t, pose, [c], rng)
        if s.deflection == 0.0 and not user.finished(t):
            rests += 1
        v = to_velocity(s, JC)
        pose = Pose2D(pose.x_m + v.v_mps * DT * math.cos(pose.yaw_rad),
                      pose.y_m + v.v_mps * DT * math.sin(pose.yaw_rad), pose.yaw_rad + v.omega_radps * DT)
    assert rests > 0 and user.finished(t)
    # A change of mind still to come keeps the user going.
    later = SteeringUser(SteeringUserSpec(changes=(TargetChange(at_s=100.0, target=TargetSpec(index=0)),)))
    drive(later, [c], Pose2D(0.5, 0.0, 0.0), 20.0)
    assert not later.finished(20.0)


def test_user_pushing_against_a_chair_that_does_not_move_lets_go():
    c = cand(3.0, 0.0, 0.0, "desk")
    user = SteeringUser(SteeringUserSpec(stall_s=1.5, reaction_delay_s=0.0))
    rng = np.random.default_rng(0)
    held = Pose2D(1.0, 0.0, 0.0)                     # 2 m short of the goal, held still
    out = [user.command(k * DT, held, [c], rng) for k in range(int(3.0 / DT))]
    pushing = [k * DT for k, s in enumerate(out) if s.deflection > 0]
    assert pushing and pushing[0] < 0.1             # pushes at once...
    assert 1.4 < pushing[-1] < 1.7                   # ...gives up after stall_s...
    assert user.finished(3.0)                        # ...and is done (no retries configured)


def test_steering_user_who_sees_the_room_drives_round_the_furniture_in_the_way():
    from assist.users.route import RouteMap
    # The target faces +x at (4, 0); a cabinet (1.5 x 1.2 m) stands between the start and its staging pose.
    c = cand(4.0, 0.0, 0.0, "desk")
    cabinet = np.array([[1.2, -0.6], [2.7, -0.6], [2.7, 0.6], [1.2, 0.6]])
    room = RouteMap.of_footprints([cabinet], 0.32, (-2.0, -4.0, 6.0, 4.0))

    def through(run):
        return [p for _, p in run if 1.2 - 0.3 < p.x_m < 2.7 + 0.3 and abs(p.y_m) < 0.6 + 0.3]

    blind = drive(SteeringUser(SteeringUserSpec()), [c], Pose2D(0.0, 0.0, 0.0), 30.0)
    assert through(blind)                                        # without the room: straight through
    seeing = drive(SteeringUser(SteeringUserSpec(), room), [c], Pose2D(0.0, 0.0, 0.0), 40.0)
    assert not through(seeing)                                   # with it: round the cabinet
    end = seeing[-1][1]
    assert np.hypot(*(end.xy - c.location.xy)) < 0.35
    assert abs(math.remainder(end.yaw_rad - c.location.yaw_rad, 2 * math.pi)) < math.radians(15)
