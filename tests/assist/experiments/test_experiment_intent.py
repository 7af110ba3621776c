"""`dockassist experiment intent`: the summary arithmetic on hand-made rows, the belief traces'
long format and plot series, and one small real run (2 episodes) writing CSV and PNG."""

from __future__ import annotations

import dataclasses
import contextlib
import csv
import io
import json
import math
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from PIL import Image

from assist.cli import main
from assist.draw.belief import NO_SEAT, belief_series, intended_at
from assist.experiments._intent_report import (BELIEF_COLUMNS, EPISODE_COLUMNS, pick_examples, summarise,
                                               summarise_all, summarise_change)
from assist.experiments.intent import (CHANGE_AFTER_COMMIT_S, LEVELS, belief_rows, change_follow, change_instant,
                                       episode_seed, level_user, neighbour, seen_seats)
from assist.users.specs import SteeringUserSpec, load_user
from sim.oracle import ground_truth
from sim.scene import load_scene


def row(**kw) -> dict:
    base = {"kind": "steady", "assisted": True, "outcome": "docked", "success": True, "inferred_correct": True,
            "time_to_correct_commit_s": 1.0, "wrong_commitments": 0, "collisions": 0, "input_effort": 2.0,
            "input_time_s": 4.0, "change_planned_s": None, "switched_at_s": None, "second_top_after_s": None,
            "second_commit_after_s": None, "perceived_seats": "a;b"}
    return base | kw


def test_summary_of_hand_made_rows():
    rows = [row(time_to_correct_commit_s=1.0, input_effort=1.0),
            row(time_to_correct_commit_s=3.0, wrong_commitments=2, success=False, outcome="stopped", input_effort=5.0),
            row(inferred_correct=False, time_to_correct_commit_s=None, wrong_commitments=1, collisions=3,
                success=False, outcome="timeout", input_effort=3.0),
            row(inferred_correct=None, time_to_correct_commit_s=None, input_effort=4.0, input_time_s=8.0)]
    s = summarise(rows)
    assert s["episodes"] == 4
    assert s["inferred_correct_rate"] == 0.5 and s["no_commitment"] == 1  # None counts as not inferred
    assert s["time_to_correct_commit_s"]["median"] == 2.0 and s["time_to_correct_commit_s"]["n"] == 2
    assert s["time_to_correct_commit_s"]["p90"] == pytest.approx(1.0 + 0.9 * 2.0)
    assert s["wrong_commitments_per_episode"] == 0.75
    assert s["success_rate"] == 0.5 and s["episodes_with_collision"] == 1 and s["collisions"] == 3
    assert s["input_effort"]["median"] == 3.5 and s["input_time_s"]["median"] == 4.0
    assert s["outcomes"] == {"docked": 2, "stopped": 1, "timeout": 1}
    assert summarise([]) == {"episodes": 0}


def test_change_of_mind_summary_counts_only_changes_and_the_2s_rule():
    cm = dict(kind="change_mind", change_planned_s=3.0)
    rows = [row(**cm, switched_at_s=3.0, second_top_after_s=0.5, second_commit_after_s=1.0),
            row(**cm, switched_at_s=3.1, second_top_after_s=1.5, second_commit_after_s=2.5),
            row(**cm, switched_at_s=4.0, second_top_after_s=None, second_commit_after_s=None),
            row(**cm, switched_at_s=None)]  # the user never found the second seat: counted apart
    c = summarise_change(rows, 2.0)
    assert c["episodes"] == 4 and c["changes"] == 3 and c["user_did_not_find_second_seat"] == 1
    assert c["followed_within"] == 1 and c["never_committed_to_new"] == 1
    # The one that never followed ranks as slower than any: the medians are of (x, y, never).
    assert c["change_top_after_s"] == {"median": 1.5, "max": 1.5, "n": 2, "never": 1}
    assert c["change_commit_after_s"]["median"] == 2.5 and c["change_commit_after_s"]["max"] == 2.5
    # When the middle falls on a never, there is no median.
    late = rows[:1] + [row(**cm, switched_at_s=3.0, second_top_after_s=None, second_commit_after_s=None)] * 2
    assert summarise_change(late, 2.0)["change_commit_after_s"] == {"median": None, "max": 1.0, "n": 1, "never": 2}
    both = summarise_all(rows + [row(), row(assisted=False)], ["steady", "change_mind"], 2.0)
    assert both["summary"]["steady"]["assisted"]["episodes"] == 1
    assert both["summary"]["steady"]["unassisted"]["episodes"] == 1
    assert both["summary"]["change_mind"]["assisted"]["episodes"] == 4
    assert both["change_of_mind"]["unassisted"]["changes"] == 0


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.sampled_from([True, False, None]), st.one_of(st.none(), st.floats(0.0, 30.0)),
                          st.integers(0, 5), st.booleans(), st.floats(0.0, 50.0)), min_size=1, max_size=30))
def test_summary_rates_are_fractions_and_medians_lie_within_the_data(items):
    rows = [row(inferred_correct=ic, time_to_correct_commit_s=t, wrong_commitments=w, success=ok, input_effort=e)
            for ic, t, w, ok, e in items]
    s = summarise(rows)
    assert 0.0 <= s["inferred_correct_rate"] <= 1.0 and 0.0 <= s["success_rate"] <= 1.0
    assert s["inferred_correct_rate"] * len(rows) == pytest.approx(sum(1 for x in items if x[0] is True))
    ts = [x[1] for x in items if x[1] is not None]
    t = s["time_to_correct_commit_s"]
    assert t["n"] == len(ts)
    if ts:
        assert min(ts) <= t["median"] <= t["p90"] <= max(ts)
    else:
        assert t["median"] is None and t["p90"] is None
    efforts = [x[4] for x in items]
    assert min(efforts) <= s["input_effort"]["median"] <= max(efforts)


def test_change_instant_follows_the_commitment_but_comes_before_the_rest():
    trace = [(0.0, None, "a", ()), (1.0, None, "a", ()), (2.0, "a", "a", ()), (3.0, "a", "a", ())]
    # Stopped at 7 s: still for its last second, so at rest from 6 s; committed at 2 s.
    assert change_instant(trace, "a", 7.0, "stopped") == 2.0 + CHANGE_AFTER_COMMIT_S
    assert change_instant(trace, "a", 3.5, "stopped") == 2.2        # halfway from 2 s to rest at 2.5 s
    assert change_instant(trace, "b", 7.0, "docked") == min(CHANGE_AFTER_COMMIT_S, 3.0)  # never committed to b
    assert change_instant(trace, "a", 3.0, "timeout") == 2.5        # a timeout is not a rest
    assert change_instant(trace, "a", 2.5, "stopped") == 0.8        # committed after rest: from the start


def test_seeds_labels_and_neighbours():
    assert episode_seed(0, "desk", "steady") == episode_seed(0, "desk", "steady")
    assert len({episode_seed(0, "desk", "steady"), episode_seed(1, "desk", "steady"), episode_seed(0, "desk", "high"),
                episode_seed(0, "workbench", "steady")}) == 4
    assert seen_seats(("b.front.0", "none@0.10,0.20", "a.front.1", "b.front.0")) == ["a.front.1", "b.front.0"]
    truth = ground_truth(load_scene("round_table_legs"))
    # round.round.3 sits at (0, -0.75): its neighbours at +-90 degrees are nearer than the seat across.
    assert neighbour(truth, truth.seat("round.round.3"), ["round.round.1", "round.round.0"]).id == "round.round.0"


def test_levels_grow_noisier_and_derive_from_shipped_users():
    specs = [level_user(lv) for lv in LEVELS]
    assert all(isinstance(s, SteeringUserSpec) for s in specs)
    assert [s.noise_std for s in specs] == sorted(s.noise_std for s in specs) and specs[0].noise_std < specs[-1].noise_std
    assert specs[0].noise_std == load_user("steer_steady").noise_std
    assert specs[-1].duty < 1.0 and specs[-1].tremor_amplitude > specs[1].tremor_amplitude > 0.0


def fake_result(trace, intended_trace, **kw):
    return SimpleNamespace(belief_trace=tuple(trace), intended_trace=tuple(intended_trace), **kw)


def test_change_follow_reads_the_switch_and_the_following_from_the_traces():
    trace = [(t, c, top, ()) for t, c, top in [(0.0, None, "a"), (1.0, "a", "a"), (2.0, "a", "a"), (2.1, "a", "b"),
                                                  (2.6, "b", "b"), (3.0, "b", "b")]]
    r = fake_result(trace, [(0.0, "a"), (1.95, "a"), (2.05, "b")])
    assert change_follow(r, 2.0, "b") == (2.05, 0.05, 0.55)
    assert change_follow(r, 2.0, "c") == (None, None, None)   # the user never turned to c
    assert change_follow(r, None, None) == (None, None, None)  # no planned change


def test_belief_rows_and_series_sum_locations_of_one_seat():
    trace = [(0.0, None, "a", (("a", 0.25), ("a", 0.25), ("none@1.00,2.00", 0.3), ("none@1.01,2.00", 0.2))),
             (0.1, "a", "a", (("a", 0.9), ("b", 0.1)))]
    r = fake_result(trace, [(0.0, "b"), (0.05, "a")], duration_s=0.2, change_at_s=0.05)
    rows = belief_rows(7, r)
    assert {tuple(sorted(x)) for x in rows} == {tuple(sorted(BELIEF_COLUMNS))}
    at0 = {x["seat"]: x["posterior"] for x in rows if x["t_s"] == 0.0}
    assert at0 == {"a": 0.5, "none@1.00,2.00": 0.3, "none@1.01,2.00": 0.2}
    ser = belief_series(r)
    assert ser["seats"] == ["b", "a", NO_SEAT]  # intended first, in order, then the rest
    assert ser["posterior"]["a"].tolist() == [0.5, 0.9]
    assert ser["posterior"][NO_SEAT][0] == pytest.approx(0.5) and math.isnan(ser["posterior"][NO_SEAT][1])
    assert math.isnan(ser["posterior"]["b"][0]) and ser["intended"] == ["b", "a"] and ser["committed"] == [None, "a"]
    assert intended_at(r.intended_trace, -1.0) is None


def test_examples_prefer_a_choice_of_seats_and_a_change_that_happened():
    rows = [row(perceived_seats="a"), row(perceived_seats="a;b"), row(kind="change_mind", switched_at_s=None),
            row(kind="change_mind", switched_at_s=2.0), row(kind="high", assisted=False)]
    assert pick_examples(rows, ["steady", "change_mind", "high"]) == [("steady", 1), ("change_mind", 3)]


# ----------------------------------------------------------------------------- one real run
@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    d = tmp_path_factory.mktemp("intent")
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(["experiment", "intent", "--quick", "--scenes", "round_table_legs", "--noise", "steady",
                     "--no-change-of-mind", "--seed", "3", "--out", str(d), "--json"])
    return code, json.loads(out.getvalue()), err.getvalue(), d


def _csv(path):
    with open(path, newline="") as f:
        r = csv.DictReader(f)
        return r.fieldnames, list(r)


def _text(v) -> str:
    return "" if v is None else str(v)


def test_real_run_rows_agree_with_the_json(small_run):
    code, doc, err, d = small_run
    assert code == 0 and doc["experiment"] == "intent" and doc["seed"] == 3
    eps = doc["episodes"]
    assert len(eps) == 2 and [e["assisted"] for e in eps] == [True, False]
    assert eps[0]["seed"] == eps[1]["seed"] and eps[0]["target_seat"] == eps[1]["target_seat"]
    assert eps[0]["target_seat"] in doc["setups"][0]["seen_seats"]
    cols, rows = _csv(d / "episodes.csv")
    assert cols == EPISODE_COLUMNS and len(rows) == 2
    for e, r in zip(eps, rows):
        assert set(e) == set(cols)
        assert all(r[c] == _text(e[c]) for c in cols), [(c, r[c], e[c]) for c in cols if r[c] != _text(e[c])]
    # The summary is the arithmetic of those rows.
    for e, mode in zip(eps, ("assisted", "unassisted")):
        cell = doc["summary"]["steady"][mode]
        assert cell["episodes"] == 1 and cell["success_rate"] == float(e["success"])
        assert cell["input_effort"]["median"] == e["input_effort"] and e["input_effort"] > 0
    # One progress line per episode on stderr, the table there too (stdout holds the JSON alone).
    assert sum(1 for line in err.splitlines() if line.startswith("[intent] round_table_legs")) == 2
    assert "steady      assisted" in err


def test_real_run_beliefs_are_distributions_over_time(small_run):
    _, doc, _, d = small_run
    cols, rows = _csv(d / "beliefs.csv")
    assert cols == BELIEF_COLUMNS
    by = {}
    for r in rows:
        by.setdefault((int(r["episode"]), float(r["t_s"])), []).append(float(r["posterior"]))
    assert {e for e, _ in by} == {0, 1}
    assert all(abs(sum(v) - 1.0) < 2e-3 for v in by.values())  # rounded to 4 places per seat
    for e in doc["episodes"]:
        ts = sorted(t for k, t in by if k == e["episode"])
        assert ts[0] == 0.0 and ts[-1] <= e["duration_s"] and np.all(np.diff(ts) >= 0.1 - 1e-6)


def test_real_run_pictures(small_run):
    _, doc, _, d = small_run
    assert doc["files"] == [str(d / n) for n in ("episodes.csv", "beliefs.csv", "belief_examples.png", "summary.png")]
    for name in ("belief_examples.png", "summary.png"):
        im = Image.open(d / name)
        assert im.format == "PNG" and im.size[0] >= 1000
        assert np.asarray(im.convert("L")).std() > 10  # drawn, not blank


@pytest.mark.parametrize("args, message", [
    (["--seed", "-1"], "--seed -1"),
    (["--scenes", "no_such_scene"], "no_such_scene"),
    (["--change-runs", "-2"], "--change-runs -2"),
    (["--set", "beta=4"], "no belief field 'beta'"),
    (["--set", "switch_margin=0.1"], "switch_margin"),        # below commit_margin: refused by its field
])
def test_bad_input_is_one_line_and_exit_2(capsys, args, message):
    code = main(["experiment", "intent", *args])
    err = capsys.readouterr().err
    assert code == 2 and len(err.strip().splitlines()) == 1 and message in err and "[intent]" not in err


def test_out_that_is_a_file_is_refused(capsys, tmp_path):
    f = tmp_path / "taken"
    f.write_text("x")
    code = main(["experiment", "intent", "--out", str(f)])
    err = capsys.readouterr().err
    assert code == 2 and "is a file" in err and "[intent]" not in err


def test_set_replaces_only_the_named_belief_fields():
    from assist.experiments.intent import belief_settings
    from assist.intent.config import load_intent_config
    base, got = load_intent_config(), belief_settings(["turn_toward_nats_per_s=2.5", "switch_dwell_s=0.3"])
    assert got.belief.turn_toward_nats_per_s == 2.5 and got.belief.switch_dwell_s == 0.3
    assert dataclasses.replace(got.belief, turn_toward_nats_per_s=base.belief.turn_toward_nats_per_s,
                               switch_dwell_s=base.belief.switch_dwell_s) == base.belief
    assert got.shared_control == base.shared_control and belief_settings(None) == base


def test_change_noise_gives_the_change_of_mind_user_a_levels_steering():
    from assist.experiments.intent import CHANGE_USER, change_user, level_user
    from assist.users.specs import load_user
    assert change_user(None) == load_user(CHANGE_USER)
    moderate = change_user("moderate")
    assert moderate == level_user(next(lv for lv in LEVELS if lv.name == "moderate"))
    assert moderate.noise_std == 0.15 and moderate.tremor_amplitude == 0.1


def test_no_level_and_no_change_of_mind_is_refused(capsys):
    code = main(["experiment", "intent", "--noise", "--no-change-of-mind", "--scenes", "desk"])
    err = capsys.readouterr().err
    assert code == 2 and "no episode ran" in err
