"""The simulated wheelchair: its URDF, its drive, its odometry."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import numpy as np
import pybullet as p
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from common.geometry import Pose2D, angle_diff
from sim.odometry import WheelOdometry
from sim.wheelchair import limit_wheel_speeds, unicycle_to_wheels, wheelchair_urdf
from sim.world import World

finite = dict(allow_nan=False, allow_infinity=False)


# ----------------------------------------------------------------------------- the model
def test_urdf_has_every_body_part_the_wheels_casters_and_camera(chair_cfg, cam_cfg):
    root = ET.fromstring(wheelchair_urdf(chair_cfg, cam_cfg))
    links = {l.get("name") for l in root.iter("link")}
    assert {pt.name for pt in chair_cfg.parts} <= links
    assert {"base_link", "wheel_left", "wheel_right", "camera"} <= links
    assert sum(n.startswith("caster_") for n in links) == 2 * len(chair_cfg.caster_x_m)
    joints = {j.get("name"): j for j in root.iter("joint")}
    assert joints["wheel_left_joint"].get("type") == "continuous" == joints["wheel_right_joint"].get("type")
    cam_xyz = [float(v) for v in joints["camera_joint"].find("origin").get("xyz").split()]
    assert np.allclose(cam_xyz, (cam_cfg.mount_x_m, cam_cfg.mount_y_m, cam_cfg.mount_z_m))
    masses = [float(l.find("inertial/mass").get("value")) for l in root.iter("link")]
    assert math.isclose(max(masses), chair_cfg.mass_kg + chair_cfg.user_mass_kg)


def test_chair_stands_level_on_its_drive_wheels(chair_cfg, empty_scene):
    with World(empty_scene, chair=chair_cfg, start=Pose2D(0.5, 0.3, 1.0)) as w:
        w.step(240)
        pos, quat = p.getBasePositionAndOrientation(w.chair.body_id, physicsClientId=w.client)
        roll, pitch, _ = p.getEulerFromQuaternion(quat)
        floor = p.getContactPoints(w.chair.body_id, w.floor_id, physicsClientId=w.client)
        load = {}
        for cp in floor:
            load[w.chair.link_names[cp[3]]] = load.get(w.chair.link_names[cp[3]], 0.0) + cp[9]
        pose = w.true_pose()
    assert abs(pos[2]) < 1e-3 and abs(roll) < 1e-3 and abs(pitch) < 5e-3
    assert abs(pose.x_m - 0.5) < 1e-3 and abs(pose.y_m - 0.3) < 1e-3 and abs(angle_diff(pose.yaw_rad, 1.0)) < 1e-3
    weight = (chair_cfg.mass_kg + chair_cfg.user_mass_kg) * 9.81
    # The drive wheels carry the weight, shared evenly (the casters only catch pitching).
    assert abs(load["wheel_left"] + load["wheel_right"] - weight) < 0.05 * weight
    assert abs(load["wheel_left"] - load["wheel_right"]) < 0.05 * weight


# ----------------------------------------------------------------------------- driving
@pytest.mark.parametrize("v,omega", [(0.5, 0.0), (0.0, 0.8), (-0.3, 0.0), (0.6, 0.5), (0.4, -0.7)])
def test_drives_the_commanded_speed_and_turn_rate(chair_cfg, empty_scene, v, omega):
    with World(empty_scene, chair=chair_cfg) as w:
        w.drive(v, omega)
        w.step(240)  # 1 s: long past the spin-up
        v_meas, w_meas = w.base_velocity()
        p0 = w.true_pose()
        w.step(240)
        p1 = w.true_pose()
    assert abs(v_meas - v) <= 0.03 * abs(v) + 0.005
    assert abs(w_meas - omega) <= 0.03 * abs(omega) + 0.005
    assert abs(angle_diff(p1.yaw_rad, p0.yaw_rad) - omega) <= 0.03 * abs(omega) + 0.005
    if omega == 0.0:
        assert abs(p1.relative_to(p0).x_m - v) <= 0.03 * abs(v)


def test_commands_beyond_the_wheel_limit_are_scaled_keeping_the_curvature(chair_cfg, empty_scene):
    with World(empty_scene, chair=chair_cfg) as w:
        left, right = w.drive(5.0, 2.0)
        w.step(240)
        v, omega = w.base_velocity()
    assert math.isclose(max(abs(left), abs(right)), chair_cfg.max_wheel_speed_radps)
    want_l, want_r = unicycle_to_wheels(5.0, 2.0, chair_cfg)
    assert math.isclose(left / right, want_l / want_r)
    assert abs(omega / v - 2.0 / 5.0) < 0.02 * 0.4


@settings(max_examples=80, deadline=None)
@given(l=st.floats(-50, 50, **finite), r=st.floats(-50, 50, **finite), m=st.floats(0.1, 20, **finite))
def test_limit_wheel_speeds_caps_and_keeps_the_ratio(l, r, m):
    a, b = limit_wheel_speeds(l, r, m)
    assert max(abs(a), abs(b)) <= m * (1 + 1e-12)
    if max(abs(l), abs(r)) <= m:
        assert (a, b) == (l, r)
    else:
        assert math.isclose(a * r, b * l, rel_tol=1e-9, abs_tol=1e-9) and a * l >= 0 and b * r >= 0


@settings(max_examples=60, deadline=None)
@given(v=st.floats(-2, 2, **finite), omega=st.floats(-3, 3, **finite))
def test_unicycle_to_wheels_inverts_the_differential_drive(chair_cfg, v, omega):
    l, r = unicycle_to_wheels(v, omega, chair_cfg)
    rad = chair_cfg.wheel_radius_m
    assert math.isclose(rad * (l + r) / 2, v, abs_tol=1e-9)
    assert math.isclose(rad * (r - l) / chair_cfg.track_m, omega, abs_tol=1e-9)


# ----------------------------------------------------------------------------- odometry
def test_odometry_tracks_the_true_pose_on_a_short_drive(chair_cfg, empty_scene):
    start = Pose2D(1.0, -0.5, 0.3)
    with World(empty_scene, chair=chair_cfg, start=start) as w:
        assert w.odometry() == start
        for v, omega in [(0.5, 0.0), (0.4, 0.6), (0.0, -0.8), (-0.3, 0.0)]:
            w.drive(v, omega)
            w.step(240)
        w.drive(0.0, 0.0)
        w.step(120)
        truth, odom = w.true_pose(), w.odometry()
        w.reset_odometry(Pose2D(0.0, 0.0, 0.0))
        assert w.odometry() == Pose2D(0.0, 0.0, 0.0)
    travelled = math.dist(truth.xy, start.xy)
    assert travelled > 0.5
    assert math.dist(truth.xy, odom.xy) < 0.02 and abs(angle_diff(truth.yaw_rad, odom.yaw_rad)) < math.radians(1.0)


@settings(max_examples=60, deadline=None)
@given(x=st.floats(-5, 5, **finite), y=st.floats(-5, 5, **finite), yaw=st.floats(-3.1, 3.1, **finite),
       dl=st.floats(-0.5, 0.5, **finite), dr=st.floats(-0.5, 0.5, **finite), n=st.integers(1, 50))
def test_odometry_integrates_an_exact_arc(chair_cfg, x, y, yaw, dl, dr, n):
    """Constant wheel increments trace one circular arc (or a line); any step count gives its end point."""
    r, track = chair_cfg.wheel_radius_m, chair_cfg.track_m
    odo = WheelOdometry(Pose2D(x, y, yaw), r, track, 0.0, 0.0)
    for k in range(1, n + 1):
        pose = odo.update(k * dl / n, k * dr / n)
    sl, sr = r * dl, r * dr
    s, dth = (sl + sr) / 2, (sr - sl) / track
    if abs(dth) < 1e-6:
        ex, ey = x + s * math.cos(yaw), y + s * math.sin(yaw)
    else:
        R = s / dth
        ex, ey = x + R * (math.sin(yaw + dth) - math.sin(yaw)), y - R * (math.cos(yaw + dth) - math.cos(yaw))
    assert math.isclose(pose.x_m, ex, abs_tol=1e-6) and math.isclose(pose.y_m, ey, abs_tol=1e-6)
    assert abs(angle_diff(pose.yaw_rad, yaw + dth)) < 1e-9
    assert math.isclose(odo.distance_m, abs(s), abs_tol=1e-9)
