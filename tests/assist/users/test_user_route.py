"""The way round the furniture a steering user takes (assist/users/route.py), on rooms of known geometry."""

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from assist.users.route import ADA_ROUTE_WIDTH_M, RouteMap, room_of, route_aim
from common.geometry import Pose2D

HALF_WIDTH = 0.32
BOUNDS = (-3.0, -3.0, 3.0, 3.0)


def box(x0, y0, x1, y1):
    return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], float)


def wall_with_gap(gap_m):
    """A wall along x = 0 from y = -3 to 3, 0.1 m thick, with a gap of `gap_m` centred on y = 0."""
    return [box(-0.05, -3.0, 0.05, -gap_m / 2), box(-0.05, gap_m / 2, 0.05, 3.0)]


def route_points(room, start, goal, lookahead=1.0, steps=200):
    """Follow the aim points from `start` (a step of 0.1 m toward each) until the goal is reached."""
    p, out = np.asarray(start, float), []
    for _ in range(steps):
        way = route_aim(room, Pose2D(p[0], p[1], 0.0), goal, lookahead)
        assert way is not None
        d = way[1] - p
        if np.hypot(*(np.asarray(goal) - p)) < 0.1:
            break
        p = p + 0.1 * d / max(np.hypot(*d), 1e-9)
        out.append(p.copy())
    return np.array(out)


def test_a_passage_narrower_than_the_ada_route_is_not_taken_a_wider_one_is():
    narrow = RouteMap.of_footprints(wall_with_gap(ADA_ROUTE_WIDTH_M - 0.15), HALF_WIDTH, (-3, -5, 3, 5))
    wide = RouteMap.of_footprints(wall_with_gap(ADA_ROUTE_WIDTH_M + 0.15), HALF_WIDTH, (-3, -5, 3, 5))
    start, goal = (-1.5, 0.0), (1.5, 0.0)
    d_wide, _ = route_aim(wide, Pose2D(*start, 0.0), goal, 1.0)
    assert d_wide < 3.3                                              # straight through the gap
    d_narrow, _ = route_aim(narrow, Pose2D(*start, 0.0), goal, 1.0)
    assert d_narrow > 2 * 3.0                                        # round an end of the wall
    path = route_points(narrow, start, goal, steps=400)
    crossing = path[np.argmin(np.abs(path[:, 0]))]
    assert abs(crossing[1]) > 3.0                                    # crossed x = 0 beyond the wall's end


def test_clear_line_sees_through_open_space_and_not_through_furniture():
    room = RouteMap.of_footprints([box(-0.5, -0.5, 0.5, 0.5)], HALF_WIDTH, BOUNDS)
    assert room.clear_line((-2.0, -2.0), (2.0, -2.0))
    assert not room.clear_line((-2.0, 0.0), (2.0, 0.0))
    # A chair close to the table (inside its own clearance) sees out into the open.
    assert room.clear_line((0.0, 0.7), (0.0, 2.5))
    assert not room.clear_line((0.0, 0.7), (0.0, -2.5))


def test_no_route_to_a_closed_room():
    walls = [box(0.9, 0.9, 2.1, 1.0), box(0.9, 2.0, 2.1, 2.1), box(0.9, 0.9, 1.0, 2.1), box(2.0, 0.9, 2.1, 2.1)]
    room = RouteMap.of_footprints(walls, HALF_WIDTH, BOUNDS)
    assert route_aim(room, Pose2D(-2.0, -2.0, 0.0), (1.5, 1.5), 1.0) is None


@settings(max_examples=40, deadline=None)
@given(st.floats(-1.5, 1.5), st.floats(-1.5, 1.5), st.floats(0.2, 1.0), st.floats(0.2, 1.0),
       st.floats(0, 2 * math.pi), st.floats(0, 2 * math.pi))
def test_the_route_is_never_shorter_than_the_straight_line_and_its_aim_is_in_sight(cx, cy, hx, hy, a0, a1):
    room = RouteMap.of_footprints([box(cx - hx, cy - hy, cx + hx, cy + hy)], HALF_WIDTH, (-4, -4, 4, 4))
    start = np.array([2.8 * math.cos(a0), 2.8 * math.sin(a0)])
    goal = np.array([2.8 * math.cos(a1), 2.8 * math.sin(a1)])
    way = route_aim(room, Pose2D(*start, 0.0), goal, 1.0)
    assert way is not None
    dist, aim = way
    assert dist >= float(np.hypot(*(goal - start))) - 2 * room.resolution_m
    assert np.hypot(*(aim - start)) <= 1.0 + 2 * room.resolution_m
    if np.hypot(*(aim - start)) > room.resolution_m:
        assert room.clear_line(start, aim)


def test_room_of_moves_the_furniture_into_the_users_frame_and_skips_what_hangs_overhead():
    class Solid:
        def __init__(self, fp, z_min):
            self._fp, self.z_min = fp, z_min

        def footprint(self):
            return self._fp

    table = Solid(box(1.0, -0.5, 2.0, 0.5), 0.0)
    shelf = Solid(box(-2.0, -0.5, -1.0, 0.5), 1.8)                   # above the seated user
    shifted = room_of([table, shelf], HALF_WIDTH, Pose2D(-1.0, 0.0, 0.0), (0.0, 0.0), 1.35)
    assert not np.isfinite(shifted.cost[shifted.cell((0.5, 0.0))])   # the table, moved 1 m toward -x
    assert shifted.cost[shifted.cell((1.5, 0.0))] == 1.0
    assert shifted.cost[shifted.cell((-2.5, 0.0))] == 1.0            # the shelf does not block the floor


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.floats(-4, 4), st.floats(-4, 4)), min_size=1, max_size=20))
def test_cells_of_many_points_are_the_cells_of_each(points):
    room = RouteMap.of_footprints([box(-0.5, -0.5, 0.5, 0.5)], HALF_WIDTH, BOUNDS)
    i, j = room.cells(np.array(points, float))
    assert list(zip(i.tolist(), j.tolist())) == [room.cell(p) for p in points]
