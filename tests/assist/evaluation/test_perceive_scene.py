"""`dockassist perceive --scene`: a shipped scene rendered, perceived and scored against the oracle,
and the scoring/diagnosis pieces on perception results built from the oracle's own seats."""

from __future__ import annotations

import json
import math

import matplotlib.image as mpimg
import numpy as np
import pytest

from assist.cli import main
from assist.evaluation.perceive_scene import frame_rngs, rescore, scene_view
from common.config import load_stage
from common.geometry import Pose2D
from common.robot import CameraConfig, WheelchairConfig
from perception.types import DockingCandidate, FrameInfo, PerceptionResult
from sim.oracle import ground_truth
from sim.scene import load_scene
from sim.world import World

VERDICTS = {"tp", "fp", "duplicate", "unobserved"}


def run_cli(capsys, *argv):
    code = main(["perceive", *argv])
    out, err = capsys.readouterr()
    return code, out, err


def error_lines(err: str) -> list[str]:
    return [ln for ln in err.splitlines() if ln and not ln.startswith("pybullet build time")]


@pytest.fixture(scope="module")
def desk_doc(tmp_path_factory):
    png = tmp_path_factory.mktemp("fig") / "desk.png"
    import io
    from contextlib import redirect_stderr, redirect_stdout
    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        code = main(["perceive", "--scene", "desk", "--view", "45", "--seed", "4", "--json", "--png", str(png)])
    assert code == 0, err.getvalue()
    return json.loads(out.getvalue()), png


def test_json_has_the_result_the_score_and_the_oracle_seats(desk_doc):
    doc, _ = desk_doc
    assert doc["scene"] == "desk" and doc["view"]["name"] == "45" and doc["seed"] == 4 and doc["noise"] is True
    assert doc["frame"]["source"] == "world" and doc["structures"] and doc["locations"]
    # The desk has one free place at the front, between its side panel and its drawer pedestal
    # (config/scenes/desk.yaml), and the camera at 45 degrees sees its box.
    assert [s["id"] for s in doc["seats"]] == ["desk.front.0"] and doc["seats"][0]["observed_fraction"] > 0.0
    s = doc["score"]
    assert s["seats"] == 1 and s["safe_locations"] == 1 and s["unobserved_seats"] == 0


def test_score_counts_agree_with_the_verdicts_and_the_seats(desk_doc):
    doc, _ = desk_doc
    s, locs = doc["score"], doc["locations"]
    verdicts = [l["verdict"] for l in locs]
    assert set(verdicts) <= VERDICTS and len(s["labels"]) == len(locs)
    assert s["tp"] == verdicts.count("tp") and s["fp"] == verdicts.count("fp")
    assert s["duplicates"] == verdicts.count("duplicate") and s["unobserved_detections"] == verdicts.count("unobserved")
    # One free interval holding one seat: the seat is either found by a true positive or missed.
    assert s["tp"] + s["fn"] == s["safe_locations"]
    found = [seat["found_by"] for seat in doc["seats"] if seat["found_by"] is not None]
    assert len(found) == s["tp"] and all(locs[i]["verdict"] == "tp" for i in found)
    assert len(doc["diagnosis"]["missed_seats"]) == s["fn"]
    assert len(doc["diagnosis"]["false_positives"]) == s["fp"]
    if s["tp"] + s["fp"]:
        assert s["precision"] == pytest.approx(s["tp"] / (s["tp"] + s["fp"]))
    assert s["recall"] == pytest.approx(s["tp"] / (s["tp"] + s["fn"]))


def test_png_is_written(desk_doc):
    _, png = desk_doc
    img = mpimg.imread(png)
    assert img.ndim == 3 and img.shape[0] > 400 and img.shape[1] > 800


def test_same_seed_same_answer_and_text_report(capsys):
    a = run_cli(capsys, "--scene", "workbench", "--view", "0", "--seed", "7", "--json")
    b = run_cli(capsys, "--scene", "workbench", "--view", "0", "--seed", "7", "--json")
    assert a[0] == b[0] == 0
    la, lb = json.loads(a[1])["locations"], json.loads(b[1])["locations"]
    assert [(l["x_m"], l["y_m"], l["yaw_rad"]) for l in la] == [(l["x_m"], l["y_m"], l["yaw_rad"]) for l in lb]
    code, out, err = run_cli(capsys, "--scene", "workbench", "--view", "0", "--seed", "7")
    assert code == 0 and "score:" in out and "safe location(s) seen" in out


@pytest.mark.parametrize("args, message", [
    (["--scene", "desk", "--camera-height", "1.2", "--camera-pitch-deg", "20"], "go with --cloud"),
    (["--scene", "desk", "--view", "nowhere"], "nowhere"),
    (["--scene", "no_such_scene"], "no_such_scene"),
    (["--scene", "desk", "--png", "figure.jpg"], "name it *.png"),
])
def test_user_errors_are_one_line_and_exit_2(capsys, args, message):
    code, out, err = run_cli(capsys, *args)
    lines = error_lines(err)
    assert code == 2 and out == "" and len(lines) == 1 and message in lines[0], err


# ---------------------------------------------------------------- scoring pieces on oracle-built results

@pytest.fixture(scope="module")
def table_view():
    scene = load_scene("table_4_chairs")
    chair, camera = load_stage(WheelchairConfig, "wheelchair"), load_stage(CameraConfig, "camera")
    pose = scene.viewpoint("0").pose
    with World(scene, chair, camera, start=pose) as world:
        view = scene_view(world, scene, "0", pose, ground_truth(scene, chair), camera)
        away = Pose2D(pose.x_m, pose.y_m, pose.yaw_rad + math.pi)
        world.teleport(away)
        behind = scene_view(world, scene, "away", away, ground_truth(scene, chair), camera)
    return view, behind


def _candidate(loc: Pose2D, status: str = "free") -> DockingCandidate:
    return DockingCandidate(0, 0, loc, loc, loc, "sequential", status, 1.0, 1.0, 1.0, 0, True, ())


def _result(cands) -> PerceptionResult:
    return PerceptionResult((), tuple(cands), (), FrameInfo("world", "test", tuple(map(tuple, np.eye(4).tolist()))))


def test_oracle_seats_as_detections_find_every_seen_seat(table_view):
    view, _ = table_view
    seats = [s for s in view.truth.seats if s.observed_fraction > 0.0]
    assert seats
    j = rescore(_result(_candidate(s.location) for s in seats), view)
    assert j.score.tp == len(seats) and j.score.fp == 0 and j.score.fn == 0
    assert set(j.matches) == {s.id for s in seats}


def test_a_missing_seat_is_a_false_negative_with_a_reason(table_view):
    from assist.evaluation.scene_diagnosis import diagnosis
    from perception.config import load_perception_config
    view, _ = table_view
    seats = [s for s in view.truth.seats if s.observed_fraction > 0.0]
    j = rescore(_result(_candidate(s.location) for s in seats[1:]), view)
    d = diagnosis(j, view, load_perception_config())
    assert j.score.fn == 1 and [m["seat"] for m in d["missed_seats"]] == [seats[0].id]
    assert d["missed_seats"][0]["reason"] == "table top not perceived"  # the result has no structures


def test_only_free_drops_locations_perception_called_unobserved(table_view):
    view, _ = table_view
    seats = [s for s in view.truth.seats if s.observed_fraction > 0.0]
    cands = [_candidate(seats[0].location, "unobserved")] + [_candidate(s.location) for s in seats[1:]]
    every, free = rescore(_result(cands), view), rescore(_result(cands), view, only_free=True)
    assert every.score.tp == len(seats) and free.score.tp == len(seats) - 1 and free.score.fn == 1


def test_edge_in_view_is_zero_when_the_camera_looks_away(table_view):
    view, behind = table_view
    front = next(s for s in view.truth.seats if s.side == "front")
    # Facing the long front edge head-on from 1.9 m, the whole edge is in the image (the scene's notes).
    assert view.edge_in_view(front) == pytest.approx(1.0)
    turned = next(s for s in behind.truth.seats if s.id == front.id)
    assert turned.observed_fraction == 0.0 and behind.edge_in_view(turned) == 0.0


def test_frame_rngs_are_repeatable_and_independent():
    a_noise, a_perc = frame_rngs(3, 1, 2)
    b_noise, b_perc = frame_rngs(3, 1, 2)
    assert a_noise.integers(1 << 30) == b_noise.integers(1 << 30) and a_perc.random() == b_perc.random()
    c_noise, _ = frame_rngs(3, 1, 2)
    d_noise, _ = frame_rngs(4, 1, 2)
    assert c_noise.random() != d_noise.random()
    n, p = frame_rngs(5)
    assert n.random() != p.random()
