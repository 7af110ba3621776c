"""Remembering docking locations the camera no longer sees."""

import math

from hypothesis import given, settings
from hypothesis import strategies as st

from assist.location_memory import in_view, remember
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


def test_a_location_shifted_along_its_edge_by_less_than_a_box_is_the_same_place():
    # Close to the edge (under the camera's view), a placement re-detected 0.5 m along the edge
    # replaces the remembered one; one a full box width away is another place and is kept.
    old = cand(0.15, 0.0, 0.0, "bench")
    near_base = Pose2D(0.0, 0.0, 0.0)
    assert not in_view(old.location, H, near_base, CAM)
    shifted = cand(0.15, 0.5, 0.0, "bench")
    assert remember((old,), (shifted,), near_base, CAM, H, 0.762, math.radians(20)) == (shifted,)
    other = cand(0.15, 0.8, 0.0, "bench")
    assert remember((old,), (other,), near_base, CAM, H, 0.762, math.radians(20)) == (other, old)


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
