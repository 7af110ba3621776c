"""perceive() end to end: frames, refusals on the real clouds, bad input, JSON output."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st
from hypothesis.extra.numpy import arrays

from common.errors import InputError
from perception import synthetic as S
from perception.cloud_io import read_cloud
from perception.pipeline import perceive
from tests.perception.conftest import frame, match_error, real_cloud, table_corners

TABLE = S.rect_table(2.0, 0.0, 1.2, 0.8, yaw=math.radians(20))


def test_no_pose_floor_visible_gives_true_heights(cfg):
    """Without a pose the floor is found in the cloud: heights and the table's shape come out right,
    in the frame on the floor below the camera."""
    pts, T, _ = frame(TABLE, cam=(0.0, 0.0, 1.3, 0.0, 30.0), size=(640, 480), noise=1.4e-3)
    res = perceive(pts, None, cfg, rng=np.random.default_rng(0))
    assert res.frame.source == "floor"
    assert res.frame.camera_height_m == pytest.approx(1.3, abs=0.01)
    assert res.frame.camera_pitch_deg == pytest.approx(30.0, abs=0.5)
    s, = res.structures
    assert s.height_m == pytest.approx(0.74, abs=0.01)
    # The camera stands at the origin looking along +x, so the output frame is the world frame here.
    assert match_error(s.corners, table_corners(2.0, 0.0, 1.2, 0.8, math.radians(20))) < 0.03


def test_no_pose_no_floor_refuses_to_guess(cfg):
    """Only a wall in view: nothing to measure heights from, and the refusal says how to fix it."""
    pts, T, _ = frame([S.Box(2.0, 0.0, 0.1, 6.0, 0.0, 3.0)], cam=(0.0, 0.0, 1.3, 0.0, 0.0), floor=False)
    res = perceive(pts, None, cfg, rng=np.random.default_rng(0))
    assert res.refusal_codes == ("heights_unverified",) and res.structures == ()
    assert res.frame.source == "unverified" and "--camera-height" in res.refusals[0].message


def test_given_height_and_pitch_set_the_frame(cfg):
    """A top filling the view with nothing below it: a floor cannot be told from it, so the user's
    height and pitch set the frame."""
    pts, T, _ = frame(S.rect_table(1.2, 0.0, 2.4, 2.0, leg=0.0), cam=(0.0, 0.0, 1.3, 0.0, 45.0), floor=False)
    res = perceive(pts, None, cfg, camera_height_m=1.3, camera_pitch_deg=45.0, rng=np.random.default_rng(0))
    assert res.frame.source == "height_pitch"
    assert [s.height_m for s in res.structures] == pytest.approx([0.74], abs=0.005)


def test_height_without_pitch_is_an_input_error(cfg):
    pts, T, _ = frame(TABLE)
    with pytest.raises(InputError, match="both"):
        perceive(pts, None, cfg, camera_height_m=1.3, rng=np.random.default_rng(0))


def test_result_is_json_and_times_every_stage(cfg):
    pts, T, k = frame(TABLE, size=(640, 480))
    res = perceive(pts, T, cfg, camera=k, rng=np.random.default_rng(0))
    doc = json.loads(json.dumps(res.to_dict(), allow_nan=False))
    assert {"validate", "frame", "surfaces", "visibility", "shape", "edges", "objects", "locations",
            "total"} <= set(doc["timings_ms"])
    assert doc["structures"][0]["shape"] == "rectangular" and len(doc["structures"][0]["corners"]) == 4
    loc = doc["locations"][0]
    assert {"x_m", "y_m", "yaw_rad", "method", "status", "confidence", "dock_pose", "staging_pose"} <= set(loc)
    assert 0.0 <= loc["confidence"] <= 1.0


def test_seeded_runs_repeat(cfg):
    pts, T, _ = frame(TABLE, noise=1.4e-3)
    a = perceive(pts, None, cfg, rng=np.random.default_rng(4)).to_dict()
    b = perceive(pts, None, cfg, rng=np.random.default_rng(4)).to_dict()
    a.pop("timings_ms"), b.pop("timings_ms")
    assert a == b


def test_millions_of_points_are_subsampled(cfg):
    pts, T, _ = frame(TABLE, size=(640, 480))
    flat = pts.reshape(-1, 3)
    flat = flat[np.isfinite(flat).all(axis=1)]
    big = np.repeat(flat, 8, axis=0) + np.random.default_rng(0).normal(0, 1e-4, (8 * len(flat), 3))
    res = perceive(big, T, cfg, rng=np.random.default_rng(0))
    assert res.n_points_in == len(big) > 2_000_000 and res.n_points_used == cfg.working_points
    assert len(res.structures) == 1 and res.structures[0].height_m == pytest.approx(0.74, abs=0.01)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(arrays(np.float64, st.tuples(st.integers(1, 400), st.just(3)),
              elements=st.one_of(st.floats(-5, 5), st.just(float("nan")))),
       st.booleans(), st.booleans())
def test_random_clouds_never_crash(cfg, pts, with_pose, organised):
    """Random points, NaN holes, as a list or as an image (organised), with or without a pose."""
    T = S.camera_pose(0, 0, 1.3, 0, 30) if with_pose else None
    if organised and len(pts) % 4 == 0:
        pts = pts.reshape(4, -1, 3)
    try:
        res = perceive(pts, T, cfg, rng=np.random.default_rng(0))
    except InputError:
        return
    json.dumps(res.to_dict(), allow_nan=False)
    for c in res.candidates:
        assert 0.0 <= c.confidence <= 1.0 and c.status in ("free", "unobserved")


# ---- the real clouds (PCL test data): perception tells the truth about each --------------------

def test_real_table_scene_without_pose_refuses_to_guess_heights(cfg):
    c = read_cloud(real_cloud("table_scene_mug_stereo_textured.pcd"))
    res = perceive(c.points, None, cfg, rng=np.random.default_rng(0))
    assert res.refusal_codes == ("heights_unverified",) and res.structures == ()


def test_real_table_scene_with_height_and_pitch_finds_the_top(cfg):
    c = read_cloud(real_cloud("table_scene_mug_stereo_textured.pcd"))
    res = perceive(c.points, None, cfg, camera_height_m=1.25, camera_pitch_deg=33.0, rng=np.random.default_rng(0))
    s, = res.structures
    assert s.shape == "rectangular" and s.height_m == pytest.approx(0.72, abs=0.02) and s.area_m2 > 0.15
    # Only a part of the top is in view (0.4 x 0.5 m): no edge long enough is seen, and it says so.
    assert res.candidates == () and res.refusal_codes == ("no_free_location",)


@pytest.mark.parametrize("name", ["milk_cartoon_all_small_clorox.pcd", "five_people.pcd"])
def test_real_floor_scenes_have_no_table(cfg, name):
    c = read_cloud(real_cloud(name))
    res = perceive(c.points, None, cfg, rng=np.random.default_rng(0))
    assert res.frame.source == "floor"
    assert res.refusal_codes == ("no_table_surface",) and res.candidates == ()
