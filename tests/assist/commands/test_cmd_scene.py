"""`dockassist scene`: the figure, the JSON ground truth, and one-line errors with exit status 2."""

from __future__ import annotations

import json
import subprocess
import sys

import matplotlib.image as mpimg
import numpy as np
import pytest

from assist.cli import main
from common.config import PROJECT_ROOT
from sim.scene import shipped_scenes


def run_cli(capsys, *argv):
    code = main(["scene", *argv])
    out, err = capsys.readouterr()
    return code, out, err


def error_lines(err: str) -> list[str]:
    return [ln for ln in err.splitlines() if ln and not ln.startswith("pybullet build time")]


def test_figure_and_json_of_a_paper_scene(capsys, tmp_path):
    png = tmp_path / "figs" / "wb.png"
    code, out, err = run_cli(capsys, "workbench_1_object_1_chair", "--view", "45", "--png", str(png), "--json",
                             "--seed", "3")
    assert code == 0, err
    doc = json.loads(out)
    assert doc["scene"] == "workbench_1_object_1_chair" and doc["view"]["name"] == "45"
    assert doc["view"]["pose"]["yaw_deg"] == pytest.approx(135.0)
    assert doc["counts"]["seats"] == 1 == len(doc["ground_truth"]["structures"][0]["seats"])
    seat = doc["ground_truth"]["structures"][0]["seats"][0]
    assert 0.0 < seat["observed_fraction"] <= 1.0
    front = doc["ground_truth"]["structures"][0]["edges"][0]
    assert front["side"] == "front" and any("chair:seat" in b["blockers"] for b in front["blocked"])
    assert np.array(doc["T_world_camera"]).shape == (4, 4)
    img = mpimg.imread(png)
    assert img.ndim == 3 and img.shape[0] > 600 and img.shape[1] > 1500
    # A real picture: many colours, not a blank canvas.
    assert len(np.unique((img[..., :3] * 255).astype(np.uint8).reshape(-1, 3), axis=0)) > 200


def test_round_scene_json_without_figure(capsys):
    code, out, _ = run_cli(capsys, "round_table_3_chairs", "--json")
    assert code == 0
    st = json.loads(out)["ground_truth"]["structures"][0]
    assert st["shape"] == "circular" and st["edges"] == [] and len(st["boundary"]["free"]) == 2
    assert json.loads(out)["png"] is None


def test_a_table_out_of_view_has_unobserved_seats(capsys):
    # From viewpoint "table" the round table's front seat lies 55 deg off the heading, outside the 57 deg field.
    code, out, _ = run_cli(capsys, "two_tables", "--view", "table", "--no-noise", "--json")
    assert code == 0
    doc = json.loads(out)
    seats = {s["id"]: s for st in doc["ground_truth"]["structures"] for s in st["seats"]}
    assert seats["round.round.0"]["observed_fraction"] == 0.0 and seats["table.front.0"]["observed_fraction"] > 0.5
    assert doc["counts"]["unobserved_seats"] == sum(s["observed_fraction"] == 0.0 for s in seats.values()) >= 1


def test_text_summary_lists_the_seats(capsys, tmp_path):
    code, out, err = run_cli(capsys, "desk", "--png", str(tmp_path / "d.png"))
    assert code == 0 and (tmp_path / "d.png").stat().st_size > 10_000
    assert out.splitlines()[0] == "desk (view 0): 1 seat" and "desk.front.0" in out
    assert "wrote" in err


def test_list_names_every_shipped_scene(capsys):
    code, out, _ = run_cli(capsys, "--list")
    assert code == 0
    assert [ln.split()[0] for ln in out.splitlines()] == shipped_scenes()


@pytest.mark.parametrize("argv, pattern", [
    (["desk", "--view", "90", "--json"], "config/scenes/desk.yaml: viewpoints: no viewpoint named '90'"),
    (["no_such_scene", "--json"], "no_such_scene: no such scene"),
    (["desk"], "nothing to do: give --png FILE"),
    (["desk", "--png", "desk.jpg"], "name it *.png"),
    ([], "give a scene name or path"),
])
def test_user_errors_are_one_line_with_status_2(capsys, argv, pattern):
    code, out, err = run_cli(capsys, *argv)
    lines = error_lines(err)
    assert code == 2 and out == ""
    assert len(lines) == 1 and lines[0].startswith("dockassist scene: error: ") and pattern in lines[0], err


def test_bad_scene_file_names_file_and_field(capsys, tmp_path):
    p = tmp_path / "bad.yaml"
    p.write_text("name: bad\ntables:\n  - {id: t, x_m: 0, y_m: 0, length_m: -1}\n")
    code, _, err = run_cli(capsys, str(p), "--json")
    assert code == 2 and error_lines(err) == [f"dockassist scene: error: {p}: tables[0].length_m: must be > 0.3, got -1.0"]


def test_exit_status_from_a_real_process(tmp_path):
    p = tmp_path / "overlap.yaml"
    p.write_text("name: o\ntables:\n  - {id: t, x_m: 0, y_m: 0}\nchairs:\n  - {id: c, x_m: 0.55, y_m: 0}\n")
    r = subprocess.run([sys.executable, "-m", "assist", "scene", str(p), "--json"], cwd=PROJECT_ROOT,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and r.stdout == ""
    lines = error_lines(r.stderr)
    assert len(lines) == 1 and f"{p}: tables[0]: " in lines[0] and "(chairs[0])" in lines[0]
