import math

import numpy as np
import pytest

from common.geometry import Pose2D
from planning.occupancy import OccupancyGrid
from planning.planner import plan_docking
from planning.replan import replan
from planning.validity import StateValidity
from planning_helpers import CFG, CHAIR, box, grid_of

BOUNDS = (0.0, 0.0, 9.0, 9.0)
START = Pose2D(1.5, 2.0, 0.0)
STAGING = Pose2D(6.0, 5.0, math.pi / 2)
DOCK = STAGING.advanced(CHAIR.staging_distance_m)


@pytest.fixture(scope="module")
def base():
    v = StateValidity(grid_of([], bounds=BOUNDS), CHAIR)
    return v, plan_docking(v, START, DOCK, STAGING, CFG)


def test_unchanged_map_keeps_the_plan(base):
    v, plan = base
    t = 0.4 * plan.trajectory.duration_s
    r = replan(v, plan, plan.trajectory.at_time(t).pose, t, CFG)
    assert r.kept and r.plan is plan and r.t_now_s == t


def test_small_dock_refinement_keeps_the_plan_and_a_large_one_replans(base):
    v, plan = base
    t = 0.3 * plan.trajectory.duration_s
    pose = plan.trajectory.at_time(t).pose
    near = Pose2D(DOCK.x_m + 0.01, DOCK.y_m, DOCK.yaw_rad + math.radians(1.0))
    assert replan(v, plan, pose, t, CFG, dock=near).kept
    far = Pose2D(DOCK.x_m + 0.15, DOCK.y_m, DOCK.yaw_rad)
    r = replan(v, plan, pose, t, CFG, dock=far)
    assert not r.kept and "moved" in r.reason and r.t_now_s == 0.0
    assert np.allclose(r.plan.trajectory.poses[-1], far.as_tuple())
    assert r.plan.staging == far.advanced(-CHAIR.staging_distance_m)
    assert np.allclose(r.plan.trajectory.poses[0], pose.as_tuple())


def test_new_obstacle_on_the_remaining_path_forces_a_new_plan(base):
    _, plan = base
    t = 0.2 * plan.trajectory.duration_s
    pose = plan.trajectory.at_time(t).pose
    ahead = plan.trajectory.at_time(0.6 * plan.trajectory.duration_s)
    # a chair-sized obstacle seen right on the path ahead (as a fresh cloud would show it)
    pts = np.array([[ahead.x_m + dx, ahead.y_m + dy, z] for dx in np.linspace(-0.1, 0.1, 9)
                    for dy in np.linspace(-0.1, 0.1, 9) for z in (0.2, 0.4)])
    grid = OccupancyGrid.from_points(pts, BOUNDS, CFG.grid)
    v2 = StateValidity(grid, CHAIR)
    r = replan(v2, plan, pose, t, CFG)
    assert not r.kept and "blocked" in r.reason
    assert all(v2.is_valid(*p) for p in r.plan.trajectory.poses.tolist())
    assert np.allclose(r.plan.trajectory.poses[-1], DOCK.as_tuple())


def test_chair_off_its_trajectory_gets_a_new_plan(base):
    v, plan = base
    t = 0.5 * plan.trajectory.duration_s
    ref = plan.trajectory.at_time(t)
    off = Pose2D(ref.x_m + 0.3, ref.y_m, ref.yaw_rad)
    r = replan(v, plan, off, t, CFG, v_mps=ref.v_mps)
    assert not r.kept and "off its trajectory" in r.reason
    assert np.allclose(r.plan.trajectory.poses[0], off.as_tuple())


def test_replanning_on_the_approach_drives_straight_in(base):
    v, plan = base
    on_line = STAGING.advanced(0.3)
    wall = box(6.0, 7.5, 3.0, 0.1, z1=2.0)                  # something new far from the approach
    v2 = StateValidity(grid_of([wall], bounds=BOUNDS), CHAIR)
    moved_dock = DOCK.advanced(0.1)                           # refined: 10 cm deeper
    r = replan(v2, plan, on_line, plan.trajectory.duration_s - 2.0, CFG, dock=moved_dock)
    assert not r.kept
    assert r.plan.planner == "direct-approach" and r.plan.path.cusps == 0
    assert r.plan.path.length_m == pytest.approx(0.8 - 0.3 + 0.1, abs=1e-6)
