"""The mast camera: pose maths, the TINY renderer's pixel convention and clouds of known geometry."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pybullet as p
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from common.errors import InputError
from common.geometry import Pose2D
from common.camera_mount import camera_pose_world, mount_transform, optical_from_link
from sim.camera import DepthFrame, backproject, depth_buffer_to_m, view_matrix
from sim.world import World

finite = dict(allow_nan=False, allow_infinity=False)
angles = st.floats(-math.pi, math.pi, **finite)


def _cam(cam, **kw):
    return dataclasses.replace(cam, **kw)


# ----------------------------------------------------------------------------- pure pose maths
@settings(max_examples=60, deadline=None)
@given(x=st.floats(-20, 20, **finite), y=st.floats(-20, 20, **finite), yaw=angles,
       pitch=st.floats(-80, 80, **finite), roll=st.floats(-180, 180, **finite), cam_yaw=st.floats(-180, 180, **finite))
def test_camera_pose_is_a_rigid_transform_at_the_mount(cam_cfg, x, y, yaw, pitch, roll, cam_yaw):
    cam = _cam(cam_cfg, pitch_deg=pitch, roll_deg=roll, yaw_deg=cam_yaw)
    T = camera_pose_world(Pose2D(x, y, yaw), cam)
    R = T[:3, :3]
    assert np.allclose(R @ R.T, np.eye(3), atol=1e-9) and np.isclose(np.linalg.det(R), 1.0)
    assert np.allclose(T[3], [0, 0, 0, 1])
    mx, my = cam.mount_x_m, cam.mount_y_m
    expect = (x + math.cos(yaw) * mx - math.sin(yaw) * my, y + math.sin(yaw) * mx + math.cos(yaw) * my, cam.mount_z_m)
    assert np.allclose(T[:3, 3], expect, atol=1e-9)


@settings(max_examples=60, deadline=None)
@given(yaw=angles, pitch=st.floats(-80, 80, **finite))
def test_positive_pitch_looks_down_and_optical_axes_follow_the_convention(cam_cfg, yaw, pitch):
    cam = _cam(cam_cfg, pitch_deg=pitch, roll_deg=0.0, yaw_deg=0.0)
    R = camera_pose_world(Pose2D(0.0, 0.0, yaw), cam)[:3, :3]
    pr = math.radians(pitch)
    forward = (math.cos(pr) * math.cos(yaw), math.cos(pr) * math.sin(yaw), -math.sin(pr))
    right = (math.sin(yaw), -math.cos(yaw), 0.0)
    assert np.allclose(R[:, 2], forward, atol=1e-9)  # optical z: forward, tipped down by the pitch
    assert np.allclose(R[:, 0], right, atol=1e-9)    # optical x: to the right, level without roll
    assert R[2, 1] <= 1e-12                          # optical y: points down (or level)


@settings(max_examples=30, deadline=None)
@given(x=st.floats(-5, 5, **finite), y=st.floats(-5, 5, **finite), yaw=angles,
       pitch=st.floats(-60, 60, **finite), roll=st.floats(-60, 60, **finite))
def test_view_matrix_equals_pybullets_look_at(cam_cfg, x, y, yaw, pitch, roll):
    T = camera_pose_world(Pose2D(x, y, yaw), _cam(cam_cfg, pitch_deg=pitch, roll_deg=roll))
    eye = T[:3, 3]
    ref = p.computeViewMatrix(eye.tolist(), (eye + T[:3, 2]).tolist(), (-T[:3, 1]).tolist())
    assert np.allclose(view_matrix(T), ref, atol=1e-5)


@settings(max_examples=40, deadline=None)
@given(fx=st.floats(50, 2000, **finite), fy=st.floats(50, 2000, **finite), z=st.floats(0.05, 20, **finite),
       W=st.integers(2, 64), H=st.integers(2, 48))
def test_backproject_puts_each_pixel_on_its_ray(fx, fy, z, W, H):
    cx, cy = W / 2, H / 2
    P = backproject(np.full((H, W), z, np.float32), (fx, fy, cx, cy)).astype(np.float64)
    assert P.shape == (H, W, 3) and P.dtype == np.float64
    cols, rows = np.meshgrid(np.arange(W), np.arange(H))
    # Re-projecting lands on u = col, v = row + 1: the TINY renderer's convention.
    assert np.allclose(fx * P[..., 0] / P[..., 2] + cx, cols, atol=1e-3)
    assert np.allclose(fy * P[..., 1] / P[..., 2] + cy, rows + 1, atol=1e-3)
    assert np.allclose(P[..., 2], np.float32(z))


@pytest.mark.parametrize("bad", [np.zeros(5), np.zeros((2, 3, 4))])
def test_backproject_rejects_images_that_are_not_2d(bad):
    with pytest.raises(InputError, match="2-D"):
        backproject(bad, (500.0, 500.0, 1.0, 1.0))


def test_depth_buffer_round_trip_and_background():
    near, far = 0.1, 10.0
    z = np.array([[0.1, 0.8, 2.0], [4.0, 9.9, 5.0]])
    d = (far / (far - near)) * (1.0 - near / z)  # OpenGL depth for these distances
    d[1, 2] = 1.0                                 # the cleared buffer
    out = depth_buffer_to_m(d, near, far)
    assert np.allclose(out.ravel()[:5], z.ravel()[:5], rtol=1e-6)
    assert np.isnan(out[1, 2])


# ----------------------------------------------------------------------------- rendered geometry
def test_camera_link_in_physics_matches_the_mount_maths(cam_cfg, empty_scene):
    """The URDF's rpy convention and optical_from_link agree with camera_pose_world."""
    cam = _cam(cam_cfg, roll_deg=7.0, yaw_deg=-12.0, pitch_deg=25.0)
    with World(empty_scene, camera=cam, start=Pose2D(1.0, -2.0, 0.7)) as w:
        w.step(60)
        T_sim, T_maths = w.camera_pose(), camera_pose_world(w.true_pose(), cam)
    assert np.allclose(T_sim[:3, 3], T_maths[:3, 3], atol=3e-3)
    assert np.degrees(np.arccos(np.clip((np.trace(T_sim[:3, :3].T @ T_maths[:3, :3]) - 1) / 2, -1, 1))) < 0.3
    assert np.allclose(optical_from_link(np.eye(4) @ mount_transform(cam))[:3, :3],
                       camera_pose_world(Pose2D(0, 0, 0), cam)[:3, :3])


@pytest.mark.parametrize("roll_deg", [0.0, 90.0])
@pytest.mark.parametrize("size", [(640, 480), (320, 240)])
def test_floor_comes_out_flat_at_zero(cam_cfg, empty_scene, roll_deg, size):
    """Known geometry pins the pixel convention: with roll 0 the floor checks the row offset, with
    roll 90 (image columns vertical) the column offset. Half a pixel off leaves a bias of 2-4 mm."""
    cam = _cam(cam_cfg, roll_deg=roll_deg, pitch_deg=0.0 if roll_deg else cam_cfg.pitch_deg)
    with World(empty_scene, camera=cam) as w:
        f = w.render(None, noise=False, width_px=size[0], height_px=size[1])
    z = f.world_points()[:, 2]
    assert len(z) > 0.1 * size[0] * size[1]
    assert abs(np.mean(z)) < 2e-4 and np.percentile(np.abs(z), 99) < 5e-4


def test_table_top_height_and_near_edges(table_scene, cam_cfg):
    table = table_scene.tables[0]
    with World(table_scene, camera=cam_cfg) as w:
        P = w.render(None, noise=False).world_points()
    top = P[np.abs(P[:, 2] - table.height_m) < 0.005]
    assert len(top) > 1000
    assert abs(np.median(top[:, 2]) - table.height_m) < 2e-3
    x_near = table.x_m - table.length_m / 2
    assert abs(top[:, 0].min() - x_near) < 5e-3
    assert abs(top[:, 1].min() + table.width_m / 2) < 5e-3 and abs(top[:, 1].max() - table.width_m / 2) < 5e-3
    # Nothing above the top, and the floor under the open side stays at z = 0.
    assert P[:, 2].max() < table.height_m + 2e-3
    floor = P[P[:, 2] < 0.01]
    assert len(floor) > 1000 and np.percentile(np.abs(floor[:, 2]), 99) < 1e-3


def test_round_table_renders_as_a_disc_at_its_height(cam_cfg, make_scene):
    scene = make_scene(round_tables=[{"id": "r", "x_m": 2.3, "y_m": 0.0, "radius_m": 0.5, "height_m": 0.72}])
    rt = scene.round_tables[0]
    with World(scene, camera=cam_cfg) as w:
        P = w.render(None, noise=False).world_points()
    top = P[np.abs(P[:, 2] - rt.height_m) < 0.005]
    r = np.hypot(top[:, 0] - rt.x_m, top[:, 1] - rt.y_m)
    assert len(top) > 1000 and r.max() < rt.radius_m + 5e-3 and r.max() > rt.radius_m - 1e-2
    assert abs(np.median(top[:, 2]) - rt.height_m) < 2e-3


def test_wall_ahead_is_at_its_distance(level_cam, wall_ahead):
    """A level camera 2 m from a wall sees nothing else (the 43 degree field spans 0.5 to 2.1 m up it)."""
    scene = wall_ahead(2.0, level_cam)
    with World(scene, camera=level_cam) as w:
        f = w.render(None, noise=False)
    face_x = scene.walls[0].x0_m - scene.walls[0].thickness_m / 2
    assert f.valid.all()
    assert np.allclose(f.depth_m, 2.0, atol=1e-3)
    assert np.allclose(f.world_points()[:, 0], face_x, atol=1e-3)


# ----------------------------------------------------------------------------- the frame itself
@pytest.mark.parametrize("size", [(640, 480), (320, 240)])
def test_depth_frame_shapes_types_and_world_points(table_scene, cam_cfg, size):
    with World(table_scene, camera=cam_cfg) as w:
        w.step(3)
        f = w.render(np.random.default_rng(0), width_px=size[0], height_px=size[1])
        T_now, t_now = w.camera_pose(), w.sim_time_s
    W, H = size
    assert isinstance(f, DepthFrame) and f.shape == (H, W)
    assert f.points.shape == (H, W, 3) and f.points.dtype == np.float32 and f.depth_m.dtype == np.float32
    assert np.array_equal(np.isnan(f.points[..., 2]), np.isnan(f.depth_m))
    assert f.intrinsics == cam_cfg.at_resolution(W, H).intrinsics
    assert np.allclose(f.T_world_camera, T_now) and f.stamp_s == t_now
    Pw = f.world_points()
    assert Pw.ndim == 2 and Pw.shape[1] == 3 and np.isfinite(Pw).all() and len(Pw) == f.valid.sum()
    assert np.allclose(Pw, f.camera_points() @ T_now[:3, :3].T + T_now[:3, 3])
    with pytest.raises(ValueError):
        f.depth_m[0, 0] = 1.0  # frames are read-only


@pytest.mark.parametrize("kw", [dict(width_px=0), dict(width_px=320.5), dict(height_px=True), dict(height_px=5000)])
def test_render_rejects_bad_resolutions(empty_scene, cam_cfg, kw):
    with World(empty_scene, camera=cam_cfg) as w, pytest.raises(InputError, match="render"):
        w.render(None, noise=False, **kw)


def test_render_with_noise_needs_a_generator(empty_scene, cam_cfg):
    with World(empty_scene, camera=cam_cfg) as w:
        with pytest.raises(InputError, match="rng"):
            w.render(None)
        with pytest.raises(InputError, match="rng"):
            w.render(42)
        assert w.render(None, noise=False).valid.any()
