"""`dockassist experiment intent-sweep`: the random layouts keep their stated geometry, settings
are checked by field name, the metrics read traces correctly, and a small real sweep runs the same
with one worker or two."""

from __future__ import annotations

import contextlib
import io
import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from assist.cli import main
from assist.experiments import _sweep_layouts as lay
from assist.experiments._intent_setup import configs, parse_settings
from assist.experiments._sweep_task import change_metrics, straight_metrics
from assist.stack import load_stack
from common.errors import InputError
from common.geometry import Pose2D, polygons_overlap

CHAIR = load_stack().chair
BOX_M = load_stack().perception.box_width_m


def _in_table_frame(xy, t):
    return Pose2D(float(xy[0]), float(xy[1]), 0.0).relative_to(t.centre)


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_random_layouts_have_the_stated_geometry(seed):
    rng = np.random.default_rng(seed)
    layout = lay.random_layout(rng, CHAIR, BOX_M)
    assert lay.LOCATIONS[0] <= len(layout.places) <= lay.LOCATIONS[1]
    assert lay.TABLES[0] <= len(layout.tables) <= lay.TABLES[1]
    for i, a in enumerate(layout.tables):
        assert lay.TABLE_LENGTH_M[0] <= a.length_m <= lay.TABLE_LENGTH_M[1]
        for b in layout.tables[i + 1:]:
            assert not polygons_overlap(a.corners(lay.TABLE_GAP_M / 2 - 1e-6), b.corners(lay.TABLE_GAP_M / 2 - 1e-6))
    for p in layout.places:
        t = layout.tables[int(p.structure_id.removeprefix("table"))]
        q = _in_table_frame(p.location.xy, t)
        on_long = math.isclose(abs(q.y_m), t.depth_m / 2, abs_tol=1e-9) and abs(q.x_m) <= t.length_m / 2 - BOX_M / 2 + 1e-9
        on_short = math.isclose(abs(q.x_m), t.length_m / 2, abs_tol=1e-9) and abs(q.y_m) <= t.depth_m / 2 - BOX_M / 2 + 1e-9
        assert on_long or on_short                               # on an edge, a half box clear of its corners
        inward = _in_table_frame(p.location.advanced(0.05).xy, t)
        assert abs(inward.x_m) < t.length_m / 2 + 1e-9 and abs(inward.y_m) < t.depth_m / 2 + 1e-9  # heads under the table
        s = _in_table_frame(p.staging_pose.xy, t)
        assert abs(s.x_m) > t.length_m / 2 or abs(s.y_m) > t.depth_m / 2                           # stages outside it
    # Places on one side are a box width apart (one per disjoint box placement).
    for a in layout.places:
        for b in layout.places:
            if a is not b and a.structure_id == b.structure_id and abs(a.location.yaw_rad - b.location.yaw_rad) < 1e-9:
                assert np.hypot(*(a.location.xy - b.location.xy)) >= BOX_M - 1e-9


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_random_starts_are_on_the_approach_side_and_clear_of_the_tables(seed):
    rng = np.random.default_rng(seed)
    layout = lay.random_layout(rng, CHAIR, BOX_M)
    target = layout.places[int(rng.integers(len(layout.places)))]
    start = lay.random_start(rng, layout, target)
    if start is None:
        return
    d = float(np.hypot(*(start.xy - target.location.xy)))
    assert lay.START_DISTANCE_M[0] - 1e-9 <= d <= lay.START_DISTANCE_M[1] + 1e-9
    rel = start.relative_to(target.location)
    assert rel.x_m < 0 and abs(math.atan2(rel.y_m, -rel.x_m)) <= math.radians(lay.START_BEARING_DEG) + 1e-9
    for t in layout.tables:
        q = _in_table_frame(start.xy, t)
        assert abs(q.x_m) > t.length_m / 2 + lay.START_CLEAR_M or abs(q.y_m) > t.depth_m / 2 + lay.START_CLEAR_M


def test_same_seed_same_layout():
    a = lay.random_layout(np.random.default_rng(7), CHAIR, BOX_M)
    b = lay.random_layout(np.random.default_rng(7), CHAIR, BOX_M)
    assert a == b


def test_settings_are_checked_by_field_name_and_value():
    assert parse_settings(["switch_dwell_s=0.3"], grid=False) == [("switch_dwell_s", [0.3])]
    assert parse_settings(["max_log_odds=3,4"], grid=True) == [("max_log_odds", [3.0, 4.0])]
    assert configs([], parse_settings(["max_log_odds=3,4", "switch_margin=0.3,0.4"], grid=True)) == [
        {"max_log_odds": 3.0, "switch_margin": 0.3}, {"max_log_odds": 3.0, "switch_margin": 0.4},
        {"max_log_odds": 4.0, "switch_margin": 0.3}, {"max_log_odds": 4.0, "switch_margin": 0.4}]
    with pytest.raises(InputError, match="no belief field 'switch_dwel'"):
        parse_settings(["switch_dwel=0.3"], grid=False)
    with pytest.raises(InputError, match="FIELD=VALUE"):
        parse_settings(["switch_dwell_s"], grid=False)
    with pytest.raises(InputError, match="switch_margin"):
        configs(parse_settings(["switch_margin=2"], grid=False), [])      # beyond its limit of 1
    with pytest.raises(InputError, match="prior"):
        configs(parse_settings(["prior=nobody"], grid=False), [])


def test_metrics_read_the_trace():
    # (t, top, committed, input): input from 0.5 s, top 0 from 1 s, committed 0 at 2 s, user stops at 5 s.
    trace = [(round(k * 0.1, 1), 0 if k >= 10 else 1, 0 if k >= 20 else None, k >= 5) for k in range(51)]
    m = straight_metrics(trace, 0)
    assert m["arrived"] and m["top_at_arrival"] and m["committed_at_arrival"] and not m["wrong_commitment"]
    assert m["correct_commit_s"] == pytest.approx(1.5) and m["commitments"] == 1
    wrong = [(t, top, 1 if 1.0 <= t < 2.0 else c, i) for t, top, c, i in trace]
    assert straight_metrics(wrong, 0)["wrong_commitment"] and straight_metrics(wrong, 0)["commitments"] == 2
    c = change_metrics(trace, 0, at_s=0.3)
    assert c["top_after_s"] == pytest.approx(0.7) and c["commit_after_s"] == pytest.approx(1.7) and c["kept"]
    assert change_metrics(trace, 2, at_s=0.3) == {"change_at_s": 0.3, "top_after_s": None, "commit_after_s": None,
                                                  "kept": False, "committed_at_arrival": False}


def _sweep(*extra):
    out = io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(io.StringIO()):
        code = main(["experiment", "intent-sweep", "--layouts", "3", "--json", *extra])
    return code, json.loads(out.getvalue())


def test_a_small_sweep_runs_and_does_not_depend_on_the_workers():
    code, one = _sweep("--jobs", "1", "--grid", "switch_dwell_s=0.2,0.5")
    assert code == 0 and len(one["cells"]) == 2
    _, two = _sweep("--jobs", "2", "--grid", "switch_dwell_s=0.2,0.5")
    assert one["episodes"] == two["episodes"]
    for cell in one["cells"]:
        s = cell["summary"]
        assert s["episodes"] == 3 and 0.0 <= s["top_at_arrival"] <= 1.0
    # The layouts are the same in every setting: only the belief's settings differ.
    a, b = ([(r["layout"], r["locations"]) for r in one["episodes"] if r["config"] == c] for c in
            ({"switch_dwell_s": 0.2}, {"switch_dwell_s": 0.5}))
    assert a == b


def test_bad_arguments_exit_2_with_a_message():
    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        assert main(["experiment", "intent-sweep", "--layouts", "0"]) == 2
        assert main(["experiment", "intent-sweep", "--grid", "bogus=1,2"]) == 2
    assert "--layouts 0" in err.getvalue() and "bogus" in err.getvalue()
