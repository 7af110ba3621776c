"""`dockassist episode` and `dockassist demo` end to end: real PyBullet, real planning, real pictures."""

from __future__ import annotations

import contextlib
import io
import json
import math

import numpy as np
import pytest
from PIL import Image

from assist.cli import main
from assist.draw.episode_gif import HOLD_LAST_S

SCENE = "table_4_chairs"


def run_cli(capsys, *argv):
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


def gif_frames(path):
    im = Image.open(path)
    assert im.format == "GIF"
    frames, durations = [], []
    for k in range(im.n_frames):
        im.seek(k)
        durations.append(im.info["duration"])
        frames.append(np.asarray(im.convert("RGB")))
    return im.size, frames, durations, im.info.get("loop")


@pytest.fixture(scope="module")
def oracle_run(tmp_path_factory):
    """One oracle-perception episode with both pictures and the JSON document (captured by hand:
    capsys is per test)."""
    d = tmp_path_factory.mktemp("episode")
    png, gif = d / "ep.png", d / "sub" / "ep.gif"  # the GIF's folder does not exist yet
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(["episode", "--scene", SCENE, "--view", "0", "--perception", "oracle", "--seed", "2",
                     "--json", "--png", str(png), "--gif", str(gif)])
    return code, json.loads(out.getvalue()), err.getvalue(), png, gif


def test_oracle_episode_docks_and_reports_one_json_document(oracle_run):
    code, doc, err, png, gif = oracle_run
    # With the exact geometry the default scene must dock; anything else is a regression of the loop.
    assert doc["outcome"] == "docked" and doc["success"] is True and code == 0
    assert doc["scene"] == SCENE and doc["perception"] == "oracle" and doc["seed"] == 2 and doc["start"] == "view 0"
    assert doc["seat"] == doc["chosen"]  # oracle candidates are the seats themselves
    assert abs(doc["lateral_error_m"]) <= 0.03 and abs(doc["heading_error_deg"]) <= 2.0
    assert doc["collisions"] == [] and doc["path_length_m"] > 0.5 and doc["duration_s"] > 1.0
    assert {c["key"] for c in doc["candidates_world"]} >= {doc["chosen"]}
    assert doc["files"] == [str(png), str(gif)]
    states = [e[1] for e in doc["log"]]
    assert states[0] == "perceive" and states[-1] == "docked"
    # Progress lines go to stderr, one per state, and the JSON alone to stdout.
    assert sum(1 for line in err.splitlines() if line.startswith("[episode]")) == len(states)


def test_episode_png_is_the_figure_at_its_size(oracle_run):
    png = oracle_run[3]
    im = Image.open(png)
    assert im.format == "PNG" and im.size == (1950, 1050)  # 13 x 7 in at 150 dpi
    a = np.asarray(im.convert("RGB"))
    assert a.std() > 20  # not a blank canvas


def test_episode_gif_has_one_frame_per_tenth_second_and_the_chair_moves(oracle_run):
    _, doc, _, _, gif = oracle_run
    size, frames, durations, loop = gif_frames(gif)
    expect = min(150, math.floor(doc["duration_s"] * 10 + 1e-9) + 1)
    assert len(frames) == expect and loop == 0
    assert durations[-1] == HOLD_LAST_S * 1000 and set(durations[:-1]) == {100}
    assert size[0] == 720 and all(f.shape[:2] == (size[1], size[0]) for f in frames)
    changed = [np.any(frames[k] != frames[k - 1]) for k in range(1, len(frames))]
    assert sum(changed) > 0.8 * len(changed)  # the picture changes nearly every frame while driving


def test_human_summary_and_quiet(capsys):
    code, out, err = run_cli(capsys, "episode", "--scene", SCENE, "--view", "0", "--perception", "oracle", "--quiet")
    assert code == 0
    assert "[episode]" not in err
    lines = out.splitlines()
    assert lines[0].startswith(f"{SCENE}, view 0, oracle perception")
    assert any(line.split()[:2] == ["outcome", "docked"] for line in lines)
    assert any(line.split()[:2] == ["collisions", "none"] for line in lines)
    assert any(line.strip().startswith("final error  lateral") for line in lines)


def test_perceived_episode_to_a_chosen_seat(capsys):
    scene_doc = run_cli(capsys, "scene", SCENE, "--json")[1]
    seats = [s["id"] for st in json.loads(scene_doc)["ground_truth"]["structures"] for s in st["seats"]]
    code, out, err = run_cli(capsys, "episode", "--scene", SCENE, "--view", "0", "--to", "0", "--json", "--quiet")
    doc = json.loads(out)
    assert doc["perception"] == "perceived" and doc["target_seat"] == seats[0]
    assert code == (0 if doc["success"] else 1)
    assert doc["outcome"] in ("docked", "no_location", "planning_failed", "blocked", "timeout", "misaligned")
    if doc["chosen"] is not None:  # whatever it picked lies near the requested seat
        assert doc["seat"] == seats[0]
    assert doc["perception_ms_median"] is not None and doc["perception_ms_median"] > 0


@pytest.mark.parametrize("args, message", [
    (["--view", "nowhere"], "no viewpoint named 'nowhere'"),
    (["--to", "99"], "indices 0..1"),
    (["--to", "-1"], "expected a seat index"),
    (["--to", "front"], "expected a seat index"),
    (["--png", "ep.jpg"], "name it *.png"),
    (["--gif", "ep.png"], "name it *.gif"),
    (["--seed", "-3"], "--seed -3"),
])
def test_bad_input_is_one_line_and_exit_2(capsys, tmp_path, args, message):
    code, out, err = run_cli(capsys, "episode", "--scene", SCENE, "--perception", "oracle", *args)
    assert code == 2 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("dockassist episode: error:") and message in lines[0]
    assert "[episode]" not in err  # refused before the episode started


def test_unknown_scene_is_one_line_and_exit_2(capsys):
    code, _, err = run_cli(capsys, "episode", "--scene", "no_such_scene", "--perception", "oracle")
    assert code == 2 and len(err.strip().splitlines()) == 1 and "no_such_scene" in err


def test_demo_writes_both_pictures_and_says_where(capsys, tmp_path):
    out_dir = tmp_path / "demo_out"
    code, out, err = run_cli(capsys, "demo", "--out", str(out_dir), "--seed", "0")
    docked = any(line.split()[:3] == ["outcome", "docked", "(success)"] for line in out.splitlines())
    assert code == (0 if docked else 1)
    assert str(out_dir / "demo.png") in out and str(out_dir / "demo.gif") in out
    assert Image.open(out_dir / "demo.png").format == "PNG"
    assert Image.open(out_dir / "demo.gif").n_frames > 10
    assert "[episode]" in err  # the demo shows its progress


def test_demo_refuses_an_output_that_is_a_file(capsys, tmp_path):
    f = tmp_path / "taken"
    f.write_text("x")
    code, out, err = run_cli(capsys, "demo", "--out", str(f))
    assert code == 2 and "is a file" in err and len(err.strip().splitlines()) == 1
