"""Ray evidence in the 2.5-D map (planning/free_space.py, OccupancyGrid.with_rays): what a ray clears,
what it leaves alone, how fast a body that moved away is cleared, and what stays unknown."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from common.errors import InputError
from common.geometry import Pose2D, oriented_box_corners
from planning.errors import PlanningError
from planning.free_space import frames_to_clear, trace_rays
from planning.occupancy import LAYERS, OccupancyGrid
from planning.straight import plan_straight
from planning.validity import StateValidity
from planning_helpers import CFG, CHAIR

GRID = CFG.grid
BOUNDS = (0.0, 0.0, 6.0, 6.0)


def cell_of(g: OccupancyGrid, x: float, y: float) -> tuple[int, int]:
    return int((y - g.origin_y_m) / g.resolution_m), int((x - g.origin_x_m) / g.resolution_m)


def wall_points(x: float, y0: float, y1: float, z0: float, z1: float, step: float = 0.01) -> np.ndarray:
    """Points on a vertical face x = const, y in [y0, y1], z in [z0, z1]."""
    yy, zz = np.meshgrid(np.arange(y0, y1, step), np.arange(z0, z1, step))
    return np.c_[np.full(yy.size, x), yy.ravel(), zz.ravel()]


def rays_to(origin, ends) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    E = np.asarray(ends, float)
    return np.broadcast_to(np.asarray(origin, float), E.shape), E, np.ones(len(E), bool)


def test_a_body_that_walked_away_is_cleared_after_the_configured_frames():
    """A person (a face of points from the floor up, 2 m ahead) seen for a while, then gone: the rays now
    go past where they stood to a wall behind. Their cells clear after exactly frames_to_clear frames."""
    origin = (0.5, 3.0, 1.3)
    person = wall_points(2.5, 2.8, 3.2, 0.05, 1.45)
    # Behind them now: a wall at 4.5 m (hits) and the floor from 2.7 m on (returns that are no obstacle).
    wall = wall_points(4.5, 2.0, 4.0, 0.05, 1.45)
    yy, xx = np.meshgrid(np.arange(2.6, 3.4, 0.01), np.arange(2.7, 4.5, 0.01))
    floor = np.c_[xx.ravel(), yy.ravel(), np.zeros(xx.size)]
    behind = (np.broadcast_to(origin, (len(wall) + len(floor), 3)), np.vstack([wall, floor]),
              np.r_[np.ones(len(wall), bool), np.zeros(len(floor), bool)])
    g = OccupancyGrid.unseen(BOUNDS, GRID)
    for _ in range(3):
        g = g.with_rays(*rays_to(origin, person))
    i, j = cell_of(g, 2.505, 3.0)
    assert g.evidence("low")[i, j] and g.evidence("high")[i, j]
    n = frames_to_clear(GRID)
    assert n == 5
    for k in range(1, n + 1):
        g = g.with_rays(*behind)
        gone = not g.evidence("low")[i, j] and not g.evidence("high")[i, j]
        assert gone == (k == n), f"frame {k}"
    assert not g.occupied("low")[i, j] and not g.unknown("low")[i, j]   # free and known now
    k, l = cell_of(g, 4.505, 3.0)
    assert g.evidence("low")[k, l]                                       # what the rays hit now


def test_what_no_ray_reached_stays_unknown_and_blocks_the_planner():
    g = OccupancyGrid.unseen(BOUNDS, GRID).with_rays(*rays_to((0.5, 3.0, 1.3), wall_points(4.0, 2.5, 3.5, 0.05, 1.4)))
    for layer in LAYERS:
        assert g.unknown(layer)[cell_of(g, 5.0, 3.0)]     # behind the wall
        assert g.unknown(layer)[cell_of(g, 2.0, 5.5)]     # off to the side, no ray
        assert g.unknown(layer)[cell_of(g, 0.2, 3.0)]     # behind the origin
        assert g.occupied(layer)[cell_of(g, 2.0, 5.5)]
    assert not g.unknown("low")[cell_of(g, 3.5, 3.0)] and not g.occupied("low")[cell_of(g, 3.5, 3.0)]
    # With the switch on, unknown is free again (the map before issue #16) and the evidence is as it was.
    free = dataclasses.replace(g, config=dataclasses.replace(GRID, unknown_is_free=True))
    assert not free.occupied("low")[cell_of(g, 2.0, 5.5)]
    assert np.array_equal(free.occupied("low"), g.evidence("low"))


def test_a_ray_above_the_low_band_neither_clears_nor_sees_the_low_layer():
    low_box = wall_points(3.0, 2.9, 3.1, 0.05, 0.4)
    g = OccupancyGrid.unseen(BOUNDS, GRID).with_points(low_box).with_points(low_box)
    i, j = cell_of(g, 3.005, 3.0)
    assert g.evidence("low")[i, j]
    # Level rays at 0.9 m (HIGH band) over the box, from x = 1 to a wall at x = 5, many frames.
    ends = np.c_[np.full(21, 5.0), np.linspace(2.9, 3.1, 21), np.full(21, 0.9)]
    for _ in range(2 * frames_to_clear(GRID)):
        g = g.with_rays(np.c_[np.ones(21), ends[:, 1], ends[:, 2]], ends, np.ones(21, bool))
    assert g.evidence("low")[i, j]                         # the box stays
    assert g.unknown("low")[cell_of(g, 4.0, 3.0)]          # and the low layer under the rays is not seen
    assert not g.unknown("high")[cell_of(g, 4.0, 3.0)]     # the high layer they crossed is


def level_rays(z: float, n: int = 9, y0: float = 2.95, y1: float = 3.05):
    """n level rays at height z from x = 1 to a wall at x = 5 (hits there), across y0..y1."""
    y = np.linspace(y0, y1, n)
    return np.c_[np.ones(n), y, np.full(n, z)], np.c_[np.full(n, 5.0), y, np.full(n, z)], np.ones(n, bool)


def test_a_ray_over_a_top_or_under_a_seat_leaves_it_but_one_through_it_clears_it():
    """The 2.5-D rule: a ray clears a cell only where it passes through the heights seen solid there (the
    spread of the Kinect's noise on a horizontal surface, here 1 cm), not over it, under it, or grazing it."""
    rng = np.random.default_rng(0)
    top = np.c_[rng.uniform(2.9, 3.1, (800, 2)), rng.normal(0.74, 0.01, 800)]     # HIGH, 0.74 m
    seat = np.c_[rng.uniform(2.9, 3.1, (800, 2)), rng.normal(0.45, 0.01, 800)]    # LOW, 0.45 m
    g = OccupancyGrid.unseen(BOUNDS, GRID).with_points(np.vstack([top, seat]))
    i, j = cell_of(g, 3.0, 3.0)
    zhi_top = float(g.high_hit_z_m[i, j, 1])
    for z in (0.9, 0.2, zhi_top + 0.005):   # over both, under both, grazing over the top's highest hit
        h = g
        for _ in range(2 * frames_to_clear(GRID)):
            h = h.with_rays(*level_rays(z))
        assert h.evidence("high")[i, j] and h.evidence("low")[i, j], z
    # Through the middle of what was seen in the cell: the surfaces have gone.
    mid = {layer: float(getattr(g, f"{layer}_hit_z_m")[i, j].mean()) for layer in LAYERS}
    h = g
    for _ in range(frames_to_clear(GRID)):
        h = h.with_rays(*level_rays(mid["high"])).with_rays(*level_rays(mid["low"]))
    assert not h.evidence("high")[i, j] and not h.evidence("low")[i, j]


def test_a_cell_next_to_a_hit_is_not_cleared_by_the_same_frame():
    """Two neighbouring cells hold a leg (A) and the edge of it (B). Rays pass through B while A is hit in
    the same frame: B stays. Without the hit in A, B is cleared like any other cell."""
    a_pts = wall_points(3.01, 2.99, 3.01, 0.05, 0.6, step=0.005)
    b_pts = wall_points(3.035, 2.99, 3.01, 0.05, 0.6, step=0.005)
    g = OccupancyGrid.unseen(BOUNDS, GRID).with_points(np.vstack([a_pts, b_pts]))
    b = cell_of(g, 3.035, 3.0)
    through_b = (np.array([[3.035, 1.0, 0.3]]), np.array([[3.035, 5.0, 0.3]]), np.ones(1, bool))  # along y, past B
    with_leg = (np.vstack([through_b[0], np.tile([1.0, 3.0, 0.3], (len(a_pts), 1))]),
                np.vstack([through_b[1], a_pts]), np.ones(1 + len(a_pts), bool))
    h, k = g, g
    for _ in range(2 * frames_to_clear(GRID)):
        h, k = h.with_rays(*with_leg), k.with_rays(*through_b)
    assert h.evidence("low")[b]
    assert not k.evidence("low")[b]
    off = dataclasses.replace(g, config=dataclasses.replace(GRID, hit_protects_cells=0))
    for _ in range(frames_to_clear(GRID)):
        off = off.with_rays(*with_leg)
    assert not off.evidence("low")[b]


def test_a_hit_rays_own_end_cell_is_not_cleared_by_it_and_a_free_ray_clears_its_end_cell():
    g = OccupancyGrid.unseen(BOUNDS, GRID).with_points(np.c_[np.full(6, 3.01), np.full(6, 3.01), np.linspace(0.1, 0.5, 6)])
    i, j = cell_of(g, 3.01, 3.01)
    one = (np.array([[1.01, 3.01, 0.3]]), np.array([[3.01, 3.01, 0.3]]))
    h = g
    for _ in range(2 * frames_to_clear(GRID)):
        h = h.with_rays(*one, np.array([True]), points=np.zeros((0, 3)))
    assert h.evidence("low")[i, j]
    for _ in range(frames_to_clear(GRID)):
        g = g.with_rays(*one, np.array([False]))
    assert not g.evidence("low")[i, j]


def test_the_validity_refuses_backing_into_space_no_ray_has_seen():
    """The chair stands at (2, 3) facing +x; a mast camera 0.3 m behind the axle and 1.3 m up sees the floor
    ahead only. Its own footprint is known free. Ahead is free, behind unknown: a pose 0.3 m back is refused
    and a straight reverse plan fails, while the same reverse is accepted with unknown_is_free."""
    here = Pose2D(2.0, 3.0, 0.0)
    A, D = np.meshgrid(np.radians(np.linspace(-28, 28, 113)), np.linspace(1.0, 3.5, 60))
    ends = np.c_[1.7 + (D * np.cos(A)).ravel(), 3.0 + (D * np.sin(A)).ravel(), np.zeros(A.size)]
    seen = OccupancyGrid.unseen(BOUNDS, GRID).with_rays((1.7, 3.0, 1.3), ends, np.zeros(len(ends), bool))
    footprint = oriented_box_corners((here.x_m, here.y_m), 0.0, CHAIR.length_m, 2 * CHAIR.half_width_m)
    g = seen.with_known_free([footprint])
    v = StateValidity(g, CHAIR)
    assert v.is_valid_pose(here)
    assert v.is_valid_pose(here.advanced(0.3))
    assert not v.is_valid_pose(here.advanced(-0.3))
    assert any(c.label == "unknown" for c in v.contacts(*here.advanced(-0.3).as_tuple()))
    with pytest.raises(PlanningError):
        plan_straight(v, here, here.advanced(-0.5), CFG)
    free = StateValidity(dataclasses.replace(g, config=dataclasses.replace(GRID, unknown_is_free=True)), CHAIR)
    assert free.is_valid_pose(here.advanced(-0.3))
    plan_straight(free, here, here.advanced(-0.5), CFG)
    # Without the exception the chair cannot even stand where it stands: the camera never sees its footprint.
    assert not StateValidity(seen, CHAIR).is_valid_pose(here)


def test_the_knee_space_exception_lets_the_knees_under_a_top_the_camera_cannot_see_under():
    """A table top (HIGH) seen from above, the floor under it never seen: the dock pose (knees and footrest
    under the top) is refused until the knee box is known free in the LOW layer, and the HIGH layer keeps
    the top (the torso still may not go under it)."""
    rng = np.random.default_rng(2)
    top = np.c_[rng.uniform(3.0, 3.8, 20000), rng.uniform(2.0, 4.0, 20000), np.full(20000, 0.74)]
    origin = np.array([1.0, 3.0, 1.3])
    g = OccupancyGrid.unseen(BOUNDS, GRID)
    floor = np.c_[rng.uniform(1.6, 3.1, 20000), rng.uniform(2.0, 4.0, 20000), np.zeros(20000)]   # to just under the edge
    g = g.with_rays(origin, np.vstack([top, floor]), np.r_[np.ones(len(top), bool), np.zeros(len(floor), bool)])
    dock = Pose2D(3.0 + CHAIR.dock_insertion_m - CHAIR.front_m, 3.0, 0.0)
    g = g.with_known_free([oriented_box_corners((dock.x_m, dock.y_m), 0.0, CHAIR.length_m, 2 * CHAIR.half_width_m)
                           + np.array([[-0.01, 0.0]])], ("high",))     # the chair's own HIGH space in front of the edge
    knee = np.array([[3.0, 3.381], [3.0, 2.619], [3.4826, 2.619], [3.4826, 3.381]])
    assert not StateValidity(g, CHAIR).is_valid_pose(dock)
    g2 = g.with_known_free([knee], ("low",))
    assert StateValidity(g2, CHAIR).is_valid_pose(dock)
    assert g2.evidence("high")[cell_of(g2, 3.2, 3.0)] and g2.occupied("high")[cell_of(g2, 3.2, 3.0)]
    assert not StateValidity(g2, CHAIR).is_valid_pose(dock.advanced(0.3))   # the torso would reach the top


def test_bad_rays_say_what_is_wrong():
    g = OccupancyGrid.unseen(BOUNDS, GRID)
    with pytest.raises(InputError, match=r"\(N,3\)"):
        g.with_rays(np.zeros((2, 3)), np.zeros((2, 2)), np.ones(2, bool))
    with pytest.raises(InputError, match="origins"):
        g.with_rays(np.zeros((3, 3)), np.zeros((2, 3)), np.ones(2, bool))
    with pytest.raises(InputError, match="bool"):
        g.with_rays(np.zeros(3), np.zeros((2, 3)), np.ones(2))
    with pytest.raises(InputError, match="NaN"):
        g.with_rays(np.zeros(3), np.array([[1.0, np.nan, 0.0]]), np.ones(1, bool))
    with pytest.raises(InputError, match="layers"):
        g.with_known_free([np.array([[0, 0], [1, 0], [1, 1]])], ("middle",))
    with pytest.raises(InputError, match="convex"):
        g.with_known_free([np.array([[0, 0], [2, 0], [1, 0.2], [2, 2], [0, 2]])])


# ---------------------------------------------------------------------------------------------- properties
def segment_touches_square(p0, p1, cx, cy, h) -> bool:
    """Does the 2-D segment p0-p1 meet the closed square of half-side h at (cx, cy)? (Liang-Barsky)"""
    t0, t1 = 0.0, 1.0
    for k, c in ((0, cx), (1, cy)):
        d = p1[k] - p0[k]
        lo, hi = c - h - p0[k], c + h - p0[k]
        if abs(d) < 1e-12:
            if lo > 1e-9 or hi < -1e-9:
                return False
            continue
        a, b = sorted((lo / d, hi / d))
        t0, t1 = max(t0, a), min(t1, b)
    return t0 <= t1 + 1e-9


ray_sets = st.lists(st.tuples(st.floats(0.2, 1.8), st.floats(0.2, 1.8), st.floats(0.0, 1.6),
                              st.floats(0.2, 1.8), st.floats(0.2, 1.8), st.floats(-0.1, 1.6), st.booleans()),
                    min_size=1, max_size=12)


def small_grid(seed: int) -> OccupancyGrid:
    """A 2 x 2 m map with random points seen in earlier frames (so there is evidence to clear)."""
    rng = np.random.default_rng(seed)
    g = OccupancyGrid.unseen((0.0, 0.0, 2.0, 2.0), GRID)
    for _ in range(3):
        g = g.with_points(np.c_[rng.uniform(0, 2, (60, 2)), rng.uniform(0, 1.5, 60)])
    return g


@settings(max_examples=60, deadline=None)
@given(rays=ray_sets, seed=st.integers(0, 1000))
def test_rays_never_change_cells_they_do_not_cross(rays, seed):
    """Every cell a frame of rays changes (count, seen, hit heights) is one a ray's segment touches, or a
    hit ray's end cell; the exact segment-square test is the reference."""
    g = small_grid(seed)
    R = np.array(rays, dtype=float)
    O, E, H = R[:, 0:3], R[:, 3:6], R[:, 6].astype(bool)
    h = g.with_rays(O, E, H)
    half = g.resolution_m / 2
    for layer in LAYERS:
        changed = (getattr(g, f"{layer}_counts") != getattr(h, f"{layer}_counts")) \
            | (getattr(g, f"{layer}_seen") != getattr(h, f"{layer}_seen"))
        for i, j in zip(*np.nonzero(changed)):
            cx, cy = g.cell_center(i, j)
            ok = any(segment_touches_square(o[:2], e[:2], cx, cy, half) for o, e in zip(O, E))
            assert ok, (layer, i, j)
    assert h.points_used - g.points_used == int(sum(1 for e, hit in zip(E, H) if hit and GRID.floor_clearance_m <= e[2]
                                                     < GRID.head_height_m))


@settings(max_examples=60, deadline=None)
@given(frames=st.lists(st.tuples(ray_sets, st.integers(0, 1000)), min_size=1, max_size=6), seed=st.integers(0, 1000))
def test_the_three_states_stay_consistent_over_any_frames(frames, seed):
    """After any frames: counts within [0, max]; an occupied (evidence) cell is seen and holds its hit
    heights inside its layer's band; an unseen cell has no evidence; free, occupied and unknown split
    the cells exactly as occupied() reports them."""
    g = small_grid(seed)
    for rays, s in frames:
        R = np.array(rays, dtype=float)
        pts = np.c_[np.random.default_rng(s).uniform(0, 2, (10, 2)), np.random.default_rng(s + 1).uniform(0, 1.5, 10)]
        g = g.with_rays(R[:, 0:3], R[:, 3:6], R[:, 6].astype(bool), points=pts)
    for layer in LAYERS:
        c, seen = getattr(g, f"{layer}_counts"), getattr(g, f"{layer}_seen")
        lo, hi = g.band(layer)
        assert c.min() >= 0 and c.max() <= GRID.max_points_per_cell
        ev = g.evidence(layer)
        assert not (ev & ~seen).any()
        assert not (c[~seen] > 0).any()
        z = getattr(g, f"{layer}_hit_z_m")[c > 0]
        assert np.all(z[:, 0] >= lo - 1e-6) and np.all(z[:, 1] < hi + 1e-6) and np.all(z[:, 0] <= z[:, 1])
        free = seen & ~ev
        assert not (free & g.occupied(layer)).any()
        assert np.array_equal(g.occupied(layer), ev | (~seen & ~g.known_free(layer)))


@settings(max_examples=40, deadline=None)
@given(rays=ray_sets, seed=st.integers(0, 1000))
def test_a_frame_of_free_rays_only_takes_evidence_away_and_never_unsees(rays, seed):
    g = small_grid(seed)
    R = np.array(rays, dtype=float)
    h = g.with_rays(R[:, 0:3], R[:, 3:6], np.zeros(len(R), bool))
    for layer in LAYERS:
        assert np.all(getattr(h, f"{layer}_counts") <= getattr(g, f"{layer}_counts"))
        assert np.all(getattr(h, f"{layer}_seen") >= getattr(g, f"{layer}_seen"))


def test_tracing_samples_one_per_cell_on_the_major_axis_and_stays_on_the_ray():
    O = np.array([[0.0125, 0.0125, 0.5]])
    E = np.array([[1.0125, 0.5125, 0.5]])
    cell, z, dz = trace_rays(O, E, np.zeros(1, bool), 0.0, 0.0, 0.025, 80, 80, [(0.03, 0.66), (0.66, 1.5)])
    assert len(cell) == 41 and np.allclose(z, 0.5) and np.allclose(dz, 0.0)   # 40 cells along x, both ends
    i, j = np.divmod(cell, 80)
    assert np.array_equal(j, np.arange(41)) and np.all(np.abs(i - j / 2) <= 1)
    hit = trace_rays(O, E, np.ones(1, bool), 0.0, 0.0, 0.025, 80, 80, [(0.03, 0.66), (0.66, 1.5)])[0]
    assert len(hit) == 40 and (20 * 80 + 40) not in hit            # the hit's own cell is left out
    up = trace_rays(np.array([[0.5, 0.5, 0.0]]), np.array([[0.5, 0.5, 1.4]]), np.zeros(1, bool), 0.0, 0.0, 0.025,
                    80, 80, [(0.03, 0.66), (0.66, 1.5)])[0]
    assert {int(c) // 6400 for c in up} == {0, 1}                  # a vertical ray is seen in both layers
