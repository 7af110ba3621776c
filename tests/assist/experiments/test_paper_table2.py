"""`dockassist experiment paper-table2`: the paper's Table II as data, and a one-run reproduction
on two of its configurations (JSON, printed table, CSV and chart)."""

from __future__ import annotations

import csv
import io
import json
import math
from contextlib import redirect_stderr, redirect_stdout

import matplotlib.image as mpimg
import pytest

from assist.cli import main
from assist.experiments._table2_report import PAPER_BY_SCENE, PAPER_TABLE2, paper_summary
from assist.evaluation.perceive_scene import noise_key
from sim.scene import load_scene, shipped_scenes

SUBSET = ["desk", "round_table_3_chairs"]


def run(*argv):
    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        code = main(["experiment", "paper-table2", *argv])
    return code, out.getvalue(), err.getvalue()


def test_paper_table_is_consistent_and_gives_the_papers_precision_and_recall():
    assert len(PAPER_TABLE2) == 8
    for r in PAPER_TABLE2:
        for v in r.views:
            c = r.at(v)
            assert c["tp"] + c["fn"] == c["safe"], (r.label, v)   # every safe location found or missed
    s = paper_summary()["all"]
    assert (s["tp"], s["fp"], s["fn"]) == (305, 10, 45)
    assert round(s["precision"], 3) == 0.968 and round(s["recall"], 3) == 0.871


def test_every_configuration_is_a_shipped_scene_with_the_papers_views():
    shipped = set(shipped_scenes())
    for r in PAPER_TABLE2:
        assert r.scene in shipped
        names = {v.name for v in load_scene(r.scene).viewpoints}
        assert set(r.views) <= names, (r.scene, names)


def test_noise_differs_for_every_scene_view_and_run():
    keys = {noise_key(0, k, r.scene, v) for r in PAPER_TABLE2 for v in r.views for k in range(10)}
    assert len(keys) == 10 * sum(len(r.views) for r in PAPER_TABLE2)
    assert noise_key(5, 2, "desk", "0")[0] == 7   # seed + run index


@pytest.fixture(scope="module")
def one_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("pt2")
    code, stdout, stderr = run("--runs", "1", "--seed", "3", "--scenes", *SUBSET, "--method", "vertical_histogram",
                               "--json", "--out", str(out))
    assert code == 0, stderr
    return json.loads(stdout), stderr, out


def test_json_rows_and_summary(one_run):
    doc, _, _ = one_run
    assert doc["runs"] == 1 and doc["methods"] == ["vertical_histogram"]
    res = doc["results"]["vertical_histogram"]
    assert [(r["scene"], r["view"]) for r in res["rows"]] == [("desk", "0"), ("desk", "45"), ("desk", "-45"),
                                                               ("round_table_3_chairs", "0")]
    for r in res["rows"]:
        assert r["paper"] == PAPER_BY_SCENE[r["scene"]].at(r["view"])
        assert r["safe"] == r["seats"] - r["unobserved_seats"] and r["runs"] == 1
        assert min(r[c] for c in ("tp", "tn", "fp", "fn", "duplicates")) >= 0
    all_ = res["summary"]["all"]
    assert all_["tp"] == sum(r["tp"] for r in res["rows"]) and all_["fp"] == sum(r["fp"] for r in res["rows"])
    if all_["tp"] + all_["fp"]:
        assert all_["precision"] == pytest.approx(all_["tp"] / (all_["tp"] + all_["fp"]))
    assert set(res["summary"]) == {"all", "0", "45", "-45", "round"}
    assert sum(res["fp_reasons"].values()) == all_["fp"] and sum(res["fn_reasons"].values()) == all_["fn"]
    assert res["perceive_ms"]["median"] > 0.0
    assert doc["paper"]["summary"]["all"]["precision"] == pytest.approx(305 / 315)


def test_clear_floor_space_of_the_true_positives_is_reported_beside_the_counts(one_run):
    """Every true positive's clear floor space is judged against the oracle's ADA flag at its location:
    agree / perceived clear but blocked / perceived blocked but clear / not seen add up to the TPs."""
    doc, stderr, _ = one_run
    res = doc["results"]["vertical_histogram"]
    for g, s in res["summary"].items():
        f = s["floor"]
        assert f["agree"] + f["missed_block"] + f["extra_block"] + f["unseen"] == s["tp"], g
        assert 0 <= f["tp_floor_blocked"] <= s["tp"] and 0 <= f["tp_floor_blocked_truth"] <= s["tp"]
    for fr in doc["frames"]:
        assert fr["floor_agree"] + fr["floor_missed_block"] + fr["floor_extra_block"] + fr["floor_unseen"] == fr["tp"]
    assert "Clear floor space (ADA 30 x 48 in) in front of the true positives" in stderr


def test_printed_table_has_the_papers_layout_and_numbers(one_run):
    _, stderr, _ = one_run   # with --json the table goes to stderr
    assert "Structure & Configuration" in stderr and "False Negatives" in stderr
    desk = next(ln for ln in stderr.splitlines() if ln.startswith("Desk "))
    assert "0 / 45 / -45" in desk and "[10/10/9]" in desk and "[0/0/1]" in desk   # paper's TP and FP of "Desk"
    rt = next(ln for ln in stderr.splitlines() if ln.startswith("Circular table - 3 chairs"))
    assert "[9]" in rt and "[20]" in rt
    assert "0.968" in stderr and "0.871" in stderr


def test_csv_has_every_frame_and_the_chart_is_written(one_run):
    doc, _, out = one_run
    with open(out / "frames.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 4 == len(doc["frames"])
    assert {(r["scene"], r["view"], r["run"], r["method"]) for r in rows} == \
        {(s, v, "0", "vertical_histogram") for s, v in [("desk", "0"), ("desk", "45"), ("desk", "-45"),
                                                         ("round_table_3_chairs", "0")]}
    assert all(int(r["seed"]) == 3 for r in rows)
    img = mpimg.imread(out / "summary.png")
    assert img.ndim == 3 and img.shape[0] > 500


def test_a_run_is_reproduced_by_perceive_scene_with_seed_plus_run(one_run):
    doc, _, _ = one_run
    frame = next(f for f in doc["frames"] if f["scene"] == "desk" and f["view"] == "45" and f["run"] == 0)
    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        code = main(["perceive", "--scene", "desk", "--view", "45", "--seed", "3", "--json"])
    assert code == 0, err.getvalue()
    locs = json.loads(out.getvalue())["locations"]
    assert frame["locations"] and len(locs) == frame["detections"]
    mine = [f"{l['x_m']:.3f} {l['y_m']:.3f} {math.degrees(l['yaw_rad']):.1f} {l['verdict']}" for l in locs]
    theirs = frame["locations"].split(";")
    for a, b in zip(mine, theirs):   # the JSON rounds to 0.1 mm, so compare as numbers
        xa, ya, ha, va = a.split()
        xb, yb, hb, vb = b.split()
        assert va == vb and abs(float(xa) - float(xb)) <= 1e-3 and abs(float(ya) - float(yb)) <= 1e-3
        assert abs(float(ha) - float(hb)) <= 0.2


@pytest.mark.parametrize("args, message", [(["--runs", "0"], "--runs 0: must be a whole number from 1 to 1000")])
def test_bad_arguments_are_one_line_errors(args, message):
    code, out, err = run(*args)
    lines = [ln for ln in err.splitlines() if ln and not ln.startswith("pybullet build time")]
    assert code == 2 and out == "" and len(lines) == 1 and message in lines[0]


def test_without_json_the_table_goes_to_stdout():
    code, out, err = run("--runs", "1", "--scenes", "desk", "--method", "ransac")
    assert code == 0, err
    assert "surface method ransac" in out and any(ln.startswith("Desk ") for ln in out.splitlines())
    assert not out.lstrip().startswith("{")
