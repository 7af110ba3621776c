"""Closed-loop docking episodes (assist/docking/episode.py) in the real simulator with the real planner.

Every episode here is a full run: PyBullet physics, the Kinect model and the perception pipeline
(or the exact oracle in its place), OMPL/Reeds-Shepp planning, Ruckig timing and Kanayama tracking
on odometry. Errors are judged in the true world against the oracle (assist/evaluation/truth_match.py), never
against what the chair believes.

Obstacles that appear mid-episode are placed where an unobstructed run of the same episode
(deterministic: same scene, start and seed) put the chair, so the scenarios follow from geometry,
not from tuned times.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from assist.runner import run_episode
from assist.stack import load_stack
from common.geometry import Pose2D, oriented_box_corners, polygons_overlap
from sim.oracle import ground_truth
from sim.scene import Chair, load_scene
from sim.solids import box_solid, cylinder_solid

STACK = load_stack()
EP = STACK.episode
CHAIR = STACK.chair


# ---------------------------------------------------------------------------------------------- helpers
def states(result) -> list[str]:
    return [e[1] for e in result.log]


def true_track(result) -> np.ndarray:
    return np.array(result.track.true)


def seat_of(scene, seat_id):
    return next(s for s in ground_truth(scene, CHAIR).seats if s.id == seat_id)


def front_past_edge_m(pose, seat) -> float:
    """How far the chair's front (footrest tip) is past the seat's true table edge (> 0: under the table)."""
    return Pose2D(*pose).relative_to(seat.location).x_m + CHAIR.front_m


def outline(pose) -> np.ndarray:
    """The chair's outline seen from above (front_m ahead of the axle, rear_m behind, half_width_m)."""
    p = Pose2D(*pose)
    c = p.advanced((CHAIR.front_m - CHAIR.rear_m) / 2.0)
    return oriented_box_corners(c.xy, p.yaw_rad, CHAIR.front_m + CHAIR.rear_m, 2 * CHAIR.half_width_m)


def at_rest(result) -> bool:
    """The last commands are zero and the last recorded true poses (0.2 s) coincide within a millimetre."""
    P = true_track(result)[-3:]
    return result.track.cmd[-1] == (0.0, 0.0) and float(np.abs(P - P[-1]).max()) < 1e-3


def path_length(P: np.ndarray) -> float:
    return float(np.hypot(*np.diff(P[:, :2], axis=0).T).sum()) if len(P) > 1 else 0.0


def time_before(result, pose: Pose2D, before_m: float) -> float:
    """Sim time at which the chair of `result` was `before_m` (along its driven path) short of
    first reaching `pose` (within 5 cm)."""
    P, t = true_track(result), np.array(result.track.t_s)
    k = int(np.argmax(np.hypot(P[:, 0] - pose.x_m, P[:, 1] - pose.y_m) < 0.05))
    assert k > 0, "the unobstructed run never reached the pose"
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(P[:, :2], axis=0).T))])
    return float(t[int(np.argmax(s >= s[k] - before_m))])


def add_all(solids):
    def put(world):
        for s in solids:
            world.add_solid(s)
    return put


def assert_docked(r):
    assert r.outcome == "docked" and r.success, (r.outcome, r.reason)
    assert r.seat is not None, "docked where the oracle has no free seat"
    assert r.collisions == ()
    assert abs(r.lateral_error_m) <= EP.docked_position_tol_m        # 3 cm (config/episode.yaml)
    assert abs(r.heading_error_deg) <= EP.docked_heading_tol_deg     # 2 deg
    assert math.hypot(r.lateral_error_m, r.longitudinal_error_m) <= EP.docked_position_tol_m
    assert "blocked" not in states(r), "a normal episode stopped for an obstacle that is not there"
    assert at_rest(r)


# ---------------------------------------------------------------------------------------------- 1. docking
CASES = [("table_4_chairs", "0"), ("desk", "45"), ("round_table_3_chairs", "0")]


@pytest.mark.parametrize("mode", ["perceived", "oracle"])
@pytest.mark.parametrize("scene_name, view", CASES, ids=[f"{s}-{v}" for s, v in CASES])
def test_episodes_dock_within_3cm_and_2deg_of_the_true_seat(scene_name, view, mode):
    scene = load_scene(scene_name)
    r = run_episode(scene, view=view, seed=1, stack=STACK, perception=mode)
    assert_docked(r)
    # The final pose: the front under the true edge by the configured insertion (within the tolerance).
    seat = seat_of(scene, r.seat)
    assert front_past_edge_m(true_track(r)[-1], seat) == pytest.approx(CHAIR.dock_insertion_m,
                                                                       abs=EP.docked_position_tol_m)
    # One refinement, made on reaching the staging pose (where perception is most accurate).
    refine = [e for e in r.log if e[1] in ("refine", "refine_skipped")]
    assert len(refine) == 1 and refine[0][1] == "refine", refine
    k = int(np.argmin(np.abs(np.array(r.track.t_s) - refine[0][0])))
    at = Pose2D(*true_track(r)[k]).relative_to(seat.staging)
    step = 1.0 / EP.record_hz * STACK.planner.timing.approach.v_max_mps     # one record at approach speed
    assert -step - 0.05 <= at.x_m <= EP.refine_window_m + step and abs(at.y_m) < 0.1


def test_driving_round_a_table_to_its_far_seat_sees_no_phantom_obstacles():
    """A long drive merges ~40 frames, many of the floor 3-4 m away, where the chair's pitching on its
    casters used to lift the floor's noise over the floor clearance: the chair stopped for obstacles
    that were not there (5 of 6 seeds before the frames were levelled, assist/docking/map_update.py map_points)."""
    scene = load_scene("round_table_legs")
    far = next(s for s in ground_truth(scene, CHAIR).seats if s.id == "round.round.1")   # behind the table
    r = run_episode(scene, view="0", seed=5, stack=STACK, perception="perceived", target=far.location)
    assert_docked(r)
    assert r.seat == far.id and r.path_length_m > 5.0


# ---------------------------------------------------------------------------------------------- 2. blocked
@pytest.fixture(scope="module")
def table_run():
    scene = load_scene("table_4_chairs")
    return scene, run_episode(scene, view="0", seed=1, stack=STACK, perception="oracle")


@pytest.mark.parametrize("mode", ["oracle", "perceived"])
def test_a_chair_put_on_the_approach_stops_the_chair_and_ends_blocked(table_run, mode):
    scene, free = table_run
    assert free.outcome == "docked"
    seat = seat_of(scene, free.seat)
    # A chair pulled out onto the approach line, 0.45 m in front of the staging pose, while the
    # wheelchair is still 2 m (along its path) from the staging pose.
    spot = seat.staging.advanced(0.45)
    intruder = Chair("intruder", spot.x_m, spot.y_m, math.degrees(spot.yaw_rad))
    t_put = time_before(free, seat.staging, 2.0)
    r = run_episode(scene, view="0", seed=1, stack=STACK, perception=mode,
                    events=[(t_put, add_all(intruder.solids()))])
    assert r.outcome == "blocked", (r.outcome, r.reason)
    assert not r.success and r.collisions == ()
    assert at_rest(r)
    first_stop = next(e[0] for e in r.log if e[1] == "blocked")
    assert first_stop >= t_put
    if mode == "oracle":
        # Perfect perception sees it in the next monitor frame; the camera needs the intruder in view
        # first (the chair is turning when it appears), so perceived detection comes later.
        assert first_stop <= t_put + 1.0 / EP.monitor_hz + 0.1
    # The chair's outline never overlapped the intruder's, and the chair never got under the table.
    P = true_track(r)
    pieces = [s.footprint() for s in intruder.solids()]
    assert not any(polygons_overlap(outline(p), q) for p in P for q in pieces)
    assert max(front_past_edge_m(p, seat) for p in P) < 0.0


# ---------------------------------------------------------------------------------------------- 3. unreachable
def crate_on_the_approach(scene, seat):
    """A crate on the floor on the straight final approach, where the parked chair's base would stand."""
    spot = seat.staging.advanced(0.45)
    crate = box_solid("crate", "box", (spot.x_m, spot.y_m, 0.25), (0.4, 0.4, 0.5), spot.yaw_rad)
    return scene.viewpoint("0").pose, [crate], "in collision"


def pen_round_the_start(scene, seat):
    """A start 2 m beside the staging pose inside four walls, 1.7 m square: the chair can turn there
    but not get out, while the seat, its staging pose and the approach stay free."""
    start = Pose2D(seat.staging.x_m + 2.0, seat.staging.y_m - 0.5, seat.staging.yaw_rad)
    half, t = 0.85, 0.05
    walls = []
    for i, (dx, dy, lx, ly) in enumerate([(half, 0, t, 2 * half), (-half, 0, t, 2 * half),
                                          (0, half, 2 * half, t), (0, -half, 2 * half, t)]):
        walls.append(box_solid("pen", f"wall{i}", (start.x_m + dx, start.y_m + dy, 0.5), (lx, ly, 1.0)))
    return start, walls, "separate free regions"


# Oracle perception only: perception itself refuses a location whose clear floor space in front of the
# edge holds the crate (no_location, the right answer too), and inside the pen the camera cannot see
# the walls beside and behind the chair.
@pytest.mark.parametrize("obstacle, mode", [(crate_on_the_approach, "oracle"), (pen_round_the_start, "oracle")],
                         ids=["crate", "pen"])
def test_an_unreachable_location_fails_planning_and_the_chair_never_leaves(obstacle, mode):
    scene = load_scene("desk")
    seat = next(s for s in ground_truth(scene, CHAIR).seats if s.dock_free)
    start, solids, why = obstacle(scene, seat)
    r = run_episode(scene, start=start, seed=1, stack=STACK, perception=mode, setup=add_all(solids))
    assert r.outcome == "planning_failed", (r.outcome, r.reason)
    assert why in r.reason
    P = true_track(r)
    assert path_length(P) < 0.01
    assert math.hypot(P[-1, 0] - start.x_m, P[-1, 1] - start.y_m) < 0.01
    assert r.collisions == () and max(front_past_edge_m(p, seat) for p in P) < 0.0


def test_a_dock_taken_during_the_final_approach_sends_the_chair_back_to_its_staging_pose():
    scene = load_scene("round_table_3_chairs")
    free = run_episode(scene, view="0", seed=1, stack=STACK, perception="oracle")
    assert free.outcome == "docked"
    seat = seat_of(scene, free.seat)
    # A bin pushed under the table where the footrest goes, when the chair is 0.2 m past its staging
    # pose on the straight approach (its front still 0.22 m short of the edge).
    t_put = time_before(free, seat.staging.advanced(0.2), 0.0)
    where = seat.location.advanced(0.2)
    bin_ = cylinder_solid("bin", "body", where.xy, 0.12, 0.0, 0.45)
    r = run_episode(scene, view="0", seed=1, stack=STACK, perception="oracle", events=[(t_put, add_all([bin_]))])
    assert r.outcome == "blocked", (r.outcome, r.reason)
    assert "retreat" in states(r) and "retreat_failed" not in states(r)
    assert r.collisions == () and at_rest(r)
    end = Pose2D(*true_track(r)[-1])
    rel = end.relative_to(seat.staging)
    assert math.hypot(rel.x_m, rel.y_m) < EP.docked_position_tol_m and abs(rel.yaw_rad) < math.radians(2.0)
    assert front_past_edge_m(true_track(r)[-1], seat) < 0.0


# ---------------------------------------------------------------------------------------------- 4. cancel
@pytest.mark.parametrize("cancel_at_s", [0.0, 4.0])
def test_cancel_brakes_to_rest_within_the_brake_distance(cancel_at_s):
    scene = load_scene("desk")
    start = scene.viewpoint("0").pose
    r = run_episode(scene, view="0", seed=1, stack=STACK, perception="oracle", cancel_at_s=cancel_at_s)
    assert r.outcome == "cancelled" and not r.success and r.collisions == ()
    assert f"t={cancel_at_s:.2f}" in r.reason
    assert at_rest(r)
    T = r.track
    k = T.phase.index("cancel")          # the sample recorded at the request
    assert cancel_at_s <= T.t_s[k] < cancel_at_s + 1.5 / STACK.controller.rate_hz
    P = true_track(r)
    v = abs(T.cmd[k][0])
    dt = 1.0 / STACK.controller.rate_hz
    # Distance driven after the request: at most the ramp's v^2 / 2a plus one control tick at v.
    assert path_length(P[k:]) <= v * v / (2.0 * EP.brake_decel_mps2) + v * dt + 0.005
    # The brake only slows down: the commanded speed never grows after the request.
    speeds = np.abs([c[0] for c in T.cmd[k:]])
    assert np.all(np.diff(speeds) <= 1e-9)
    if cancel_at_s == 0.0:
        assert math.hypot(P[-1, 0] - start.x_m, P[-1, 1] - start.y_m) < 0.01
    else:
        assert v > 0.2                   # it was really driving when asked to stop


def test_a_chair_boxed_in_beside_it_on_the_approach_backs_straight_out_to_its_staging_pose():
    """Something pushed alongside the chair, 1 cm from its side, on the final approach: the map's cells
    round it touch the chair's own footprint, so the map says the chair cannot stand where it stands.
    It must still back out (straight along its heading, then to the staging pose) and not stay half
    under the table."""
    scene = load_scene("round_table_3_chairs")
    free = run_episode(scene, view="0", seed=1, stack=STACK, perception="oracle")
    seat = seat_of(scene, free.seat)
    there = seat.dock.advanced(-0.2)                      # 0.2 m short of the dock, front under the edge
    t_put = time_before(free, there, 0.0)
    P = true_track(free)[np.searchsorted(free.track.t_s, t_put)]
    side = Pose2D(*P).compose(Pose2D(0.45, -(max(p.half_width_m for p in CHAIR.parts) + 0.01 + 0.045), 0.0))
    crate = box_solid("crate", "box", (side.x_m, side.y_m, 0.3), (0.9, 0.09, 0.6), side.yaw_rad)
    r = run_episode(scene, view="0", seed=1, stack=STACK, perception="oracle", events=[(t_put, add_all([crate]))])
    assert r.outcome == "blocked", (r.outcome, r.reason)
    assert "back_out" in states(r) and "retreat_failed" not in states(r)
    assert r.collisions == () and at_rest(r)
    end = Pose2D(*true_track(r)[-1])
    rel = end.relative_to(seat.staging)
    assert math.hypot(rel.x_m, rel.y_m) < EP.docked_position_tol_m and abs(rel.yaw_rad) < math.radians(2.0)
    assert front_past_edge_m(true_track(r)[-1], seat) < 0.0
