"""`dockassist perceive --cloud`: JSON, picture, and one-line errors with exit status 2."""

from __future__ import annotations

import json

import numpy as np
import open3d as o3d
import pytest

from assist.cli import main
from perception import synthetic as S
from tests.perception.conftest import frame, real_cloud


@pytest.fixture(scope="module")
def table_pcd(tmp_path_factory):
    """An unorganised .ply of a table seen from 1.3 m (no pose in the file)."""
    pts, T, _ = frame(S.rect_table(2.0, 0.0, 1.4, 0.8), size=(320, 240))
    flat = pts.reshape(-1, 3)
    p = tmp_path_factory.mktemp("clouds") / "table.ply"
    o3d.io.write_point_cloud(str(p), o3d.geometry.PointCloud(o3d.utility.Vector3dVector(flat[np.isfinite(flat).all(axis=1)])))
    return p


def test_json_and_png(table_pcd, tmp_path, capsys):
    png = tmp_path / "out.png"
    assert main(["perceive", "--cloud", str(table_pcd), "--json", "--png", str(png), "--seed", "3"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["frame"]["source"] == "floor" and len(doc["structures"]) == 1
    assert doc["structures"][0]["height_m"] == pytest.approx(0.74, abs=0.01)
    assert doc["locations"] and all(loc["status"] in ("free", "unobserved") for loc in doc["locations"])
    assert png.stat().st_size > 10_000 and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_text_report_of_a_real_cloud(capsys):
    assert main(["perceive", "--cloud", str(real_cloud("five_people.pcd"))]) == 0
    out = capsys.readouterr().out
    assert "refusal [no_table_surface]" in out and "time (ms)" in out


@pytest.mark.parametrize("argv, expect", [
    (["--cloud", "/nonexistent/x.pcd"], "file not found"),
    (["--cloud", "README.md"], "unsupported file type"),
    (["--cloud", "x.pcd", "--camera-height", "1.2"], "go together"),
    (["--cloud", "x.pcd", "--view", "0"], "--view goes with --scene"),
])
def test_user_errors_exit_2_with_one_line(argv, expect, capsys):
    assert main(["perceive", *argv]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and expect in err[0]


def test_scene_input_hook(capsys, monkeypatch):
    """--scene goes to assist.evaluation.perceive_scene when it exists, else a clear error."""
    import importlib.util
    code = main(["perceive", "--scene", "no_such_scene_name"])
    err = capsys.readouterr().err
    if importlib.util.find_spec("assist.evaluation.perceive_scene") is None:
        assert code == 2 and "scene input not available" in err
    else:
        assert code == 2 and err.strip()
