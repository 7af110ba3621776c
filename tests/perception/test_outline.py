"""III-B..D: shape classification, rectangle corners (both Table I methods), round boundary, edges."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from perception import synthetic as S
from perception.config import load_perception_config
from perception.edges import rect_hough, rect_min_area
from perception.pipeline import perceive
from perception.round_boundary import fit_circle_ransac
from perception.shape import classify
from tests.perception.conftest import frame, match_error, table_corners

CFG = load_perception_config()


def _rect_points(n, length, width, yaw, centre=(2.0, 0.5), seed=0):
    loc = np.random.default_rng(seed).uniform(-0.5, 0.5, (n, 2)) * [length, width]
    c, s = math.cos(yaw), math.sin(yaw)
    return loc @ np.array([[c, -s], [s, c]]).T + centre


def _disc_points(n, r, centre=(2.0, 0.0), seed=0):
    rng = np.random.default_rng(seed)
    a, rr = rng.uniform(0, 2 * math.pi, n), r * np.sqrt(rng.uniform(0, 1, n))
    return np.c_[centre[0] + rr * np.cos(a), centre[1] + rr * np.sin(a)]


@settings(max_examples=40, deadline=None)
@given(st.floats(0.6, 2.4), st.floats(0.5, 1.2), st.floats(-math.pi, math.pi))
def test_min_area_rect_corners_within_2cm_at_any_yaw(length, width, yaw):
    xy = _rect_points(15000, length, width, yaw)
    assert match_error(rect_min_area(xy, CFG), table_corners(2.0, 0.5, length, width, yaw)) < 0.02


@pytest.mark.parametrize("yaw_deg", [0.0, 45.0, -45.0, 17.0])
def test_hough_line_corners_within_4cm(yaw_deg):
    """Table I's second method: coarser (its lines sit on a 2 cm grid), but it finds the same corners."""
    xy = _rect_points(20000, 1.2, 0.8, math.radians(yaw_deg))
    corners = rect_hough(xy, CFG, 0.96)
    assert match_error(corners, table_corners(2.0, 0.5, 1.2, 0.8, math.radians(yaw_deg))) < 0.04


@settings(max_examples=25, deadline=None)
@given(st.floats(0.3, 1.0), st.floats(-3, 3), st.floats(-3, 3))
def test_discs_are_circular_with_their_centre_and_radius(r, x, y):
    res = classify(_disc_points(6000, r, (x, y)), CFG, np.random.default_rng(0))
    assert res.shape == "circular"
    assert np.linalg.norm(res.center_xy - (x, y)) < 0.02 and res.radius_m == pytest.approx(r, abs=0.02)


@settings(max_examples=25, deadline=None)
@given(st.floats(0.5, 2.4), st.floats(0.4, 1.0), st.floats(-math.pi, math.pi))
def test_rectangles_and_squares_are_rectangular(length, width, yaw):
    assert classify(_rect_points(6000, length, width, yaw), CFG, np.random.default_rng(0)).shape == "rectangular"


def test_ransac_circle_ignores_outliers():
    rng = np.random.default_rng(1)
    a = rng.uniform(0, 2 * math.pi, 300)
    pts = np.r_[np.c_[np.cos(a), np.sin(a)] * 0.6 + (1.0, 2.0), rng.uniform(0, 3, (100, 2))]
    c, r, inl = fit_circle_ransac(pts, 0.01, 200, rng)
    assert np.linalg.norm(c - (1.0, 2.0)) < 1e-3 and r == pytest.approx(0.6, abs=1e-3) and inl[:300].all()


def test_rendered_rotated_table_corners_and_full_edge_support(cfg):
    """A 1.2 x 0.8 table at 30 deg, seen whole: corners within 2 cm, every edge confirmed."""
    pts, T, _ = frame(S.rect_table(2.0, 0.0, 1.2, 0.8, yaw=math.radians(30)), size=(640, 480))
    s, = perceive(pts, T, cfg, rng=np.random.default_rng(0)).structures
    assert s.shape == "rectangular"
    assert match_error(s.corners, table_corners(2.0, 0.0, 1.2, 0.8, math.radians(30))) < 0.02
    assert [e.support for e in s.edges] == pytest.approx([1.0] * 4, abs=0.05)
    assert not any(e.partial for e in s.edges)


def test_rendered_round_table(cfg):
    pts, T, _ = frame(S.round_table(2.0, 0.1, 0.55), size=(640, 480), noise=1.4e-3)
    s, = perceive(pts, T, cfg, rng=np.random.default_rng(0)).structures
    assert s.shape == "circular"
    assert np.linalg.norm(np.array(s.center_xy) - (2.0, 0.1)) < 0.02 and s.radius_m == pytest.approx(0.55, abs=0.02)
    assert s.edges[0].kind == "circle" and s.edges[0].length_m == pytest.approx(2 * math.pi * s.radius_m)


def test_partly_seen_desk_never_extends_beyond_the_view(cfg):
    """A 3 m desk seen from 1.2 m: the image cuts it. The fitted top stays inside what was seen, the
    cut ends are not confirmed edges, and the long edges are marked partial."""
    pts, T, k = frame(S.rect_table(1.6, 0.0, 0.8, 3.0, leg=0.0), cam=(0.0, 0.0, 1.3, 0.0, 30.0), size=(640, 480))
    res = perceive(pts, T, cfg, rng=np.random.default_rng(0))
    s, = res.structures
    c = np.array(s.corners)
    assert np.abs(c[:, 1]).max() < 1.5                      # the desk reaches 1.5 m each side; the view does not
    cut = [e for e in s.edges if abs(e.start_xy[1] - e.end_xy[1]) < 0.1]   # the two ends (along x)
    assert len(cut) == 2 and all(e.support < 0.2 for e in cut)
    long_edges = [e for e in s.edges if e not in cut]
    assert all(e.partial for e in long_edges)
    for cand in res.candidates:                             # every location's box lies in the seen extent
        assert np.abs(np.array(cand.box_corners)[:, 1]).max() <= np.abs(c[:, 1]).max() + 1e-6


def test_front_face_extends_an_edge_where_the_top_is_not_measured(cfg):
    """Beyond the range where the top is measured, the top's front face still shows the edge: the
    near edge grows past the fitted rectangle, but never past the desk's real end or the view."""
    near_cfg = dataclasses.replace(cfg, max_surface_range_m=2.7)
    pts, T, _ = frame(S.rect_table(1.8, 0.0, 0.8, 3.0, leg=0.0), cam=(-1.0, 0.0, 1.3, 0.0, 30.0), size=(640, 480))
    s, = perceive(pts, T, near_cfg, rng=np.random.default_rng(0)).structures
    c = np.array(s.corners)
    near = min(s.edges, key=lambda e: e.start_xy[0] + e.end_xy[0])
    ys = sorted((near.start_xy[1], near.end_xy[1]))
    assert np.abs(c[:, 1]).max() < 1.25                       # the measured top stops short of the view's edge
    assert ys[1] - ys[0] > 2 * np.abs(c[:, 1]).max() + 0.05   # the face carries the edge further
    assert -1.5 - 0.03 <= ys[0] and ys[1] <= 1.5 + 0.03       # but not past the desk's ends


def test_thin_strips_beside_a_top_do_not_stretch_its_rectangle():
    from perception.edges import without_thin_strips
    top = _rect_points(20000, 1.2, 0.8, 0.0, centre=(0.0, 0.0))
    strip = np.c_[np.random.default_rng(1).uniform(-0.6, 0.6, 300), np.full(300, 0.47)]   # 7 cm off the edge
    xy = without_thin_strips(np.r_[top, strip], 0.03)
    assert match_error(rect_min_area(xy, CFG), table_corners(0.0, 0.0, 1.2, 0.8, 0.0)) < 0.02
