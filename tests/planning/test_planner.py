import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from common.geometry import Pose2D
from planning.errors import GoalInCollision, NoPathFound, PoseOutsideMap, StartInCollision
from planning.planner import plan_docking
from planning.reeds_shepp import make_space, se2
from planning.validity import StateValidity
from planning_helpers import CFG, CHAIR, box, brute_valid, dining_scene, front_dock, grid_of
from test_timing import assert_within_limits

FREE = StateValidity(grid_of([], bounds=(0.0, 0.0, 10.0, 10.0)), CHAIR)


def _rs_distance(a: Pose2D, b: Pose2D, rho=CFG.search.turning_radius_m):
    sp = make_space("rs", rho, (-20, -20, 20, 20))
    return sp.distance(se2(sp, a), se2(sp, b))


def _assert_plan_sound(plan, validity, grid, dock):
    tr = plan.trajectory
    assert np.allclose(tr.poses[-1], dock.as_tuple(), atol=1e-9)
    assert np.allclose(tr.poses[0], plan.start.as_tuple(), atol=1e-9)
    assert all(validity.is_valid(*p) for p in tr.poses.tolist())
    for p in tr.poses[:: max(1, len(tr.poses) // 25)].tolist():      # an independent check on a subset
        assert brute_valid(grid, CHAIR, *p)
    assert_within_limits(tr, CFG.timing)
    assert tr.pieces[-1].kind == "approach"


@pytest.mark.parametrize("start, staging", [
    (Pose2D(2.0, 2.0, 0.0), Pose2D(5.0, 4.0, math.pi / 2)),
    (Pose2D(5.0, 5.0, math.pi), Pose2D(5.5, 5.0, 0.0)),          # turn round
    (Pose2D(3.0, 3.0, 0.0), Pose2D(3.0, 4.0, 0.0)),              # sideways shift
    (Pose2D(6.0, 2.0, 2.0), Pose2D(2.5, 6.0, -1.0)),
])
def test_free_space_path_is_the_optimal_reeds_shepp_curve(start, staging):
    cfg = dataclasses.replace(CFG, cost=dataclasses.replace(CFG.cost, reverse_weight=0.0, cusp_penalty_m=0.0),
                              search=dataclasses.replace(CFG.search, approach_joins_m=()))
    dock = staging.advanced(CHAIR.staging_distance_m)
    plan = plan_docking(FREE, start, dock, staging, cfg)
    to_staging = plan.path.s_m[plan.path.approach_index]
    optimal = _rs_distance(start, staging)
    assert to_staging <= optimal * 1.01 + 1e-9
    assert plan.path.length_m == pytest.approx(to_staging + CHAIR.staging_distance_m)


@pytest.mark.parametrize("start, staging", [
    (Pose2D(2.0, 2.0, 0.0), Pose2D(5.0, 4.0, math.pi / 2)),
    (Pose2D(3.0, 3.0, 0.0), Pose2D(3.0, 4.0, 0.0)),              # sideways shift
    (Pose2D(4.0, 3.0, math.pi / 2), Pose2D(4.3, 3.6, math.pi / 2)),  # close, a little to the side
])
def test_a_path_may_join_the_approach_past_the_staging_pose(start, staging):
    """With join points, the path is the shortest over joining at the staging pose or at each join point,
    and its final approach is the straight line from where it joins."""
    joins = (0.2, 0.4)
    cfg = dataclasses.replace(CFG, cost=dataclasses.replace(CFG.cost, reverse_weight=0.0, cusp_penalty_m=0.0),
                              search=dataclasses.replace(CFG.search, approach_joins_m=joins))
    span = CHAIR.staging_distance_m
    dock = staging.advanced(span)
    plan = plan_docking(FREE, start, dock, staging, cfg)
    options = {0.0: _rs_distance(start, staging) + span}
    options.update({j: _rs_distance(start, staging.advanced(j)) + span - j for j in joins})
    assert plan.path.length_m <= min(options.values()) * 1.01 + 1e-9
    a = plan.path.poses[plan.path.approach_index]
    rel = Pose2D(*a).relative_to(staging)
    assert min(abs(rel.x_m - j) for j in options) < 1e-6 and abs(rel.y_m) < 1e-6
    tail = plan.path.poses[plan.path.approach_index:]
    assert np.allclose(tail[:, 2], staging.yaw_rad, atol=1e-6)      # straight on toward the dock


def test_free_space_search_alone_is_near_optimal():
    """With direct curves off, OMPL plus simplification must still find (close to) the optimal curve."""
    cfg = dataclasses.replace(CFG, search=dataclasses.replace(CFG.search, direct_first=False),
                              cost=dataclasses.replace(CFG.cost, reverse_weight=0.0, cusp_penalty_m=0.0))
    start, staging = Pose2D(2.0, 2.0, 0.0), Pose2D(6.0, 5.0, math.pi / 2)
    plan = plan_docking(FREE, start, staging.advanced(0.8), staging, cfg)
    assert plan.planner.startswith(CFG.search.planner)
    assert plan.path.s_m[plan.path.approach_index] <= _rs_distance(start, staging) * 1.01


def test_default_cost_prefers_forward_docking():
    start, staging = Pose2D(3.0, 3.0, 0.0), Pose2D(3.0, 4.0, 0.0)   # shortest curve: two cusps, reversing
    plan = plan_docking(FREE, start, staging.advanced(0.8), staging, CFG)
    c = CFG.cost
    rs_cost = plan.cost  # the chosen one is no more costly than the pure Reeds-Shepp curve
    from planning.reeds_shepp import assemble, sample_curve
    sp = make_space("rs", CFG.search.turning_radius_m, FREE.bounds)
    rs = assemble([sample_curve(sp, start, staging, 0.025, 0.5), sample_curve(sp, staging, staging.advanced(0.8), 0.025, 0.5)], 1, "")
    assert rs.cusps == 2
    assert rs_cost <= rs.cost(c.reverse_weight, c.cusp_penalty_m)
    assert plan.path.cusps < rs.cusps


def test_dining_table_queries_from_random_starts():
    scene = dining_scene()
    from assist.evaluation.exact_map import scene_grid
    dock, staging = front_dock()
    rng = np.random.default_rng(3)
    starts = []
    grid = scene_grid(scene, CFG, (dock, staging))
    v = StateValidity(grid, CHAIR)
    while len(starts) < 6:
        a, r = rng.uniform(-math.pi, math.pi), rng.uniform(2.0, 3.0)
        p = Pose2D(dock.x_m + r * math.cos(a), dock.y_m + r * math.sin(a), rng.uniform(-math.pi, math.pi))
        if v.is_valid(*p.as_tuple()):
            starts.append(p)
    planners = set()
    for s in starts:
        plan = plan_docking(v, s, dock, staging, CFG)
        _assert_plan_sound(plan, v, grid, dock)
        planners.add(plan.planner.split("+")[0])
    assert planners  # at least one source recorded


def test_blocked_direct_curve_falls_back_to_search():
    wall = box(4.0, 4.0, 0.1, 4.0, z1=2.0, label="wall")          # between start and goal, with gaps at both ends
    grid = grid_of([wall], bounds=(0.0, 0.0, 8.0, 8.0))
    v = StateValidity(grid, CHAIR)
    start, staging = Pose2D(2.0, 4.0, 0.0), Pose2D(6.0, 4.0, 0.0)
    plan = plan_docking(v, start, staging.advanced(0.8), staging, CFG)
    assert not plan.planner.startswith("direct")
    _assert_plan_sound(plan, v, grid, staging.advanced(0.8))


def test_typed_failures_say_what_is_in_the_way():
    leg = box(3.0, 3.0, 0.06, 0.06, z1=0.7, label="table leg")
    v = StateValidity(grid_of([leg]), CHAIR)
    free = Pose2D(1.5, 1.5, 0.0)
    with pytest.raises(StartInCollision, match="table leg"):
        plan_docking(v, Pose2D(3.0, 3.0, 0.0), Pose2D(5.0, 5.0, 0.0), Pose2D(4.2, 5.0, 0.0), CFG)
    with pytest.raises(GoalInCollision, match="dock pose.*table leg"):
        plan_docking(v, free, Pose2D(3.0, 3.0, 0.0), Pose2D(2.2, 3.0, 0.0), CFG)
    with pytest.raises(GoalInCollision, match="final approach.*table leg"):
        plan_docking(v, free, Pose2D(4.2, 3.0, 0.0), Pose2D(2.0, 3.0, 0.0), CFG)   # the leg sits on the approach line
    with pytest.raises(PoseOutsideMap, match="dock"):
        plan_docking(v, free, Pose2D(50.0, 3.0, 0.0), Pose2D(49.2, 3.0, 0.0), CFG)


def test_enclosed_goal_is_reported_without_searching():
    walls = [box(4.0, 2.5, 2.2, 0.1, z1=2.0), box(4.0, 5.5, 2.2, 0.1, z1=2.0),
             box(3.0, 4.0, 0.1, 3.1, z1=2.0), box(5.0, 4.0, 0.1, 3.1, z1=2.0)]
    v = StateValidity(grid_of(walls), CHAIR)
    staging = Pose2D(4.0, 3.5, math.pi / 2)
    with pytest.raises(NoPathFound, match="separate free regions") as e:
        plan_docking(v, Pose2D(1.5, 1.5, 0.0), staging.advanced(0.8), staging, CFG)
    assert e.value.goal == staging


def test_too_narrow_gap_ends_in_no_path_within_the_budget():
    # A wall across the map with a 0.62 m gap (0.60 m of free cells): wider than the disc inscribed in
    # the chair's base (so connectivity cannot rule it out), narrower than the chair (0.64 m).
    walls = [box(4.0, 1.845, 0.1, 3.69, z1=2.0), box(4.0, 6.155, 0.1, 3.69, z1=2.0)]
    grid = grid_of(walls)
    v = StateValidity(grid, CHAIR)
    cfg = dataclasses.replace(CFG, search=dataclasses.replace(CFG.search, time_budget_s=0.3))
    start, staging = Pose2D(2.0, 4.0, math.pi / 2), Pose2D(6.0, 4.0, -math.pi / 2)
    assert not v.surely_disconnected(start, staging)
    with pytest.raises(NoPathFound, match="budget"):
        plan_docking(v, start, staging.advanced(0.8), staging, cfg)


def test_start_on_the_approach_line_drives_straight_in():
    dock, staging = Pose2D(5.0, 5.0, 0.0), Pose2D(4.2, 5.0, 0.0)
    plan = plan_docking(FREE, Pose2D(4.5, 5.01, 0.02), dock, staging, CFG)
    assert plan.planner == "direct-approach"
    assert plan.path.cusps == 0 and plan.path.length_m < 0.55
    assert [p.kind for p in plan.trajectory.pieces] == ["approach"]


@settings(max_examples=12, deadline=None)
@given(seed=st.integers(0, 10_000))
def test_random_maps_and_queries_keep_the_invariants(seed):
    rng = np.random.default_rng(seed)
    obs = [box(*rng.uniform(1.5, 6.5, 2), *rng.uniform(0.05, 1.0, 2), rng.uniform(0, math.pi),
               z0=float(rng.choice([0.0, 0.71])), z1=0.74 + float(rng.uniform(0, 0.5)), label=f"b{k}") for k in range(6)]
    grid = grid_of(obs)
    v = StateValidity(grid, CHAIR)
    poses = []
    while len(poses) < 2:
        p = Pose2D(*rng.uniform(v.bounds[0], v.bounds[2], 2), rng.uniform(-math.pi, math.pi))
        if v.is_valid(*p.as_tuple()):
            poses.append(p)
    start, staging = poses
    dock = staging.advanced(CHAIR.staging_distance_m)
    cfg = dataclasses.replace(CFG, search=dataclasses.replace(CFG.search, time_budget_s=0.3))
    try:
        plan = plan_docking(v, start, dock, staging, cfg)
    except (GoalInCollision, PoseOutsideMap, NoPathFound) as e:
        assert str(e)          # a typed failure with a message; the dock may be blocked or off the map
        return
    _assert_plan_sound(plan, v, grid, dock)
    assert plan.path.cusps == len(plan.path.cusp_indices) and plan.path.reverse_length_m <= plan.path.length_m
