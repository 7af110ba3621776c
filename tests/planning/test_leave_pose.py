"""Leaving a pose the map says the chair cannot stand on (StateValidity.without_footprint_at,
OccupancyGrid.cleared), as the episode's retreat does when noise cells graze the chair's footprint."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from common.geometry import Pose2D
from planning.errors import NoPathFound
from planning.occupancy import OccupancyGrid
from planning.straight import plan_straight
from planning.validity import StateValidity
from planning_helpers import CFG, CHAIR, box, brute_valid, grid_of

HERE = Pose2D(4.0, 4.0, 0.3)


def noisy_points_on(pose: Pose2D, rng, n_cells: int) -> np.ndarray:
    """Two points (enough to occupy a cell) in each of `n_cells` random cells under the chair's base."""
    base = next(p for p in CHAIR.parts if p.name == "base")
    u = rng.uniform(base.x0_m, base.x1_m, n_cells)
    v = rng.uniform(-base.half_width_m, base.half_width_m, n_cells)
    c, s = math.cos(pose.yaw_rad), math.sin(pose.yaw_rad)
    xy = np.c_[pose.x_m + c * u - s * v, pose.y_m + s * u + c * v]
    return np.repeat(np.c_[xy, np.full(n_cells, 0.2)], 2, axis=0)


def test_cells_under_the_chair_are_cleared_and_nothing_else():
    rng = np.random.default_rng(0)
    wall = box(HERE.advanced(-1.2).x_m, HERE.advanced(-1.2).y_m, 1.5, 0.1, HERE.yaw_rad + math.pi / 2)  # across, behind
    grid = grid_of([wall]).with_points(noisy_points_on(HERE, rng, 6))
    v = StateValidity(grid, CHAIR)
    assert not v.is_valid_pose(HERE)
    left = v.without_footprint_at(HERE)
    assert left.is_valid_pose(HERE) and brute_valid(left.grid, CHAIR, *HERE.as_tuple())
    # Only cells the chair touched went: the wall 1.2 m behind is still there, whole.
    gone = grid.occupied("low") & ~left.grid.occupied("low")
    assert gone.any() and np.array_equal(left.grid.occupied("high"), grid.occupied("high"))
    assert np.array_equal(left.grid.occupied("low") | gone, grid.occupied("low"))
    ii, jj = np.nonzero(gone)
    for i, j in zip(ii, jj):   # each cleared cell touches the chair's footprint at HERE
        single = OccupancyGrid.empty(grid.bounds, CFG.grid).with_points(np.array([[*grid.cell_center(i, j), 0.2]] * 2))
        assert not StateValidity(single, CHAIR).is_valid_pose(HERE)
    # Backing straight out works on the cleared map, until the wall: it still stops the chair.
    assert plan_straight(left, HERE, HERE.advanced(-0.3), CFG).duration_s > 0
    with pytest.raises(NoPathFound):
        plan_straight(left, HERE, HERE.advanced(-1.0), CFG)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(1, 12), yaw=st.floats(-math.pi, math.pi))
def test_a_pose_is_always_free_after_clearing_its_own_footprint(seed, n, yaw):
    rng = np.random.default_rng(seed)
    here = Pose2D(HERE.x_m, HERE.y_m, yaw)
    grid = OccupancyGrid.empty((0.0, 0.0, 8.0, 8.0), CFG.grid).with_points(noisy_points_on(here, rng, n))
    left = StateValidity(grid, CHAIR).without_footprint_at(here)
    assert left.is_valid_pose(here)
    assert left.grid.occupied("low").sum() <= grid.occupied("low").sum()
