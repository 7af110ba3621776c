"""The gravity-aligned frame: from a pose, from the floor in the cloud, from height and pitch."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from common.errors import InputError
from perception import synthetic as S
from perception.gravity import estimate_floor, frame_from_height_pitch, frame_from_pose
from tests.perception.conftest import frame


def test_height_pitch_frame_matches_a_rendered_pose():
    """A camera at 1.3 m pitched 30 deg: the frame from (height, pitch) maps the floor to z = 0."""
    pts, T, _ = frame([], cam=(0.0, 0.0, 1.3, 0.0, 30.0))
    f = frame_from_height_pitch(1.3, 30.0)
    P = f.to_frame(pts.reshape(-1, 3))
    P = P[np.isfinite(P).all(axis=1)]
    assert np.abs(P[:, 2]).max() < 1e-9
    assert f.camera_pitch_deg == pytest.approx(30.0)
    np.testing.assert_allclose(f.to_camera(f.to_frame(P)), P, atol=1e-12)


@settings(max_examples=25, deadline=None)
@given(st.floats(0.5, 2.0), st.floats(20.0, 58.0), st.floats(-math.pi, math.pi))
def test_floor_estimate_recovers_height_and_pitch(h, pitch, yaw):
    """Pitched 20-58 deg down the floor fills most of the view within the 4.5 m range (the floor is
    accepted up to floor_max_angle_deg = 60; a RANSAC normal at exactly 60 may fall either side)."""
    pts, T, _ = frame([], cam=(0.3, -0.2, h, yaw, pitch), size=(160, 120))
    P = pts.reshape(-1, 3)
    P = P[np.isfinite(P).all(axis=1)]
    from perception.config import load_perception_config
    f = estimate_floor(P, 1.0, 160 * 120, load_perception_config(), np.random.default_rng(0))
    assert f is not None and f.source == "floor"
    assert f.camera_height_m == pytest.approx(h, abs=0.01)
    assert f.camera_pitch_deg == pytest.approx(pitch, abs=0.5)


def test_the_floor_is_the_lowest_plane_not_the_largest(cfg):
    """A top filling most of the view has the floor below it: the floor is chosen, not the top."""
    parts = S.rect_table(1.6, 0.0, 2.4, 3.0)
    pts, T, _ = frame(parts, cam=(0.0, 0.0, 1.3, 0.0, 40.0))
    P = pts.reshape(-1, 3)
    P = P[np.isfinite(P).all(axis=1)]
    top_share = np.mean(np.abs((P @ T[:3, :3].T + T[:3, 3])[:, 2] - 0.74) < 0.01)
    assert top_share > 0.5
    f = estimate_floor(P, 1.0, P.shape[0], cfg, np.random.default_rng(0))
    assert f is not None and f.camera_height_m == pytest.approx(1.3, abs=0.01)


@pytest.mark.parametrize("T, expect", [
    (np.eye(3), "4x4"),
    (np.full((4, 4), np.nan), "4x4"),
    (np.diag([2.0, 1.0, 1.0, 1.0]), "rigid"),
    (np.diag([1.0, 1.0, -1.0, 1.0]), "rigid"),
])
def test_bad_poses_are_refused(T, expect):
    with pytest.raises(InputError, match=expect):
        frame_from_pose(T)


@pytest.mark.parametrize("h, p", [(0.0, 30.0), (-1.0, 10.0), (1.3, 95.0), (float("nan"), 10.0)])
def test_bad_height_pitch_are_refused(h, p):
    with pytest.raises(InputError):
        frame_from_height_pitch(h, p)
