"""`dockassist episode --user`: a scripted user drives with shared control in the real PyBullet
loop; the summary, the JSON document and the belief picture; bad users and option mixes refused."""

from __future__ import annotations

import contextlib
import io
import json

import numpy as np
import pytest
from PIL import Image

from assist.cli import main
from assist.commands.episode import aim_user
from assist.users.specs import SteeringUserSpec, load_user
from common.errors import InputError
from sim.oracle import ground_truth
from sim.scene import load_scene

SCENE = "table_4_chairs"


def run_cli(capsys, *argv):
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.fixture(scope="module")
def steady_run(tmp_path_factory):
    png = tmp_path_factory.mktemp("episode_user") / "belief.png"
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(["episode", "--scene", SCENE, "--view", "0", "--user", "steer_steady", "--seed", "1",
                     "--json", "--png", str(png)])
    return code, json.loads(out.getvalue()), err.getvalue(), png


def test_user_episode_json_is_the_shared_result(steady_run):
    code, doc, err, png = steady_run
    assert doc["scene"] == SCENE and doc["user"] == "steer_steady" and doc["start"] == "view 0" and doc["seed"] == 1
    assert doc["assisted"] is True and code == (0 if doc["success"] else 1)
    # A steady user on the default scene: the belief commits to the seat they head for.
    assert doc["intended_seat"] is not None and doc["inferred_correct"] is True
    assert doc["time_to_correct_commit_s"] is not None and doc["time_to_correct_commit_s"] > 0
    assert doc["input_effort"] > 0 and 0 < doc["input_time_s"] <= doc["duration_s"]
    trace = doc["belief_trace"]
    assert trace and all(abs(sum(r["posterior"].values()) - 1.0) < 2e-3 for r in trace)
    assert [r["t_s"] for r in trace] == sorted(r["t_s"] for r in trace)
    assert doc["files"] == [str(png)] and f"wrote {png}" in err


def test_user_episode_png_is_a_drawn_figure(steady_run):
    im = Image.open(steady_run[3])
    assert im.format == "PNG" and im.size == (1300, 624)  # 10 x 4.8 in at 130 dpi
    assert np.asarray(im.convert("L")).std() > 10


def test_unassisted_summary_names_the_user_and_the_intent(capsys):
    code, out, err = run_cli(capsys, "episode", "--scene", SCENE, "--view", "0", "--user", "steer_steady", "--seed", "1",
                             "--unassisted", "--quiet")
    lines = out.splitlines()
    assert lines[0] == f"{SCENE}, view 0, user steer_steady, unassisted, seed 1"
    keys = [line.split()[0] for line in lines[1:]]
    assert keys[:5] == ["outcome", "seats", "intent", "input", "final"] and {"collisions", "time"} <= set(keys)
    assert any(line.strip().startswith("seats        intended table.") for line in lines)
    assert code == (0 if "(success)" in lines[1] else 1)


def test_to_aims_a_steering_user_at_the_seat():
    truth = ground_truth(load_scene(SCENE))
    seat = truth.seats[1]
    spec = aim_user(load_user("steer_steady"), seat)
    assert isinstance(spec, SteeringUserSpec) and spec.target.near_xy_m == (seat.location.x_m, seat.location.y_m)
    with pytest.raises(InputError, match="kind: steer"):
        aim_user(load_user("idle"), seat)


@pytest.mark.parametrize("args, message", [
    (["--user", "nobody"], "nobody: no such user; give a path to a YAML file or one of: change_mind"),
    (["--user", "steer_steady", "--perception", "oracle"], "--perception oracle cannot go with --user"),
    (["--user", "steer_steady", "--gif", "e.gif"], "--gif cannot go with --user"),
    (["--user", "steer_steady", "--png", "e.jpg"], "name it *.png"),
    (["--user", "idle", "--to", "0"], "--to needs a `kind: steer` user"),
    (["--user", "steer_steady", "--to", "9"], "indices 0..1"),
    (["--unassisted"], "--unassisted needs --user"),
])
def test_bad_user_options_are_one_line_and_exit_2(capsys, args, message):
    code, out, err = run_cli(capsys, "episode", "--scene", SCENE, *args)
    lines = err.strip().splitlines()
    assert code == 2 and out == "" and len(lines) == 1
    assert lines[0].startswith("dockassist episode: error:") and message in lines[0]


def test_bad_user_file_names_the_file_and_the_field(capsys, tmp_path):
    f = tmp_path / "user.yaml"
    f.write_text("kind: steer\nnoise_sdt: 0.1\n")
    code, out, err = run_cli(capsys, "episode", "--scene", SCENE, "--user", str(f))
    assert code == 2 and out == "" and len(err.strip().splitlines()) == 1
    assert f"{f}: noise_sdt: unknown field (did you mean 'noise_std'?)" in err
    f.write_text("kind: [steer\n")
    code, _, err = run_cli(capsys, "episode", "--scene", SCENE, "--user", str(f))
    assert code == 2 and "not valid YAML" in err and len(err.strip().splitlines()) == 1
