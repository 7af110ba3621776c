"""Scoring of detections against the oracle, on a scene whose truth is known by construction."""

import math
from dataclasses import dataclass

import pytest

from assist.evaluation.scoring import score
from common.config import from_dict
from common.geometry import Pose2D
from sim.oracle import ground_truth
from sim.scene import Scene


@dataclass(frozen=True)
class Det:
    location: Pose2D


@pytest.fixture(scope="module")
def world():
    scene = from_dict(Scene, {
        "name": "score_fixture",
        "tables": [{"id": "t", "x_m": 0.0, "y_m": 0.0, "length_m": 1.8, "width_m": 0.8, "height_m": 0.74}],
        # Pushed in under the back edge, centred: splits the back into two short free stretches.
        "chairs": [{"id": "c", "x_m": 0.0, "y_m": 0.42, "yaw_deg": -90.0}],
    })
    return scene, ground_truth(scene), scene.solids()


def test_oracle_seats_score_perfectly(world):
    scene, truth, solids = world
    s = score([Det(seat.location) for seat in truth.seats], truth, solids)
    assert s.tp == len(truth.seats) > 0 and s.fp == 0 and s.fn == 0 and s.duplicates == 0
    assert s.precision == 1.0 and s.recall == 1.0


def test_no_detections_are_all_false_negatives_and_blocked_stretches_true_negatives(world):
    scene, truth, solids = world
    s = score([], truth, solids)
    assert s.tp == 0 and s.fn == len(truth.seats)
    back = next(e for st in truth.structures for e in st.edges if e.side == "back")
    chair_blocked = [b for b in back.blocked if any(n.startswith("c:") for n in b.blockers)]
    assert chair_blocked and s.tn >= len(chair_blocked)


def test_detection_on_the_chair_is_a_false_positive_and_spoils_the_true_negative(world):
    scene, truth, solids = world
    base = score([], truth, solids)
    on_chair = Det(Pose2D(0.0, 0.4, -math.pi / 2))   # back edge, heading under the table (-y)
    s = score([on_chair], truth, solids)
    assert s.fp == 1 and "blocked by c:" in s.labels[0].reason
    assert s.tn == base.tn - 1


def test_off_edge_and_wrong_heading_are_false_positives(world):
    scene, truth, solids = world
    seat = truth.seats[0]
    far = Det(seat.location.advanced(-0.3))
    turned = Det(Pose2D(seat.location.x_m, seat.location.y_m, seat.location.yaw_rad + math.radians(15)))
    s = score([far, turned], truth, solids)
    assert [l.reason for l in s.labels] == ["off_edge", "off_edge"] and s.fp == 2


def test_second_detection_of_one_seat_is_a_duplicate(world):
    scene, truth, solids = world
    front = [seat for seat in truth.seats if seat.side == "front"]
    # Seat 0 sits at the edge's start (the left leg); 5 cm toward the middle still overlaps its box.
    near = Det(front[0].location)
    again = Det(Pose2D(front[0].location.x_m + 0.05 * math.cos(front[0].location.yaw_rad - math.pi / 2),
                       front[0].location.y_m + 0.05 * math.sin(front[0].location.yaw_rad - math.pi / 2),
                       front[0].location.yaw_rad))
    s = score([near, again], truth, solids)
    assert s.tp == 1 and s.duplicates == 1 and s.fp == 0


def test_true_positive_at_the_end_of_a_free_interval_leaves_the_blocked_stretch_beside_it_a_true_negative():
    # A long table with a chair pushed in off-centre at the back: the back edge is one stretch
    # blocked by the chair, then a free interval. A detection exactly at the free interval's end
    # is free in the true geometry, so it must not void the chair's true negative.
    scene = from_dict(Scene, {
        "name": "tn_fixture",
        "tables": [{"id": "t", "x_m": 0.0, "y_m": 0.0, "length_m": 3.0, "width_m": 0.8, "height_m": 0.74}],
        "chairs": [{"id": "c", "x_m": 0.75, "y_m": 0.42, "yaw_deg": -90.0}],
    })
    truth, solids = ground_truth(scene), scene.solids()
    back = next(e for e in truth.structures[0].edges if e.side == "back")
    chair = [b for b in back.blocked if any(n.startswith("c:") for n in b.blockers)]
    assert len(back.free) == 1 and len(chair) == 1
    free = back.free[0]
    end = free.start_m if abs(free.start_m - chair[0].end_m) < abs(free.end_m - chair[0].start_m) else free.end_m
    base = score([], truth, solids)
    s = score([Det(back.location_at(end))], truth, solids)
    assert s.tp == 1 and s.fp == 0 and s.tn == base.tn
    # A detection on the chair does void it.
    on_chair = score([Det(back.location_at((chair[0].start_m + chair[0].end_m) / 2))], truth, solids)
    assert on_chair.fp == 1 and on_chair.tn == base.tn - 1


@dataclass(frozen=True)
class FloorDet:
    location: Pose2D
    floor_clear: bool | None


def test_floor_space_is_judged_beside_the_counts_not_in_them():
    """A chair pulled out in front of the free front stretch blocks the ADA clear floor space there:
    a detection in front of it is still a true positive (the seat is its box), and carries the
    oracle's flag, blocked; one further along the edge is clear. floor_agreement compares the flags
    with perception's."""
    from assist.evaluation.scoring import floor_agreement
    scene = from_dict(Scene, {
        "name": "floor_fixture",
        "tables": [{"id": "t", "x_m": 0.0, "y_m": 0.0, "length_m": 3.0, "width_m": 0.8, "height_m": 0.74}],
        # Pulled out 0.5 m in front of the front edge (y = -0.4) at x = -0.9, facing the table.
        "chairs": [{"id": "c", "x_m": -0.9, "y_m": -0.9, "yaw_deg": 90.0}],
    })
    truth, solids = ground_truth(scene), scene.solids()
    front = next(e for e in truth.structures[0].edges if e.side == "front")
    (free,) = front.free
    blocked_loc = front.location_at(free.start_m + 0.1)   # in front of the chair (x = -1.0)
    clear_loc = front.location_at(free.end_m - 0.1)       # at x = +1.0
    assert abs(blocked_loc.x_m + 0.9) < 0.3 and abs(clear_loc.x_m - 0.9) < 0.3
    dets = [FloorDet(blocked_loc, False), FloorDet(clear_loc, False)]
    s = score(dets, truth, solids)
    assert s.tp == 2 and s.fp == 0
    assert [l.floor_clear_truth for l in s.labels] == [False, True]
    f = floor_agreement(dets, s.labels)
    assert f == {"tp_floor_blocked_truth": 1, "tp_floor_blocked": 2, "agree": 1, "missed_block": 0,
                 "extra_block": 1, "unseen": 0}
    # Perception calling the blocked one clear is the unsafe disagreement; an unseen floor is apart.
    dets = [FloorDet(blocked_loc, True), FloorDet(clear_loc, None)]
    f = floor_agreement(dets, score(dets, truth, solids).labels)
    assert f["missed_block"] == 1 and f["unseen"] == 1 and f["agree"] == 0 and f["tp_floor_blocked"] == 0


def test_false_positives_carry_no_floor_verdict(world):
    scene, truth, solids = world
    s = score([Det(Pose2D(0.0, 0.4, -math.pi / 2))], truth, solids)   # on the pushed-in chair
    assert s.labels[0].verdict == "fp" and s.labels[0].floor_clear_truth is None
