"""III-E: the box sweep, free stretches, disjoint seats, object anchors, observation, floor space."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from common.geometry import polygons_overlap
from perception import synthetic as S
from perception.pipeline import perceive
from perception.safe_locations import free_intervals, pack
from tests.perception.conftest import frame

# A long desk seen straight on: its near edge runs along y at x = 1.6 (camera at the origin looking +x).
DESK = dict(x=2.0, y=0.0, length=0.8, width=2.3)


def _desk(extra=(), leg=0.05, cam=(0.0, 0.0, 1.3, 0.0, 30.0), noise=0.0):
    parts = S.rect_table(DESK["x"], DESK["y"], DESK["length"], DESK["width"], leg=leg) + list(extra)
    return frame(parts, cam=cam, size=(640, 480), noise=noise)


def _near_edge_candidates(res):
    return [c for c in res.candidates if abs(c.location.x_m - 1.6) < 0.05]


def test_long_free_edge_gives_k_disjoint_locations(cfg):
    """A 2.3 m free stretch (legless desk, whole near edge seen) holds floor(2.3 / 0.762) = 3 boxes."""
    pts, T, _ = _desk(leg=0.0, cam=(-0.6, 0.0, 1.3, 0.0, 30.0))
    res = perceive(pts, T, cfg, rng=np.random.default_rng(0))
    near = _near_edge_candidates(res)
    assert len(near) == 3
    for c in near:
        assert c.method == "sequential" and c.status == "free" and c.points_in_box == 0
        assert c.location.yaw_rad == pytest.approx(0.0, abs=math.radians(1.5))   # perpendicular, under the desk
    boxes = [np.array(c.box_corners) for c in near]
    assert not any(polygons_overlap(a, b, 1e-6) for i, a in enumerate(boxes) for b in boxes[i + 1:])


def test_a_leg_inside_the_box_blocks_that_stretch(cfg):
    """A 6 cm post under the near edge at y = 0 splits the stretch: no box covers it."""
    post = S.Box(1.7, 0.0, 0.06, 0.06, 0.0, 0.71)
    pts, T, _ = _desk([post], leg=0.0, cam=(-0.6, 0.0, 1.3, 0.0, 30.0))
    res = perceive(pts, T, cfg, rng=np.random.default_rng(0))
    near = _near_edge_candidates(res)
    assert near, "the stretches beside the post are free"
    for c in near:
        lateral = np.array(c.box_corners)[:, 1]
        assert lateral.min() > 0.03 or lateral.max() < -0.03          # no box reaches the post
    assert len(near) == 2


def test_object_anchor_is_kept_and_not_double_reported(cfg):
    """A mug near the near edge anchors a location under the edge point nearest to it; the
    sequential search does not add another box overlapping it."""
    mug = S.Cylinder(1.78, 0.55, 0.045, 0.74, 0.84)
    pts, T, _ = _desk([mug], leg=0.0, cam=(-0.6, 0.0, 1.3, 0.0, 30.0))
    res = perceive(pts, T, cfg, rng=np.random.default_rng(0))
    near = _near_edge_candidates(res)
    anchors = [c for c in near if c.method == "object"]
    assert len(anchors) == 1 and anchors[0].location.y_m == pytest.approx(0.55, abs=0.03)
    boxes = [np.array(c.box_corners) for c in near]
    assert not any(polygons_overlap(a, b, 1e-6) for i, a in enumerate(boxes) for b in boxes[i + 1:])


def test_hidden_box_is_unobserved_never_silently_free(cfg):
    """Seen from 1.6 m, no ray passes under the near edge to the far edge's knee space: its box is
    'unobserved' with a low confidence, never 'free'."""
    pts, T, _ = frame(S.rect_table(2.2, 0.0, 1.6, 1.2, leg=0.0), cam=(0.0, 0.0, 1.6, 0.0, 35.0), size=(640, 480))
    res = perceive(pts, T, cfg, rng=np.random.default_rng(0))
    far = [c for c in res.candidates if c.location.x_m > 2.5]
    near = [c for c in res.candidates if c.location.x_m < 1.5]
    assert near and all(c.status == "free" for c in near)
    assert far
    for c in far:
        assert c.observed_fraction < cfg.free_min_observed_fraction and c.status == "unobserved"
        assert c.confidence < min(n.confidence for n in near)


def test_floor_space_in_front_is_checked(cfg):
    """A chair standing in front of the edge: the location stays (its box is free) but floor_clear is False."""
    chair = S.Box(1.25, 0.0, 0.45, 0.45, 0.0, 0.45)
    pts, T, _ = _desk([chair], leg=0.0, cam=(-0.6, 0.0, 1.3, 0.0, 30.0))
    res = perceive(pts, T, cfg, rng=np.random.default_rng(0))
    near = _near_edge_candidates(res)
    blocked = [c for c in near if abs(c.location.y_m) < 0.3]
    clear = [c for c in near if abs(c.location.y_m) > 0.7]
    assert blocked and all(c.floor_clear is False for c in blocked)
    assert clear and all(c.floor_clear is True for c in clear)


def test_dock_and_staging_poses_follow_the_wheelchair_convention(cfg):
    from common.robot import WheelchairConfig
    chair = WheelchairConfig()
    pts, T, _ = _desk(leg=0.0, cam=(-0.6, 0.0, 1.3, 0.0, 30.0))
    c = _near_edge_candidates(perceive(pts, T, cfg, rng=np.random.default_rng(0), wheelchair=chair))[0]
    assert c.dock_pose == chair.dock_pose(c.location) and c.staging_pose == chair.staging_pose(c.location)
    assert c.dock_pose.x_m < c.location.x_m and c.staging_pose.x_m < c.dock_pose.x_m


@settings(max_examples=60, deadline=None)
@given(st.floats(0.0, 5.0), st.floats(0.0, 5.0), st.lists(st.floats(0.0, 5.0), max_size=4))
def test_pack_gives_disjoint_seats_inside_the_interval(a, length, anchors):
    c0, c1 = a, a + length
    out = pack(c0, c1, 0.762, anchors)
    pos = [p for p, _ in out]
    assert len(pos) >= 1
    assert all(c0 - 1e-9 <= p <= c1 + 1e-9 for p in pos)
    assert all(b - a >= 0.762 - 1e-9 for a, b in zip(pos, pos[1:]))
    kept_anchors = [p for p, is_anchor in out if is_anchor]
    assert all(any(abs(k - x) < 1e-9 for x in anchors) for k in kept_anchors)
    assert len(pos) >= math.floor(length / 0.762 + 1e-9) + 1 - len(anchors)   # anchors cost at most one seat each


def test_free_intervals_wrap_round_a_circle():
    s = np.arange(20) * 0.1
    free = np.ones(20, bool)
    free[5:8] = False
    (a, b), = free_intervals(s, free, period=2.0)
    assert a == pytest.approx(0.8) and b == pytest.approx(0.4 + 2.0)
    assert free_intervals(s, np.ones(20, bool), period=2.0) == [(0.0, 2.0)]
