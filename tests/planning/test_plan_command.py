"""`dockassist plan` end to end on a scene file written here (known geometry)."""

import json
import math

import pytest
import yaml

from assist.cli import main

SCENE = {
    "name": "plan_cli_test",
    "tables": [{"id": "table", "x_m": 0.0, "y_m": 0.0, "length_m": 1.2, "width_m": 0.8, "height_m": 0.74}],
    "chairs": [{"id": "c1", "x_m": 0.3, "y_m": 0.75, "yaw_deg": -90.0}],
    "wheelchair_start": {"x_m": 0.0, "y_m": -2.5, "yaw_deg": 90.0},
    "viewpoints": [{"name": "side", "x_m": 2.5, "y_m": -1.5, "yaw_deg": 150.0}],
}
# The middle of the front edge (y = -0.4), facing +y; dock = edge point moved back by front_m - insertion.
DOCK = "0.0,-0.57,90"


@pytest.fixture()
def scene_file(tmp_path):
    p = tmp_path / "plan_cli_test.yaml"
    p.write_text(yaml.safe_dump(SCENE))
    return str(p)


def test_json_summary_and_png(scene_file, tmp_path, capsys):
    png = tmp_path / "plan.png"
    assert main(["plan", "--scene", scene_file, "--to", DOCK, "--json", "--png", str(png)]) == 0
    doc = json.loads(capsys.readouterr().out)
    for key in ("length_m", "reverse_length_m", "cusps", "duration_s", "planner", "time_ms", "waypoints"):
        assert key in doc
    assert doc["dock"]["y_m"] == pytest.approx(-0.57) and doc["dock"]["yaw_rad"] == pytest.approx(math.pi / 2)
    assert doc["staging"]["y_m"] == pytest.approx(-0.57 - 0.8)
    assert doc["waypoints"][0]["y_m"] == pytest.approx(-2.5) and doc["waypoints"][-1]["y_m"] == pytest.approx(-0.57)
    assert doc["time_ms"]["plan_total"] > 0
    assert png.stat().st_size > 20_000 and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_oracle_seat_index_and_viewpoint_start(scene_file, capsys):
    assert main(["plan", "--scene", scene_file, "--to", "0", "--view", "side", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["seat"] and doc["waypoints"][0]["x_m"] == pytest.approx(2.5)


@pytest.mark.parametrize("args, message", [
    (["--to", "1,2"], "expected x,y,yaw"),
    (["--to", "99"], "has 2 seat(s) (indices 0..1)"),
    (["--to", "-1"], "expected a seat index"),
    (["--to", DOCK, "--from", "0,0,0", "--view", "side"], "not both"),
    (["--to", DOCK, "--view", "nowhere"], "no viewpoint"),
    (["--to", "0.0,0.0,90"], "in collision"),                     # dock pose in the middle of the table
    (["--to", DOCK, "--from", "0.3,0.75,0"], "start pose"),      # start on the chair
])
def test_user_errors_are_one_line_and_exit_2(scene_file, capsys, args, message):
    assert main(["plan", "--scene", scene_file] + args) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
