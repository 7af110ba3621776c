"""Obstacle evidence for the planner's map (assist/docking/map_update.py; the edge segments, assist/docking/sensing.py): levelling each frame on the floor it
sees and dropping the floor's own noise, on synthetic clouds with known geometry."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from assist.docking.map_update import floor_noise_height_m, level_on_floor, map_points
from assist.stack import load_stack

STACK = load_stack()
CAM, EP = STACK.camera, STACK.episode
CAM_XYZ = np.array([1.0, -2.0, CAM.mount_z_m])


def camera_T() -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = CAM_XYZ
    return T


def floor(n: int, rng, pitch_deg: float = 0.0, roll_deg: float = 0.0, dz_m: float = 0.0, noise_m: float = 0.0):
    """Floor points 1-4.5 m ahead of the camera (+x), as a chair with a pitch/roll/height error sees them."""
    r = rng.uniform(1.0, 4.5, n)
    a = rng.uniform(-0.45, 0.45, n)
    x, y = r * np.cos(a), r * np.sin(a)
    z = x * math.tan(math.radians(pitch_deg)) + y * math.tan(math.radians(roll_deg)) + dz_m + rng.normal(0, noise_m, n)
    return np.c_[CAM_XYZ[0] + x, CAM_XYZ[1] + y, z]


def box(center_xy, size_m, height_m, n, rng):
    """Points on the faces of an upright box standing on the floor."""
    u = rng.uniform(-0.5, 0.5, (n, 2)) * size_m
    z = rng.uniform(0.0, height_m, n)
    return np.c_[center_xy[0] + u[:, 0], center_xy[1] + u[:, 1], z]


@settings(max_examples=40, deadline=None)
@given(pitch=st.floats(-0.7, 0.7), roll=st.floats(-0.3, 0.3), dz=st.floats(-0.01, 0.01), seed=st.integers(0, 10_000))
def test_a_tilted_floor_is_levelled_to_its_noise(pitch, roll, dz, seed):
    rng = np.random.default_rng(seed)
    P = floor(4000, rng, pitch, roll, dz, noise_m=0.003)
    out, fitted = level_on_floor(P, CAM_XYZ[:2], EP.floor_fit_band_m, EP.floor_fit_min_points, EP.floor_fit_max_tilt_deg,
                                 EP.floor_fit_max_offset_m)
    assert fitted
    # Before: up to 4.5 m * tan(0.7 deg) = 5.5 cm off; after: the residual is the noise alone.
    assert np.abs(out[:, 2]).max() < 6 * 0.003
    assert np.array_equal(out[:, :2], P[:, :2])       # only heights change


def test_levelling_keeps_an_obstacle_standing_on_the_floor():
    rng = np.random.default_rng(3)
    P = np.vstack([floor(6000, rng, pitch_deg=0.3, noise_m=0.003), box((CAM_XYZ[0] + 3.0, CAM_XYZ[1]), 0.3, 0.5, 800, rng)])
    out, fitted = level_on_floor(P, CAM_XYZ[:2], EP.floor_fit_band_m, EP.floor_fit_min_points, EP.floor_fit_max_tilt_deg,
                                 EP.floor_fit_max_offset_m)
    assert fitted
    obstacle = out[6000:]
    # The box's points near the floor are not floor: the trimmed fit ignores them, and the box keeps its
    # height (the 0.3 deg tilt at 3 m, 1.6 cm, is removed from it as from the floor).
    lift = 3.0 * math.tan(math.radians(0.3))
    assert obstacle[:, 2].max() == pytest.approx(P[6000:, 2].max() - lift, abs=0.02)
    assert np.abs(out[:6000, 2]).max() < 0.02


def test_too_little_floor_leaves_the_frame_as_it_is():
    rng = np.random.default_rng(4)
    P = floor(EP.floor_fit_min_points - 1, rng, pitch_deg=0.5)
    out, fitted = level_on_floor(P, CAM_XYZ[:2], EP.floor_fit_band_m, EP.floor_fit_min_points, EP.floor_fit_max_tilt_deg,
                                 EP.floor_fit_max_offset_m)
    assert not fitted and np.array_equal(out, P)


def test_the_floor_noise_band_grows_with_range_from_the_kinect_model():
    d = np.array([1.0, 2.0, 4.0])
    band = floor_noise_height_m(d, CAM, 5.0)
    assert np.allclose(band / d, band[0])                 # linear in range: sigma_z / z and step / z grow as z
    per_m = 5 * CAM.noise_coeff_per_m + CAM.disparity_step_px / (2 * CAM.focal_ir_px * CAM.baseline_m)
    assert band[2] == pytest.approx(per_m * 4.0 * CAM.mount_z_m)
    assert floor_noise_height_m(d, CAM, 0.0)[0] < band[0]


def test_map_points_drop_far_floor_noise_and_keep_obstacles():
    rng = np.random.default_rng(5)
    # Kinect-like floor noise: the along-ray sigma noise_coeff * z^2 as height (z * camera height * coeff).
    P = floor(20000, rng, pitch_deg=0.3)
    dist = np.linalg.norm(P - CAM_XYZ, axis=1)
    P[:, 2] += rng.normal(0, 1, len(P)) * CAM.noise_coeff_per_m * dist * CAM.mount_z_m
    # The tail the simulator produced on a levelled floor at 3.5-4 m (3.6 cm at most): as tall as the
    # 3 cm floor clearance lets through, and still floor.
    tail = floor(30, rng, pitch_deg=0.3)
    tail = CAM_XYZ + (tail - CAM_XYZ) * (3.9 / np.linalg.norm(tail[:, :2] - CAM_XYZ[:2], axis=1))[:, None]
    tail[:, 2] = 3.9 * math.tan(math.radians(0.3)) + 0.036
    P = np.vstack([P, tail])
    leg = box((CAM_XYZ[0] + 3.5, CAM_XYZ[1] + 0.4), 0.05, 0.7, 400, rng)
    low = box((CAM_XYZ[0] + 1.5, CAM_XYZ[1] - 0.3), 0.2, 0.08, 400, rng)    # an 8 cm box near the chair
    out = map_points(np.vstack([P, leg, low, [[np.nan, 0.0, 0.0]]]), camera_T(), CAM, EP)
    floor_cfg = STACK.planner.grid
    kept_floor = out[(out[:, 2] > floor_cfg.floor_clearance_m) & (np.hypot(out[:, 0] - leg[0, 0], out[:, 1] - leg[0, 1]) > 0.2)
                     & (np.hypot(out[:, 0] - low[0, 0], out[:, 1] - low[0, 1]) > 0.3)]
    assert len(kept_floor) == 0                          # no floor point left above the floor clearance
    near = lambda c: np.hypot(out[:, 0] - c[0], out[:, 1] - c[1]) < 0.2  # noqa: E731
    assert out[near(leg[0]), 2].max() > 0.6              # the leg's full height is kept
    assert (out[near(low[0]), 2] > floor_cfg.floor_clearance_m).sum() > 100
    assert np.all(np.isfinite(out))


def test_a_pedestal_foot_near_little_floor_cannot_tilt_the_frame():
    """Close to a desk the camera sees a small patch of floor and the foot of a pedestal inside the
    floor band: the fit must not move the desk top (a bad fit once lowered it 30 cm into the knee layer)."""
    rng = np.random.default_rng(6)
    patch = np.c_[CAM_XYZ[0] + rng.uniform(1.0, 1.2, 600), CAM_XYZ[1] + rng.uniform(-0.1, 0.1, 600), rng.normal(0, 0.002, 600)]
    foot = np.c_[np.full(600, CAM_XYZ[0] + 1.25), CAM_XYZ[1] + rng.uniform(-0.3, 0.3, 600), rng.uniform(0.0, 0.06, 600)]
    top = np.c_[CAM_XYZ[0] + rng.uniform(1.0, 1.6, 3000), CAM_XYZ[1] + rng.uniform(-0.6, 0.6, 3000), np.full(3000, 0.742)]
    P = np.vstack([patch, foot, top])
    out, _ = level_on_floor(P, CAM_XYZ[:2], EP.floor_fit_band_m, EP.floor_fit_min_points, EP.floor_fit_max_tilt_deg,
                            EP.floor_fit_max_offset_m)
    assert np.abs(out[-3000:, 2] - 0.742).max() < 0.03   # the top stays in the high layer, where it is


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000), n_floor=st.integers(0, 3000), n_junk=st.integers(0, 3000))
def test_levelling_never_moves_a_point_more_than_the_gates_allow(seed, n_floor, n_junk):
    rng = np.random.default_rng(seed)
    junk = np.c_[CAM_XYZ[:2] + rng.uniform(-3, 3, (n_junk, 2)), rng.uniform(-0.1, 1.5, n_junk)]
    P = np.vstack([floor(n_floor, rng, rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-0.03, 0.03), 0.004), junk])
    out, _ = level_on_floor(P, CAM_XYZ[:2], EP.floor_fit_band_m, EP.floor_fit_min_points, EP.floor_fit_max_tilt_deg,
                            EP.floor_fit_max_offset_m)
    reach = np.hypot(P[:, 0] - CAM_XYZ[0], P[:, 1] - CAM_XYZ[1])
    bound = math.tan(math.radians(EP.floor_fit_max_tilt_deg)) * reach + EP.floor_fit_max_offset_m
    assert np.all(np.abs(out[:, 2] - P[:, 2]) <= bound + 1e-9)


def test_free_segments_run_along_a_straight_edge_and_are_empty_round_a_circle():
    from assist.docking.sensing import free_segments
    from perception.types import Edge
    # An edge from (1, 0) to (1, 2): arc length s is y.
    line = Edge(0, "line", (1.0, 0.0), (1.0, 2.0), 2.0, 1.0, False, free_intervals=((0.5, 0.9), (1.2, 1.5)))
    segs = free_segments(line)
    assert np.allclose(np.array(segs), [[[1.0, 0.5], [1.0, 0.9]], [[1.0, 1.2], [1.0, 1.5]]])
    circle = Edge(0, "circle", (1.0, 0.0), (1.0, 0.0), 3.0, 1.0, False, free_intervals=((0.0, 3.0),))
    assert free_segments(circle) == ()


def test_observed_segments_follow_the_confirmed_stretches_of_lines_and_arcs():
    from types import SimpleNamespace

    from assist.docking.sensing import observed_segments
    from perception.types import Edge
    line = Edge(0, "line", (1.0, 0.0), (1.0, 2.0), 2.0, 0.5, False, observed_intervals=((0.5, 1.5),))
    rect = SimpleNamespace(edges=(line,), center_xy=None, radius_m=None)
    # A round top of radius 1 at (0, 0), confirmed over its first quarter (arc length 0 to pi/2).
    arc = Edge(0, "circle", (1.0, 0.0), (1.0, 0.0), 2 * math.pi, 0.25, False, observed_intervals=((0.0, math.pi / 2),))
    disc = SimpleNamespace(edges=(arc,), center_xy=(0.0, 0.0), radius_m=1.0)
    segs = observed_segments(SimpleNamespace(structures=(rect,)))
    assert np.allclose(np.array(segs), [[[1.0, 0.5], [1.0, 1.5]]])
    chords = np.array(observed_segments(SimpleNamespace(structures=(disc,)), step_m=0.05))
    ends = chords.reshape(-1, 2)
    assert np.allclose(np.hypot(ends[:, 0], ends[:, 1]), 1.0)                 # on the circle
    assert np.all(ends >= -1e-9)                                               # within the first quadrant
    assert np.allclose(chords[0, 0], (1.0, 0.0)) and np.allclose(chords[-1, 1], (0.0, 1.0), atol=1e-9)
    assert np.all(np.hypot(*(chords[:, 1] - chords[:, 0]).T) <= 0.05 + 1e-9)
    assert observed_segments(SimpleNamespace(structures=(SimpleNamespace(edges=(Edge(0, "line", (0, 0), (1, 0), 1.0, 0.0, True),),
                                                                          center_xy=None, radius_m=None),))) == ()


def test_edge_span_reaches_the_straight_edges_ends_or_the_round_tops_radius():
    from types import SimpleNamespace

    from assist.docking.sensing import edge_span
    from common.geometry import Pose2D
    from perception.types import Edge
    # A location at (0.5, 0) on the edge y = 0 from x = -1 to 2, approached heading +y (left is -x).
    line = Edge(0, "line", (-1.0, 0.0), (2.0, 0.0), 3.0, 1.0, False)
    lo, hi = edge_span(Pose2D(0.5, 0.0, math.pi / 2), SimpleNamespace(radius_m=None), line)
    assert lo == pytest.approx(-1.5) and hi == pytest.approx(1.5)
    lo, hi = edge_span(Pose2D(1.5, 0.0, math.pi / 2), SimpleNamespace(radius_m=None), line)
    assert lo == pytest.approx(-0.5) and hi == pytest.approx(2.5)     # 2.5 m of top to the left (-x)
    circle = Edge(0, "circle", (1.0, 0.0), (1.0, 0.0), 2 * math.pi * 0.75, 1.0, False)
    assert edge_span(Pose2D(0.0, -0.75, math.pi / 2), SimpleNamespace(radius_m=0.75), circle) == (-0.75, 0.75)


def test_the_camera_sensor_hands_the_map_its_rays_and_the_map_sees_ahead_only():
    """A rendered desk frame: the percept carries the camera (odometry frame) and rays to every 4th column
    and 8th row with a return, hits where the points are obstacles; merged into a map that has seen nothing,
    the floor ahead is free, the desk's front is occupied, and behind the chair nothing is known."""
    from assist.docking.map_update import merge_percept
    from assist.docking.sensing import CameraSensor
    from common.camera_mount import camera_pose_world
    from planning.occupancy import OccupancyGrid
    from sim.scene import load_scene
    from sim.world import World
    scene = load_scene("desk")
    start = scene.start_pose()
    with World(scene, STACK.chair, STACK.camera, start=start, time_step_s=EP.sim_time_step_s) as world:
        p = CameraSensor(world, STACK, np.random.default_rng(0)).perceive(world.odometry(), full=True)
    r = p.rays
    T = camera_pose_world(start, STACK.camera)
    assert np.allclose(r.camera_m[:2], T[:2, 3]) and abs(r.camera_m[2] - T[2, 3]) < EP.floor_fit_max_offset_m
    assert 3000 < len(r.hit) <= 80 * 160 and r.hit.any() and not r.hit.all()
    assert np.all(np.isfinite(r.ends_m)) and len(p.obstacle_points) > r.hit.sum()
    half = EP.map_half_size_m
    g = OccupancyGrid.unseen((start.x_m - half, start.y_m - half, start.x_m + half, start.y_m + half), STACK.planner.grid)
    g = merge_percept(g, p)
    def state(d):
        """(unknown, occupied) in the low layer `d` metres ahead of the axle."""
        q = start.advanced(d)
        i, j = int((q.y_m - g.origin_y_m) / g.resolution_m), int((q.x_m - g.origin_x_m) / g.resolution_m)
        return g.unknown("low")[i, j], g.occupied("low")[i, j]
    assert state(1.0) == (False, False)              # the floor 1 m ahead of the axle: seen free
    assert state(-1.0) == (True, True)               # behind the chair: unknown, so not free
    assert g.evidence("high").sum() > 500            # the desk top
