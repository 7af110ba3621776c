"""Intent inference: posterior invariants, who wins, forgetting, commitment and carry-over."""

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from assist.intent.belief import Belief, initial_belief
from assist.intent.config import IntentConfig, load_intent_config
from assist.intent.geometry import Target, approach_cost, match_targets
from assist.intent.joystick import JoystickConfig, JoystickSample, to_velocity
from assist.users.specs import SteeringUserSpec, TargetChange, TargetSpec
from assist.users.scripted import SteeringUser
from common.config import from_dict
from common.errors import ConfigError, InputError
from common.geometry import Pose2D
from intent_fixtures import cand

JC = JoystickConfig()
DT = 1.0 / JC.rate_hz
ORIGIN = Pose2D(0.0, 0.0, 0.0)




# A desk ahead (facing -x) with two places, a table to the left (facing -y) with one.
CANDS = [cand(3.5, 0.6, 0.0, "desk"), cand(3.5, -0.6, 0.0, "desk"), cand(0.5, 3.5, math.pi / 2, "table")]


def step_pose(pose, s):
    v = to_velocity(s, JC)
    return Pose2D(pose.x_m + v.v_mps * DT * math.cos(pose.yaw_rad),
                  pose.y_m + v.v_mps * DT * math.sin(pose.yaw_rad), pose.yaw_rad + v.omega_radps * DT)


def closed_loop(user, cands, seconds, start=ORIGIN, seed=0, belief=None):
    """The user drives a unicycle chair; the belief watches. Returns [(t, sample, pose, belief)]."""
    rng = np.random.default_rng(seed)
    b = belief or initial_belief(cands)
    pose, out = start, []
    for k in range(int(round(seconds / DT))):
        t = k * DT
        s = user.command(t, pose, cands, rng)
        b = b.update(pose, s, DT)
        out.append((t, s, pose, b))
        pose = step_pose(pose, s)
    return out


def feed(b, samples, pose=ORIGIN):
    for s in samples:
        b = b.update(pose, s, DT)
    return b


def hold(forward, turn, seconds, t0=0.0):
    return [JoystickSample(t0 + k * DT, forward, turn) for k in range(int(round(seconds / DT)))]


layouts = st.lists(st.tuples(st.floats(1.0, 6.0), st.floats(-3.0, 3.0), st.floats(-math.pi, math.pi),
                             st.sampled_from(["a", "b", "c"])), min_size=1, max_size=6)
commands = st.lists(st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.integers(1, 30)), min_size=1, max_size=8)


def run_commands(b, cmds, pose=ORIGIN):
    t = 0.0
    for f, w, n in cmds:
        for _ in range(n):
            b = b.update(pose, JoystickSample(t, f, w), DT)
            pose = step_pose(pose, JoystickSample(t, f, w))
            t += DT
    return b


@settings(max_examples=60, deadline=None)
@given(layouts, commands)
def test_posterior_is_a_distribution_at_both_levels(layout, cmds):
    cands = [cand(x, y, yaw, sid) for x, y, yaw, sid in layout]
    b = run_commands(initial_belief(cands), cmds)
    p = b.posterior
    assert np.all(p >= 0) and p.sum() == pytest.approx(1.0)
    assert sum(b.structure_posterior.values()) == pytest.approx(1.0)
    for g, sid in enumerate(b.structures):
        idx = b.group == g
        assert p[idx].sum() == pytest.approx(b.structure_posterior[sid])
        assert b.location_given_structure[idx].sum() == pytest.approx(1.0)
    # The floor: nothing is ever ruled out entirely.
    assert p.min() > 0 and np.log(p.max() / p.min()) <= 2 * b.model.config.max_log_odds + 1e-9


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(st.floats(1.0, 6.0), st.floats(0.2, 3.0), st.floats(-math.pi, math.pi)), min_size=1, max_size=3),
       st.lists(st.tuples(st.floats(0.0, 1.0), st.integers(1, 40)), min_size=1, max_size=5))
def test_mirror_symmetric_layout_gives_symmetric_beliefs(half, pushes):
    # Each location and its mirror image across the chair's heading line (y -> -y), on two
    # mirrored structures; straight forward/back input cannot prefer either side.
    cands = []
    for x, y, yaw in half:
        cands += [cand(x, y, yaw, "left"), cand(x, -y, -yaw, "right")]
    b = run_commands(initial_belief(cands), [(f, 0.0, n) for f, n in pushes])
    p = b.posterior
    assert np.allclose(p[0::2], p[1::2], atol=1e-9)
    assert b.structure_posterior["left"] == pytest.approx(b.structure_posterior["right"], abs=1e-9)


@settings(max_examples=40, deadline=None)
@given(layouts, commands, st.randoms(use_true_random=False))
def test_permuting_the_locations_permutes_the_posterior(layout, cmds, rnd):
    cands = [cand(x, y, yaw, sid) for x, y, yaw, sid in layout]
    perm = list(range(len(cands)))
    rnd.shuffle(perm)
    a = run_commands(initial_belief(cands), cmds).posterior
    b = run_commands(initial_belief([cands[i] for i in perm]), cmds).posterior
    assert np.allclose(b, a[perm], atol=1e-9)


@pytest.mark.parametrize("target", [0, 1, 2])
def test_a_user_steering_at_one_location_wins_it(target):
    user = SteeringUser(SteeringUserSpec(target=TargetSpec(index=target), noise_std=0.1))
    run = closed_loop(user, CANDS, 20.0, seed=target)
    arrived = next(i for i in range(len(run) - 1, 0, -1) if run[i][1].deflection > 0)
    b = run[arrived][3]
    assert b.top == target and b.committed == target
    assert b.posterior[target] > 0.6
    # Never committed to anything else on the way.
    assert {r[3].committed for r in run[:arrived]} <= {None, target}


def test_no_input_keeps_the_belief_at_the_prior():
    b0 = initial_belief(CANDS)
    b = feed(b0, hold(0.0, 0.0, 10.0))
    assert np.allclose(b.posterior, b0.prior) and np.allclose(b0.prior, 1 / 3)
    assert b.committed is None and not b.input_active
    # Inside the dead zone counts as no input too.
    b = feed(b0, hold(0.5 * JC.dead_zone, 0.3 * JC.dead_zone, 5.0))
    assert np.allclose(b.posterior, 1 / 3)


def test_belief_relaxes_back_to_uniform_after_input_stops():
    user = SteeringUser(SteeringUserSpec(target=TargetSpec(index=2)))
    run = closed_loop(user, CANDS, 4.0)
    b, pose = run[-1][3], run[-1][2]
    assert b.posterior[2] > 0.6
    gaps = []
    for k in range(int(30 / DT)):
        b = b.update(pose, JoystickSample(4.0 + k * DT, 0.0, 0.0), DT)
        gaps.append(np.abs(b.posterior - 1 / 3).max())
    assert np.all(np.diff(gaps) <= 1e-12)                     # steadily back toward uniform
    assert gaps[-1] < 0.01
    assert b.committed is None                                 # released once the information is gone


def test_change_of_mind_is_followed_within_two_seconds():
    spec = SteeringUserSpec(target=TargetSpec(index=0), changes=(TargetChange(5.0, TargetSpec(index=2)),),
                            noise_std=0.05)
    run = closed_loop(SteeringUser(spec), CANDS, 12.0, seed=1)
    before = [r[3] for r in run if 4.0 <= r[0] < 5.0]
    assert all(b.committed == 0 for b in before)
    # The user wants the table from 5 s on: after a 0.3 s reaction they turn 125 deg on the spot.
    top = next(r[0] for r in run if r[0] >= 5.0 and r[3].top == 2)
    committed = next(r[0] for r in run if r[0] >= 5.0 and r[3].committed == 2)
    assert top - 5.0 <= 2.0
    # The commitment follows once the new location leads by switch_margin for switch_dwell_s
    # (the hysteresis that stops flip-flopping), soon after the belief.
    assert committed - top <= 1.5
    assert all(r[3].committed == 2 for r in run if r[0] >= committed)   # and stays


def _wiggle(cfg, seconds=40.0, reverse_at=None):
    """A user on the spot between two mirrored locations who turns toward one until its lead
    reaches `reverse_at` (taking t1), then turns the other way and back by turns, 2 t1 each: by
    symmetry, input that keeps the lead swinging about +-reverse_at. Returns the committed index
    after every step."""
    cands = [cand(3.0, 1.0, 0.0, "a"), cand(3.0, -1.0, 0.0, "b")]
    b, pose, turn, t1, commits = initial_belief(cands, cfg), ORIGIN, 0.5, None, []
    for k in range(int(seconds / DT)):
        t = k * DT
        s = JoystickSample(t, 0.0, turn)
        b = b.update(pose, s, DT)
        pose = step_pose(pose, s)
        if t1 is None and b.posterior[0] - b.posterior[1] >= reverse_at:
            t1 = t
        if t1 is not None:
            turn = -0.5 if int((t - t1) // (2 * t1)) % 2 == 0 else 0.5
        commits.append(b.committed)
    return commits


def _changes(commits):
    return [c for i, c in enumerate(commits) if i and c != commits[i - 1]]


def test_commitment_does_not_flip_flop_under_alternating_ambiguous_input():
    cfg = IntentConfig(commit_dwell_s=0.0)      # isolate the switching hysteresis
    band = cfg.commit_margin + 0.25 * (cfg.switch_margin - cfg.commit_margin)
    commits = _wiggle(cfg, reverse_at=band)
    assert _changes(commits) == [commits[-1]] and commits[-1] is not None     # one commitment, kept
    # The same input flip-flops a rule without hysteresis: it is not too weak to matter.
    naive = dataclasses.replace(cfg, switch_margin=cfg.commit_margin + 0.01, switch_dwell_s=0.0)
    assert len(_changes(_wiggle(naive, reverse_at=band))) >= 4


def test_commit_dwell_ignores_brief_leads():
    def brief_lead(cfg):
        # Turn toward "a" until it just meets the commit rule, then back the other way.
        cands = [cand(3.0, 1.0, 0.0, "a"), cand(3.0, -1.0, 0.0, "b")]
        b, pose, turn, commits = initial_belief(cands, cfg), ORIGIN, 0.5, []
        for k in range(int(4.0 / DT)):
            s = JoystickSample(k * DT, 0.0, turn)
            b = b.update(pose, s, DT)
            pose = step_pose(pose, s)
            if b.posterior[0] - b.posterior[1] >= cfg.commit_margin and b.posterior[0] >= cfg.commit_prob:
                turn = -0.5
            commits.append(b.committed)
        return commits

    cfg = IntentConfig()
    # The brief lead of "a" is never committed (the turn back may, later, commit "b").
    assert 0 not in brief_lead(cfg)
    assert 0 in brief_lead(dataclasses.replace(cfg, commit_dwell_s=0.0))


def test_switching_commitment_needs_the_larger_margin_for_the_dwell_time():
    cfg = IntentConfig()
    cands = [cand(3.0, 1.5, 0.0, "a"), cand(3.0, -1.5, 0.0, "b")]
    b = feed(initial_belief(cands, cfg), hold(0.0, 1.0, 2.5))            # turn left: "a"
    assert b.committed == 0
    serial = b.commit_serial
    # Now turn right until "b" leads by more than commit_margin but less than switch_margin.
    t = 2.5
    while b.posterior[1] - b.posterior[0] < (cfg.commit_margin + cfg.switch_margin) / 2:
        b = b.update(ORIGIN, JoystickSample(t, 0.0, -1.0), DT)
        t += DT
        assert b.committed == 0
    # Hold that lead with no input: it never reaches switch_margin, so no switch.
    b2 = feed(b, hold(0.0, 0.0, 3.0, t0=t))
    assert b2.committed == 0 and b2.commit_serial == serial
    # Keep turning right: it switches, but only after the lead has held for the dwell time.
    first_lead = None
    while b.committed == 0:
        b = b.update(ORIGIN, JoystickSample(t, 0.0, -1.0), DT)
        t += DT
        if first_lead is None and b.posterior[1] - b.posterior[0] >= cfg.switch_margin:
            first_lead = t
    assert b.committed == 1 and b.commit_serial == serial + 1
    assert t - first_lead >= cfg.switch_dwell_s - 1.5 * DT


def test_carry_over_matches_moved_locations_and_handles_new_and_vanished():
    b = feed(initial_belief(CANDS), hold(0.0, 1.0, 2.5))              # turning left: the table
    assert b.committed == 2
    b = feed(b, hold(0.0, 0.0, 2.0, t0=2.5))       # a pause: the ratios relax inside the log-odds floor
    assert b.committed == 2
    p = b.posterior
    assert p[2] / p[0] < math.exp(b.model.config.max_log_odds)    # so the floor leaves the ratios as they are
    # Next frame: the desk's right place is gone, the other two moved a few cm and are listed in
    # another order, and a new place appears on the table.
    moved = [cand(0.53, 3.48, math.pi / 2 + 0.02, "table"), cand(2.0, 4.0, math.pi / 2, "table"),
             cand(3.46, 0.62, -0.03, "desk")]
    c = b.with_candidates(moved)
    q = c.posterior
    assert q.sum() == pytest.approx(1.0)
    assert c.committed == 0 and c.commit_serial == b.commit_serial
    # The survivors keep their ratio; the newcomer gets the prior share before renormalising.
    assert q[0] / q[2] == pytest.approx(p[2] / p[0], rel=1e-6)
    assert q[1] / q[2] == pytest.approx((1 / 3) / p[0], rel=1e-6)
    # Passing candidates to update does the same.
    d = b.update(ORIGIN, JoystickSample(4.5, 0.0, 0.0), DT, moved)
    assert d.committed == 0 and len(d.posterior) == 3


def test_carry_over_drops_a_vanished_commitment_and_keeps_identical_frames():
    b = feed(initial_belief(CANDS), hold(0.0, 1.0, 2.5))
    assert b.committed == 2
    assert b.with_candidates(list(CANDS)) is b
    gone = b.with_candidates(CANDS[:2])
    assert gone.committed is None and gone.posterior.sum() == pytest.approx(1.0)
    empty = b.with_candidates([])
    assert empty.posterior.size == 0 and empty.top is None
    assert empty.update(ORIGIN, JoystickSample(0.0, 1.0, 0.0), DT).committed is None


def test_match_targets_respects_the_gates_and_is_one_to_one():
    t = [Target(Pose2D(0, 0, 0), Pose2D(-1, 0, 0), "a"), Target(Pose2D(1, 0, 0), Pose2D(0, 0, 0), "a")]
    moved = [Target(Pose2D(0.9, 0.05, 0.1), Pose2D(0, 0, 0), "a"), Target(Pose2D(0.05, 0, math.pi), Pose2D(0, 0, 0), "a"),
             Target(Pose2D(0.1, 0.0, 0.0), Pose2D(0, 0, 0), "a")]
    assert match_targets(t, moved, 0.3, math.radians(20)) == [1, None, 0]


def test_custom_cost_to_go_is_used_and_checked():
    calls = []

    def euclid(pose, target):
        calls.append(target)
        return float(np.hypot(*(pose.xy - target.staging_pose.xy)))

    b = feed(initial_belief(CANDS, cost_to_go=euclid), hold(1.0, 0.0, 2.0))
    assert calls and b.top in (0, 1)            # straight ahead: toward the desk
    with pytest.raises(InputError, match="cost_to_go"):
        feed(initial_belief(CANDS, cost_to_go=lambda p, t: math.nan), hold(1.0, 0.0, 0.1))


def test_default_cost_prefers_the_lined_up_approach():
    c = Target(Pose2D(3.0, 0.0, 0.0), Pose2D(2.03, 0.0, 0.0), "d")
    lined_up = approach_cost(Pose2D(1.0, 0.0, 0.0), c)
    turned = approach_cost(Pose2D(1.0, 0.0, math.pi / 2), c)
    behind = approach_cost(Pose2D(4.0, 0.0, math.pi), c)       # beyond the edge: must go around it
    assert lined_up < turned
    # At least the way round an end of the edge (half a box plus the clearance to the side),
    # not straight through the table.
    end = np.array([3.0, c.edge_hi_m + IntentConfig().clearance_m])
    detour = np.hypot(*(end - [4.0, 0.0])) + np.hypot(*(end - [2.03, 0.0])) + 0.97
    # (The offsets' rounding, smooth_m, may shave up to half of it off a leg.)
    assert behind >= detour - IntentConfig().smooth_m and detour > (4.0 - 2.03) + 0.97 + 0.4


def test_the_perceived_top_widens_the_edge_the_way_round_goes_past():
    """A candidate that knows how far its top reaches (edge_span_m) is gone round beyond that
    reach, never less than half a box to each side; other candidates keep the box's default."""
    from assist.intent.geometry import build_targets

    wide = cand(3.0, 0.0, 0.0, "d", edge_span_m=(-1.2, 0.2))         # the top reaches 1.2 m to the right
    plain = cand(3.0, 5.0, 0.0, "e")
    t, p = build_targets([wide, plain], 0.381, 0.3, math.radians(20))
    assert (t.edge_lo_m, t.edge_hi_m) == (-1.2, 0.381)
    assert (p.edge_lo_m, p.edge_hi_m) == (-0.381, 0.381)
    # Behind the edge, off to the wide side: the way round that end now goes past the top's reach.
    behind = Pose2D(4.0, -0.6, math.pi)
    short = dataclasses.replace(t, edge_lo_m=-0.381)
    assert approach_cost(behind, t) > approach_cost(behind, short) + 0.5


@pytest.mark.parametrize("bad, match", [
    (dict(pose=(0, 0, 0)), "pose"), (dict(command=(1.0, 0.0)), "command"), (dict(dt_s=0.0), "dt_s"),
    (dict(dt_s=math.nan), "dt_s"), (dict(candidates=[object()]), "candidate 0"),
])
def test_bad_update_inputs_raise_input_errors(bad, match):
    kw = dict(pose=ORIGIN, command=JoystickSample(0.0, 0.5, 0.0), dt_s=DT) | bad
    with pytest.raises(InputError, match=match):
        initial_belief(CANDS).update(**kw)


def test_candidates_need_pose_fields():
    @dataclass
    class Half:
        location: tuple
        staging_pose: tuple
        structure_id: str

    with pytest.raises(InputError, match="Pose2D"):
        initial_belief([Half((0, 0, 0), (0, 0, 0), "x")])


def test_same_inputs_same_belief():
    spec = SteeringUserSpec(target=TargetSpec(index=1), noise_std=0.2, tremor_amplitude=0.1)
    a = closed_loop(SteeringUser(spec), CANDS, 6.0, seed=5)[-1][3]
    b = closed_loop(SteeringUser(spec), CANDS, 6.0, seed=5)[-1][3]
    assert np.array_equal(a.posterior, b.posterior) and a.committed == b.committed


def test_belief_is_immutable_and_update_returns_a_new_one():
    b0 = initial_belief(CANDS)
    b1 = b0.update(ORIGIN, JoystickSample(0.0, 0.0, 1.0), DT)
    assert isinstance(b1, Belief) and b1 is not b0
    assert np.allclose(b0.posterior, 1 / 3) and b1.t_s == pytest.approx(DT)
    with pytest.raises(dataclasses.FrozenInstanceError):
        b0.t_s = 3.0


def test_structure_prior_option():
    b = initial_belief(CANDS, IntentConfig(prior="structures"))
    assert b.structure_posterior == pytest.approx({"desk": 0.5, "table": 0.5})
    assert b.posterior == pytest.approx([0.25, 0.25, 0.5])


@pytest.mark.parametrize("data, field", [
    ({"commit_margin": 0.5, "switch_margin": 0.4}, "switch_margin"),
    ({"release_margin": 0.3, "commit_margin": 0.25}, "release_margin"),
    ({"beta_per_m": 0}, "beta_per_m"),
    ({"prior": "chairs"}, "prior"),
])
def test_bad_intent_config_names_the_field(data, field):
    with pytest.raises(ConfigError) as e:
        from_dict(IntentConfig, data)
    assert e.value.field == field


def test_shipped_config_matches_the_code_defaults():
    # The tests build beliefs with the defaults; they must be what config/intent.yaml ships.
    from assist.intent.config import IntentStageConfig
    assert load_intent_config() == IntentStageConfig()


def test_carry_over_follows_a_row_of_places_sliding_along_its_edge():
    # Perception spreads its boxes over the part of a long edge it sees: two places 0.99 m apart
    # both slide 0.45-0.51 m between frames. With the gate along the edge a box width, each keeps
    # its probability and the commitment stays (with the plain 0.30 m gate neither would match).
    row = [cand(-0.12, -0.38, math.pi / 2, "bench"), cand(0.64, -0.38, math.pi / 2, "bench")]
    b = initial_belief(row, IntentConfig(match_along_edge_m=0.762))
    b = dataclasses.replace(b, log_p_location=np.log(np.array([0.84, 0.16])), committed=1)
    slid = [cand(-0.63, -0.38, math.pi / 2, "bench"), cand(0.19, -0.38, math.pi / 2, "bench")]
    c = b.with_candidates(slid)
    assert c.posterior == pytest.approx([0.84, 0.16])
    assert c.committed == 1
    plain = initial_belief(row, IntentConfig(match_along_edge_m=0.30))
    plain = dataclasses.replace(plain, log_p_location=np.log(np.array([0.84, 0.16])), committed=1)
    lost = plain.with_candidates(slid)
    assert lost.posterior == pytest.approx([0.5, 0.5]) and lost.committed is None
    # Across the edge the gate stays the 0.30 m one: a place 0.45 m deeper is another place.
    deeper = [cand(-0.12, 0.07, math.pi / 2, "bench"), cand(0.64, -0.38, math.pi / 2, "bench")]
    d = b.with_candidates(deeper)
    assert d.posterior == pytest.approx([0.5 / 0.66, 0.16 / 0.66])      # the prior's share, renormalised
    assert d.committed == 1


def test_match_targets_slides_along_an_edge_up_to_its_gate():
    o = [Target(Pose2D(0, 0, math.pi / 2), Pose2D(0, -1, math.pi / 2), "a")]
    along = [Target(Pose2D(0.7, 0.02, math.pi / 2), Pose2D(0.7, -1, math.pi / 2), "a")]
    assert match_targets(o, along, 0.3, math.radians(20)) == [None]            # plain gate: too far
    assert match_targets(o, along, 0.3, math.radians(20), 0.762) == [0]        # along the edge: the same place
    too_far = [Target(Pose2D(0.8, 0.0, math.pi / 2), Pose2D(0.8, -1, math.pi / 2), "a")]
    across = [Target(Pose2D(0.0, 0.35, math.pi / 2), Pose2D(0.0, -0.65, math.pi / 2), "a")]
    assert match_targets(o, too_far, 0.3, math.radians(20), 0.762) == [None]
    assert match_targets(o, across, 0.3, math.radians(20), 0.762) == [None]
