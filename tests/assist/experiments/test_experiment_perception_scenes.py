"""`dockassist experiment perception-scenes`: every shipped scene and viewpoint scored, on the
same frames as paper-table2 where the two share a view."""

from __future__ import annotations

import csv
import io
import json
from contextlib import redirect_stderr, redirect_stdout

import pytest

from assist.cli import main
from sim.scene import load_scene

SCENES = ["desk", "round_table_legs"]


def run(*argv):
    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        try:
            code = main(["experiment", *argv])
        except SystemExit as e:   # argparse's own errors (an unknown scene name) exit 2 themselves
            code = e.code
    return code, out.getvalue(), err.getvalue()


@pytest.fixture(scope="module")
def one_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("ps")
    code, stdout, stderr = run("perception-scenes", "--runs", "1", "--seed", "2", "--scenes", *SCENES,
                               "--json", "--out", str(out))
    assert code == 0, stderr
    return json.loads(stdout), stderr, out


def test_every_viewpoint_of_each_scene_is_a_row_and_the_total_adds_up(one_run):
    doc, stderr, _ = one_run
    want = [(s, v.name) for s in SCENES for v in load_scene(s).viewpoints]
    assert [(r["scene"], r["view"]) for r in doc["rows"]] == want
    assert doc["frames_total"] == len(want) == len(doc["frames"])
    t = doc["total"]
    for c in ("seats", "tp", "fp", "fn", "tn", "duplicates"):
        assert t[c] == sum(r[c] for r in doc["rows"])
    for r in doc["rows"]:
        assert r["tp"] + r["fn"] == r["seats"] - r["unobserved_seats"]
    assert t["recall"] == pytest.approx(t["tp"] / (t["tp"] + t["fn"]))
    assert sum(doc["fn_reasons"].values()) == t["fn"] and sum(doc["fp_reasons"].values()) == t["fp"]
    assert "total" in stderr and "precision" in stderr   # with --json the table goes to stderr


def test_counts_are_those_of_paper_table2_on_the_views_they_share(one_run):
    """Run k of both experiments is the frame of `perceive --scene NAME --view V --seed S+k`."""
    doc, _, _ = one_run
    code, stdout, stderr = run("paper-table2", "--runs", "1", "--seed", "2", "--scenes", "desk",
                               "--method", "vertical_histogram", "--json")
    assert code == 0, stderr
    table2 = {r["view"]: r for r in json.loads(stdout)["results"]["vertical_histogram"]["rows"]}
    mine = {r["view"]: r for r in doc["rows"] if r["scene"] == "desk"}
    assert set(mine) == set(table2)
    for v, r in mine.items():
        assert {c: r[c] for c in ("tp", "fp", "fn", "tn", "duplicates")} == \
            {c: table2[v][c] for c in ("tp", "fp", "fn", "tn", "duplicates")}, v


def test_csv_holds_every_frame(one_run):
    doc, _, out = one_run
    with open(out / "frames.csv") as f:
        rows = list(csv.DictReader(f))
    assert [(r["scene"], r["view"], r["run"]) for r in rows] == [(f["scene"], f["view"], "0") for f in doc["frames"]]
    assert all(int(r["seed"]) == 2 for r in rows)


@pytest.mark.parametrize("argv, words", [
    (["--runs", "0"], "--runs 0: must be a whole number from 1 to 1000"),
    (["--scenes", "no_such_scene"], "invalid choice"),
    (["--config", "/nonexistent/perception.yaml", "--scenes", "desk", "--runs", "1"], "perception.yaml"),
])
def test_bad_arguments_exit_2_with_one_line(argv, words):
    code, out, err = run("perception-scenes", *argv)
    lines = [ln for ln in err.splitlines() if ln and not ln.startswith("pybullet build time")]
    assert code == 2 and out == "" and words in err
    assert "Traceback" not in err and any(words in ln for ln in lines[-3:])   # argparse: its usage, then the error
