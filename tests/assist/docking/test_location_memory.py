"""Remembering docking locations the camera no longer sees."""

import math

from hypothesis import given, settings
from hypothesis import strategies as st

from assist.docking.location_memory import in_view, remember
from common.geometry import Pose2D
from common.robot import CameraConfig
from intent_fixtures import cand

CAM = CameraConfig()
H = 0.7112          # the lowest table top perception accepts
ORIGIN = Pose2D(0.0, 0.0, 0.0)


def test_in_view_follows_the_field_of_view_and_range():
    assert in_view(Pose2D(2.0, 0.0, 0.0), H, ORIGIN, CAM)            # ahead, mid range
    assert not in_view(Pose2D(-2.0, 0.0, 0.0), H, ORIGIN, CAM)       # behind
    assert not in_view(Pose2D(2.0, 2.0, 0.0), H, ORIGIN, CAM)        # 45 deg off: outside the 57 deg image
    assert not in_view(Pose2D(6.0, 0.0, 0.0), H, ORIGIN, CAM)        # beyond the 4 m range
    assert not in_view(Pose2D(0.2, 0.0, 0.0), H, ORIGIN, CAM)        # under the camera, below the image


@settings(max_examples=60, deadline=None)
@given(st.floats(-3, 3), st.floats(-3, 3), st.floats(-math.pi, math.pi))
def test_in_view_turns_with_the_chair(x, y, yaw):
    """A point in view of a chair at the origin stays in view when chair and point turn together."""
    p = Pose2D(x, y, 0.0)
    c, s = math.cos(yaw), math.sin(yaw)
    q = Pose2D(c * x - s * y, s * x + c * y, 0.0)
    assert in_view(p, H, ORIGIN, CAM) == in_view(q, H, Pose2D(0.0, 0.0, yaw), CAM)


def test_a_location_out_of_view_is_kept_and_one_in_view_but_undetected_is_dropped():
    ahead, aside = cand(2.0, 0.0, 0.0, "a"), cand(1.0, 2.5, math.pi / 2, "b")
    fresh = (cand(2.02, 0.01, 0.0, "a"),)                            # the same place, re-detected
    out = remember((ahead, aside), fresh, ORIGIN, CAM, H, 0.762, math.radians(20))
    assert out == fresh + (aside,)                                   # aside was out of view: kept, ahead replaced
    gone = remember((ahead, aside), (), ORIGIN, CAM, H, 0.762, math.radians(20))
    assert gone == (aside,)                                          # ahead was in view and not seen: gone


def test_a_box_that_slid_along_its_edge_does_not_move_a_place_out_of_view():
    # Close to the edge (under the camera's view), a box re-detected 0.5 m along the straight edge
    # overlaps the remembered place: it is that place seen from a narrower view, and the place
    # stays put. One a full box width away is another place and is added.
    old = cand(0.15, 0.0, 0.0, "bench")
    near_base = Pose2D(0.0, 0.0, 0.0)
    assert not in_view(old.location, H, near_base, CAM)
    edge = (((0.15, 0.4), (0.15, 1.2)),)                              # the part of the edge in view
    shifted = cand(0.15, 0.5, 0.0, "bench", edge)
    assert remember((old,), (shifted,), near_base, CAM, H, 0.762, math.radians(20)) == (old,)
    other = cand(0.15, 0.8, 0.0, "bench", edge)
    assert remember((old,), (other,), near_base, CAM, H, 0.762, math.radians(20)) == (other, old)


def test_a_box_on_a_round_top_overlapping_a_place_out_of_view_replaces_it():
    # Round a circle the boxes carry no stretch: one overlapping the place is its re-detection.
    old = cand(0.15, 0.0, 0.0, "round")
    near_base = Pose2D(0.0, 0.0, 0.0)
    for y in (0.2, 0.5):                                             # within the carry-over gate, and beyond
        fresh = cand(0.15, y, 0.0, "round")
        assert remember((old,), (fresh,), near_base, CAM, H, 0.762, math.radians(20)) == (fresh,)


# A bench edge 2 m ahead of the chair, across its view: places on it face +x (under the bench).
EDGE_X = 2.0


def bench(y, free=(-0.7, 0.7)):
    """A location on the bench edge at `y`, whose frame saw the edge free for box centres in `free`."""
    return cand(EDGE_X, y, 0.0, "bench", (((EDGE_X, free[0]), (EDGE_X, free[1])),))


def test_a_place_seen_free_keeps_its_position_when_the_boxes_slide():
    # The frame saw only the right part of the edge, so it spread its two boxes over that part;
    # both places were seen free there, so they stay where they were.
    a, b = bench(-0.49), bench(0.49)
    assert in_view(a.location, H, ORIGIN, CAM) and in_view(b.location, H, ORIGIN, CAM)
    slid = (bench(-0.18, (-0.6, 0.7)), bench(0.63, (-0.6, 0.7)))
    assert remember((a, b), slid, ORIGIN, CAM, H, 0.762, math.radians(20)) == (a, b)


def test_a_fresh_box_close_to_a_place_seen_free_refines_it():
    a = bench(-0.49)
    near = bench(-0.44)
    assert remember((a,), (near,), ORIGIN, CAM, H, 0.762, math.radians(20)) == (near,)


def test_a_place_in_view_that_the_frame_did_not_see_free_gives_way_to_the_fresh_box():
    # The frame's free stretch ends short of the place (something now stands there), and a box
    # overlapping it was placed beside: the fresh box stands for the place.
    a = bench(-0.49)
    beside = bench(0.05, (0.0, 0.7))
    assert remember((a,), (beside,), ORIGIN, CAM, H, 0.762, math.radians(20)) == (beside,)
    # Without any overlapping box the place is missed, and gone at the second miss.
    misses = {}
    once = remember((a,), (bench(0.45, (0.3, 0.7)),), ORIGIN, CAM, H, 0.762, math.radians(20), misses, 2)
    assert a in once
    twice = remember(once, (bench(0.45, (0.3, 0.7)),), ORIGIN, CAM, H, 0.762, math.radians(20), misses, 2)
    assert a not in twice


def _apart(locs, width):
    return all(math.hypot(p.location.x_m - q.location.x_m, p.location.y_m - q.location.y_m) >= width - 1e-6
               for i, p in enumerate(locs) for q in locs[i + 1:])


@settings(max_examples=80, deadline=None)
@given(st.lists(st.floats(-1.5, 1.5), min_size=0, max_size=4), st.lists(st.floats(-1.5, 1.5), min_size=0, max_size=4),
       st.floats(-1.5, 0.0), st.floats(0.0, 1.5))
def test_remembered_places_stay_disjoint_and_every_fresh_box_is_accounted_for(prev_y, fresh_y, lo, hi):
    """Disjoint boxes in, disjoint boxes out; each fresh box is kept or overlaps a place that is."""
    width = 0.762

    def disjoint(ys):
        out = []
        for y in sorted(ys):
            if not out or y - out[-1] >= width:
                out.append(y)
        return out
    prev = tuple(bench(y) for y in disjoint(prev_y))
    fresh = tuple(bench(y, (lo, hi)) for y in disjoint(fresh_y))
    out = remember(prev, fresh, ORIGIN, CAM, H, width, math.radians(20))
    assert _apart(out, width)
    for f in fresh:
        assert f in out or any(abs(f.location.y_m - o.location.y_m) < width for o in out)
    assert all(o in prev or o in fresh for o in out)


def test_a_location_missed_once_in_view_survives_until_the_second_miss():
    ahead = cand(2.0, 0.0, 0.0, "a")
    misses = {}
    once = remember((ahead,), (), ORIGIN, CAM, H, 0.762, math.radians(20), misses, max_misses=2)
    assert once == (ahead,)
    twice = remember(once, (), ORIGIN, CAM, H, 0.762, math.radians(20), misses, max_misses=2)
    assert twice == ()
    # A detection in between resets the count.
    misses = {}
    a1 = remember((ahead,), (), ORIGIN, CAM, H, 0.762, math.radians(20), misses, max_misses=2)
    seen = cand(2.01, 0.0, 0.0, "a")
    a2 = remember(a1, (seen,), ORIGIN, CAM, H, 0.762, math.radians(20), misses, max_misses=2)
    assert a2 == (seen,)


def test_a_place_whose_edge_the_frame_did_not_confirm_is_not_contradicted():
    """In view but not detected counts against a place only where the frame confirmed its table
    edge: a top cut by the image border, or taken for another shape, says nothing about it."""
    from assist.docking.location_memory import edge_observed
    ahead = cand(2.0, 0.0, 0.0, "a")                  # edge point at (2, 0), the edge runs along y
    across = (((2.0, -0.5), (2.0, 0.5)),)             # the frame confirmed that edge
    along = (((1.5, 0.0), (2.5, 0.0)),)               # an edge there, but running along the approach
    elsewhere = (((3.5, -0.5), (3.5, 0.5)),)
    assert edge_observed(ahead.location, across, 0.3, math.radians(20))
    assert not edge_observed(ahead.location, along, 0.3, math.radians(20))
    assert not edge_observed(ahead.location, elsewhere, 0.3, math.radians(20))
    assert in_view(ahead.location, H, ORIGIN, CAM)
    args = (ORIGIN, CAM, H, 0.762, math.radians(20))
    assert remember((ahead,), (), *args, observed=across) == ()
    for seen in (along, elsewhere, ()):
        misses = {}
        once = remember((ahead,), (), *args, misses, 2, observed=seen)
        assert remember(once, (), *args, misses, 2, observed=seen) == (ahead,)
    assert remember((ahead,), (), *args, observed=None) == ()          # no frame geometry: as before
