"""III-E: the box sweep, free stretches, disjoint seats, object anchors, observation, floor space."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from common.geometry import polygons_overlap
from perception import synthetic as S
from perception.pipeline import perceive
from perception.config import load_perception_config
from perception.safe_locations import free_intervals, pack
from tests.perception.conftest import frame

CFG = load_perception_config()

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
    """A chair standing in front of the edge: the box there is free, but the wheelchair could not
    stand in front of it. By default (floor_blocked: keep_free) the location, seen free, is reported
    with floor_clear False and confidence 0; with drop it is dropped and a refusal says so.
    Locations beside it stay clear."""
    import dataclasses
    chair = S.Box(1.25, 0.0, 0.45, 0.45, 0.0, 0.45)
    pts, T, _ = _desk([chair], leg=0.0, cam=(-0.6, 0.0, 1.3, 0.0, 30.0))
    assert cfg.floor_blocked == "keep_free"
    res = perceive(pts, T, cfg, rng=np.random.default_rng(0))
    kept = _near_edge_candidates(res)
    blocked = [c for c in kept if abs(c.location.y_m) < 0.3]
    clear = [c for c in kept if abs(c.location.y_m) > 0.7]
    assert blocked and all(c.floor_clear is False and c.status == "free" and c.confidence == 0.0 for c in blocked)
    assert clear and all(c.floor_clear is True and c.confidence > 0.5 for c in clear)
    assert "floor_space_blocked" not in res.refusal_codes
    assert perceive(pts, T, dataclasses.replace(cfg, floor_blocked="keep"),
                    rng=np.random.default_rng(0)).candidates == res.candidates
    dropped = perceive(pts, T, dataclasses.replace(cfg, floor_blocked="drop"), rng=np.random.default_rng(0))
    assert [c.location for c in _near_edge_candidates(dropped)] == [c.location for c in clear]
    assert all(c.floor_clear is not False for c in dropped.candidates)
    (refusal,) = [r for r in dropped.refusals if r.code == "floor_space_blocked"]
    n_blocked = sum(1 for c in res.candidates if c.floor_clear is False)
    assert len(dropped.candidates) == len(res.candidates) - n_blocked and f"{n_blocked} location(s)" in refusal.message


def test_unobserved_location_with_blocked_floor_space_is_dropped_by_keep_free(cfg):
    """Seen from 1.6 m the far edge's knee space is hidden (unobserved); a wall 15 cm behind that
    edge blocks its clear floor space. Nothing seen speaks for such a location and the floor speaks
    against it: keep_free drops it with a refusal, keep reports it with floor_clear False."""
    import dataclasses
    wall = S.Box(3.0 + 0.15 + 0.05, 0.0, 0.10, 3.0, 0.0, 2.0)
    pts, T, _ = frame(S.rect_table(2.2, 0.0, 1.6, 1.2, leg=0.0) + [wall], cam=(0.0, 0.0, 1.6, 0.0, 35.0),
                      size=(640, 480))
    keep = perceive(pts, T, dataclasses.replace(cfg, floor_blocked="keep"), rng=np.random.default_rng(0))
    far = [c for c in keep.candidates if c.location.x_m > 2.9]
    assert far and all(c.status == "unobserved" and c.floor_clear is False and c.confidence == 0.0 for c in far)
    res = perceive(pts, T, cfg, rng=np.random.default_rng(0))
    assert not [c for c in res.candidates if c.location.x_m > 2.9]
    assert [c.location for c in res.candidates] == [c.location for c in keep.candidates if c.location.x_m < 2.9]
    (refusal,) = [r for r in res.refusals if r.code == "floor_space_blocked"]
    assert f"{len(far)} location(s) with knee space not seen" in refusal.message


def _far_edge_behind(panel):
    """A 1.2 m table seen from 1.4 m: the top hides all but the lowest fifth of the far edge's knee
    space, and a chair 20 cm behind that edge stands in its clear floor space. `panel`: something
    standing beneath the top between the two edges, hiding what was seen of the far box."""
    import dataclasses
    chair = S.Box(2.4 + 0.45, 0.0, 0.45, 0.45, 0.0, 0.9)
    parts = S.rect_table(1.8, 0.0, 1.2, 1.2, leg=0.0) + [chair] + ([panel] if panel else [])
    pts, T, _ = frame(parts, cam=(0.0, 0.0, 1.4, 0.0, 28.0), size=(640, 480))
    out = {}
    for mode in ("keep", "keep_free"):
        res = perceive(pts, T, dataclasses.replace(CFG, floor_blocked=mode), rng=np.random.default_rng(0))
        out[mode] = (res, [c for c in res.candidates if c.location.x_m > 2.2])
    return out


def test_keep_free_weighs_what_was_seen_of_an_unobserved_box_against_what_hid_it():
    """Under the far edge the top hides most of the box from a camera above it: that says nothing
    about what stands there (hidden_fraction 0), and the fifth seen empty speaks for the location,
    so keep_free reports it (unobserved, floor_clear False, confidence 0). A panel standing beneath
    the top in front of it hides that fifth: nothing seen speaks for it any more and keep_free drops
    it, saying why; keep still reports it."""
    open_ = _far_edge_behind(None)
    _, (far,) = open_["keep_free"]
    assert far.status == "unobserved" and far.floor_clear is False and far.confidence == 0.0
    assert 0.0 < far.observed_fraction < CFG.free_min_observed_fraction and far.hidden_fraction == 0.0
    assert open_["keep"][1] == [far]
    behind = _far_edge_behind(S.Box(1.80, 0.0, 0.06, 1.0, 0.0, 0.71))
    (kept,) = behind["keep"][1]
    assert kept.observed_fraction <= 0.1 * far.observed_fraction
    assert kept.hidden_fraction >= 0.9 * far.observed_fraction
    res, dropped = behind["keep_free"]
    assert dropped == []
    (refusal,) = [r for r in res.refusals if r.code == "floor_space_blocked"]
    assert "hidden behind something standing beneath the top" in refusal.message
    assert refusal.locations == (kept.location,)


@given(st.floats(0.1, 3.0), st.floats(0.1, 3.0), st.floats(0.0, 0.5), st.floats(-np.pi, np.pi),
       st.lists(st.tuples(st.floats(-4.0, 4.0), st.floats(-4.0, 4.0)), min_size=1, max_size=30))
@settings(max_examples=60, deadline=None)
def test_inside_convex_grown_is_the_rectangle_grown_by_the_margin(a, b, grow, yaw, pts):
    """A rectangle's sides pushed out by `grow`: a point is inside when its distance outside every
    side is at most `grow` (checked in the rectangle's own frame), whatever the rectangle's turn."""
    from perception.shape import inside_convex
    c, s_ = math.cos(yaw), math.sin(yaw)
    R = np.array([[c, -s_], [s_, c]])
    poly = np.array([[-a, -b], [a, -b], [a, b], [-a, b]]) @ R.T   # counter-clockwise
    xy = np.array(pts, float)
    local = xy @ R
    want_in = (np.abs(local[:, 0]) <= a + grow - 1e-7) & (np.abs(local[:, 1]) <= b + grow - 1e-7)
    want_out = (np.abs(local[:, 0]) > a + grow + 1e-7) | (np.abs(local[:, 1]) > b + grow + 1e-7)
    got = inside_convex(poly, xy, grow)
    assert np.all(got[want_in]) and not np.any(got[want_out])


def test_something_above_knee_height_behind_the_edge_blocks_the_floor_space(cfg):
    """A wall 5 cm behind a desk's far edge that the camera sees only above the top: nothing stands
    there below knee height, yet the seated user's torso would hit it (the Desk scene at 45 deg).
    The same wall higher than the chair and its user is no obstacle."""
    import dataclasses
    keep = dataclasses.replace(cfg, floor_blocked="keep")

    def far_edge(z0, z1):
        wall = S.Box(2.4 + 0.05 + 0.05, 0.0, 0.10, 3.0, z0, z1)
        pts, T, _ = _desk([wall], leg=0.0, cam=(0.0, 0.0, 1.3, 0.0, 30.0))
        res = perceive(pts, T, keep, rng=np.random.default_rng(0))
        return [c for c in res.candidates if abs(c.location.x_m - 2.4) < 0.05 and abs(abs(c.location.yaw_rad) - math.pi) < 0.1]

    low = far_edge(0.72, 1.2)
    assert low and all(c.floor_clear is False for c in low)
    high = far_edge(1.6, 2.0)
    assert high and all(c.floor_clear is not False for c in high)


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


def test_a_narrow_gap_between_two_posts_holds_one_seat_in_its_middle(cfg):
    """Two posts leave the box 2 cm to spare on each side (4 cm of centre travel, less than two of
    Eq. (1)'s 2.5 cm strips): the 5 mm sweep finds it and puts the seat in the middle."""
    inner = 0.5 * cfg.box_width_m + cfg.box_margin_m + 0.02
    posts = [S.Box(1.7, sy * (inner + 0.03), 0.06, 0.06, 0.0, 0.71) for sy in (-1, 1)]
    pts, T, _ = _desk(posts, leg=0.0, cam=(-0.6, 0.0, 1.3, 0.0, 30.0))
    near = _near_edge_candidates(perceive(pts, T, cfg, rng=np.random.default_rng(0)))
    middle = [c for c in near if abs(c.location.y_m) < 0.3]
    assert len(middle) == 1 and middle[0].location.y_m == pytest.approx(0.0, abs=0.01)
    lateral = np.array(middle[0].box_corners)[:, 1]
    assert lateral.max() < inner and lateral.min() > -inner


@settings(max_examples=60, deadline=None)
@given(st.floats(0.0, 5.0), st.floats(0.0, 4.0), st.floats(0.3, 1.0))
def test_spread_splits_the_slack_into_equal_gaps(a, length, w):
    """k = floor(L / w) + 1 boxes; the slack is shared equally before, between and after them (the
    ground truth's seats)."""
    from perception.safe_locations import spread
    out = spread(a, a + length, w)
    assert len(out) == math.floor(length / w + 1e-9) + 1
    gaps = [out[0] - a] + [q - p - w for p, q in zip(out, out[1:])] + [a + length - out[-1]]
    assert all(g >= -1e-9 for g in gaps)
    # with one seat the whole slack is split around it; with more, between them too
    assert max(gaps) - min(gaps) < 1e-9 or len(out) == 1 and abs(gaps[0] - gaps[-1]) < 1e-9


@settings(max_examples=40, deadline=None)
@given(st.floats(0.6, 1.2), st.integers(0, 10_000))
def test_round_sweep_counts_equal_the_box_test(radius, seed):
    """The arc each point blocks (closed form) counts the same points as testing every box."""
    from perception.edges import circle_edge
    from perception.safe_locations import _circle_counts, _count_boxes, frames_at, placements
    rng = np.random.default_rng(seed)
    centre = rng.uniform(-2, 2, 2)
    n = 400
    rad = rng.uniform(radius - 0.6, radius + 0.5, n)
    ang = rng.uniform(-math.pi, math.pi, n)
    Q = centre + np.c_[rad * np.cos(ang), rad * np.sin(ang)]
    e = circle_edge(centre, radius, 0.025)
    import dataclasses
    c = dataclasses.replace(CFG, sweep_step_m=0.02)
    s = placements(e, c)
    p, t, nn = frames_at(e, s)
    np.testing.assert_array_equal(_circle_counts(Q, e, s, c), _count_boxes(Q, p, t, nn, c))
