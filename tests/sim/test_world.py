"""The PyBullet world: bodies, contacts, teleporting, independence of worlds, bad input."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pybullet as p
import pytest

from common.errors import InputError
from common.geometry import Pose2D, angle_diff
from sim.world import Contact, World


def _leg_centres(table):
    return [(s.center[0], s.center[1]) for s in table.solids() if s.part == "leg"]


# ----------------------------------------------------------------------------- building
def test_every_solid_becomes_a_named_static_body(table_scene, make_scene):
    scene = make_scene(tables=[dataclasses.asdict(table_scene.tables[0])],
                       chairs=[{"id": "c1", "x_m": 2.5, "y_m": 1.0, "yaw_deg": -90.0}],
                       round_tables=[{"id": "r1", "x_m": -2.0, "y_m": 2.0}],
                       walls=[{"id": "w1", "x0_m": -3, "y0_m": -3, "x1_m": 4, "y1_m": -3}])
    with World(scene) as w:
        tags = w.tags
        n_bodies = p.getNumBodies(physicsClientId=w.client)
        for body, tag in tags.items():
            if tag.owner == "floor":
                continue
            assert p.getDynamicsInfo(body, -1, physicsClientId=w.client)[0] == 0.0  # static
    solids = scene.solids()
    assert n_bodies == len(solids) + 2  # + floor + wheelchair
    assert sorted((t.owner, t.part) for t in tags.values() if t.owner != "floor") == \
        sorted((s.owner, s.part) for s in solids)
    assert {t.kind for t in tags.values()} == {"floor", "table", "chair", "round_table", "wall"}


def test_collision_shapes_have_the_solids_size_and_place(make_scene):
    """Bounding boxes of the bodies match the solids (cylinders: collision `height=` is the length)."""
    scene = make_scene(round_tables=[{"id": "r", "x_m": 1.0, "y_m": 0.5, "radius_m": 0.5, "height_m": 0.74}],
                       tables=[{"id": "t", "x_m": -1.5, "y_m": 0.0, "yaw_deg": 30.0}],
                       objects=[{"id": "mug", "on": "r", "x_m": 1.1, "y_m": 0.6, "kind": "mug", "radius_m": 0.04,
                                 "height_m": 0.10}])
    with World(scene) as w:
        bodies = [(t.owner, t.part, np.array(p.getBasePositionAndOrientation(b, physicsClientId=w.client)[0]),
                   p.getAABB(b, physicsClientId=w.client)) for b, t in w.tags.items() if t.owner != "floor"]
    for s in scene.solids():
        lo, hi = min((b for b in bodies if b[:2] == (s.owner, s.part)), key=lambda b: np.linalg.norm(b[2] - s.center))[3]
        fp = s.footprint()
        assert np.allclose([lo[2], hi[2]], [s.z_min, s.z_max], atol=0.005)
        assert np.allclose([lo[0], lo[1]], fp.min(axis=0), atol=0.01)
        assert np.allclose([hi[0], hi[1]], fp.max(axis=0), atol=0.01)


def test_chair_touching_a_pedestal_column(make_scene):
    scene = make_scene(round_tables=[{"id": "r", "x_m": 1.0, "y_m": 0.0, "radius_m": 0.5, "height_m": 0.74}])
    with World(scene) as w:
        w.teleport(Pose2D(1.0 - 0.3, 0.0, 0.0))  # the column (r = 5 cm) stands inside the chair's front
        hit = {(c.chair_part, c.other_owner, c.other_part) for c in w.contacts()}
    assert ("base", "r", "pedestal") in hit and ("shins", "r", "pedestal") in hit
    assert all(c[1] == "r" for c in hit)


# ----------------------------------------------------------------------------- contacts
def test_no_contacts_when_standing_free(table_scene):
    with World(table_scene) as w:
        w.step(240)
        assert w.contacts() == []


def test_driving_into_a_table_leg_names_both_parts(table_scene, chair_cfg):
    table = table_scene.tables[0]
    leg_x, leg_y = min(_leg_centres(table))  # a near leg (smallest x)
    start = Pose2D(leg_x - 1.2, leg_y, 0.0)
    with World(table_scene, chair=chair_cfg, start=start) as w:
        w.drive(0.3, 0.0)
        hits: list[Contact] = []
        while not hits and w.sim_time_s < 5.0:
            w.step(1)
            hits = w.contacts()
        pose = w.true_pose()
    assert hits, "the chair never reached the leg"
    leg_face_x = leg_x - table.leg_size_m / 2
    # The part that reaches the leg first: the one sticking out furthest among those at leg height.
    front = max((pt for pt in chair_cfg.parts if pt.z0_m < table.height_m - table.top_thickness_m),
                key=lambda pt: pt.x1_m)
    c = hits[0]
    assert (c.other_owner, c.other_part, c.chair_part) == (table.id, "leg", front.name)
    assert c.distance_m <= 0.0 and c.time_s == pytest.approx(w.sim_time_s)
    assert abs(pose.x_m + front.x1_m - leg_face_x) < 0.01  # stopped where the geometry says
    assert abs(c.position_m[0] - leg_face_x) < 0.01
    assert c.to_dict()["chair_part"] == front.name


def test_wheel_touching_a_wall_is_reported_as_the_wheel(chair_cfg, make_scene):
    """The outer face of the left tyre sticks out past the base box; a wall touching only it is a wheel contact."""
    tyre_y = chair_cfg.track_m / 2 + chair_cfg.wheel_width_m / 2
    base = next(pt for pt in chair_cfg.parts if pt.name == "base")
    assert tyre_y > base.half_width_m  # the premise of this test
    face = (tyre_y + base.half_width_m) / 2
    scene = make_scene(walls=[{"id": "w", "x0_m": -2.0, "y0_m": face + 0.05, "x1_m": 2.0, "y1_m": face + 0.05,
                               "thickness_m": 0.10, "height_m": 2.0}])
    with World(scene, chair=chair_cfg) as w:
        parts = {(c.chair_part, c.other_owner, c.other_part) for c in w.contacts()}
    assert parts == {("wheel_left", "w", "wall")}


# ----------------------------------------------------------------------------- state and time
def test_teleport_places_the_chair_still_and_restarts_odometry(empty_scene):
    with World(empty_scene) as w:
        w.drive(0.5, 0.3)
        w.step(120)
        target = Pose2D(2.0, -1.0, 2.5)
        w.teleport(target)
        assert w.odometry() == target
        got = w.true_pose()
        assert math.dist(got.xy, target.xy) < 1e-6 and abs(angle_diff(got.yaw_rad, target.yaw_rad)) < 1e-6
        assert w.base_velocity() == (0.0, 0.0) and w.wheel_command == (0.0, 0.0)
        w.step(120)
        after = w.true_pose()
        w.teleport(Pose2D(0.0, 0.0, 0.0), reset_odometry=False)
        assert w.odometry() != Pose2D(0.0, 0.0, 0.0)
    assert math.dist(after.xy, target.xy) < 2e-3  # it stays where it was put


def test_sim_time_counts_steps(empty_scene):
    with World(empty_scene, time_step_s=0.01) as w:
        assert w.sim_time_s == 0.0
        w.step(0)
        w.step(25)
        assert w.sim_time_s == pytest.approx(0.25)
        assert p.getPhysicsEngineParameters(physicsClientId=w.client)["fixedTimeStep"] == pytest.approx(0.01)


def test_two_worlds_are_independent(table_scene, empty_scene):
    a, b = World(table_scene), World(empty_scene, start=Pose2D(5.0, 5.0, 1.0))
    try:
        assert a.client != b.client
        a.drive(0.5, 0.0)
        a.step(240)
        b.step(240)
        assert a.true_pose().x_m > 0.3
        pb = b.true_pose()
        assert math.dist(pb.xy, (5.0, 5.0)) < 1e-3
        a.close()
        b.drive(0.0, 0.5)
        b.step(240)
        assert abs(angle_diff(b.true_pose().yaw_rad, 1.5)) < 0.05
        assert p.getNumBodies(physicsClientId=b.client) == 2
        with pytest.raises(RuntimeError, match="after close"):
            a.step()
    finally:
        a.close()
        b.close()


def test_same_commands_same_trajectory(table_scene):
    def run():
        with World(table_scene) as w:
            for v, om in [(0.4, 0.2), (0.0, -0.6), (0.6, 0.0)]:
                w.drive(v, om)
                w.step(200)
            return w.true_pose(), w.odometry()
    assert run() == run()


# ----------------------------------------------------------------------------- what the camera sees
def test_camera_does_not_see_its_own_chair_unless_asked(empty_scene, cam_cfg, chair_cfg):
    """Moved ahead of the user and pitched steeply, the camera looks at the knees and footrest."""
    front_of_torso = max(pt.x1_m for pt in chair_cfg.parts if pt.z1_m > cam_cfg.mount_z_m)
    cam = dataclasses.replace(cam_cfg, mount_x_m=front_of_torso + 0.08, pitch_deg=60.0, min_range_m=0.2)

    def on_chair(frame, pose):
        P = frame.world_points()
        local = (P[:, :2] - pose.xy) @ np.array([[math.cos(pose.yaw_rad), -math.sin(pose.yaw_rad)],
                                                 [math.sin(pose.yaw_rad), math.cos(pose.yaw_rad)]])
        inside = np.zeros(len(P), bool)
        for pt in chair_cfg.parts:
            inside |= ((local[:, 0] > pt.x0_m - 0.01) & (local[:, 0] < pt.x1_m + 0.01)
                       & (np.abs(local[:, 1]) < pt.half_width_m + 0.01)
                       & (P[:, 2] > pt.z0_m - 0.01) & (P[:, 2] < pt.z1_m + 0.01))
        return inside.sum()

    with World(empty_scene, chair=chair_cfg, camera=cam) as w:
        hidden = on_chair(w.render(None, noise=False), w.true_pose())
    with World(empty_scene, chair=chair_cfg, camera=cam, camera_sees_chair=True) as w:
        seen = on_chair(w.render(None, noise=False), w.true_pose())
        again = on_chair(w.render(None, noise=False), w.true_pose())
    assert hidden == 0 and seen > 1000 and again == seen


# ----------------------------------------------------------------------------- bad input
@pytest.mark.parametrize("call", [
    lambda w: w.drive(float("nan"), 0.0),
    lambda w: w.drive(0.1, float("inf")),
    lambda w: w.set_wheel_speeds("fast", 1.0),
    lambda w: w.step(-1),
    lambda w: w.step(2.5),
    lambda w: w.teleport((1.0, 2.0, 0.0)),
])
def test_bad_commands_raise_input_errors(empty_scene, call):
    with World(empty_scene) as w:
        with pytest.raises(InputError):
            call(w)
        w.step(1)  # the world is still usable


@pytest.mark.parametrize("dt", [0.0, -0.01, 0.1, float("nan")])
def test_bad_time_step_is_refused(empty_scene, dt):
    with pytest.raises(InputError, match="time_step_s"):
        World(empty_scene, time_step_s=dt)


# ----------------------------------------------------------------------------- bodies added while running
def _crate(x_face_m: float, half_width_m: float = 0.5, depth_m: float = 0.3, height_m: float = 0.6):
    from sim.solids import box_solid
    return box_solid("crate", "box", (x_face_m + depth_m / 2, 0.0, height_m / 2), (depth_m, 2 * half_width_m, height_m))


def test_an_added_solid_stops_the_chair_and_is_named_then_removed(empty_scene, chair_cfg):
    front = max((pt for pt in chair_cfg.parts if pt.z0_m < 0.6), key=lambda pt: pt.x1_m)
    face = front.x1_m + 0.5
    with World(empty_scene, chair=chair_cfg) as w:
        n0 = p.getNumBodies(physicsClientId=w.client)
        w.step(24)
        assert w.contacts() == []
        body = w.add_solid(_crate(face))
        assert w.tags[body].owner == "crate" and w.tags[body].part == "box" and w.tags[body].kind == "obstacle"
        assert p.getNumBodies(physicsClientId=w.client) == n0 + 1 and list(w.added_solids) == [body]
        assert w.contacts() == []  # 0.5 m ahead: not touching yet
        w.drive(0.3, 0.0)
        hits = []
        while not hits and w.sim_time_s < 5.0:
            w.step(1)
            hits = w.contacts()
        assert hits, "the chair never reached the added crate"
        assert (hits[0].other_owner, hits[0].other_part, hits[0].chair_part) == ("crate", "box", front.name)
        assert abs(w.true_pose().x_m + front.x1_m - face) < 0.01
        w.remove_body(body)
        assert w.contacts() == [] and body not in w.tags and w.added_solids == {}
        assert p.getNumBodies(physicsClientId=w.client) == n0
        w.step(240)  # the way is free again: it drives on through where the crate stood
        assert w.true_pose().x_m + front.x1_m > face + 0.15
        assert w.contacts() == []


def test_the_camera_sees_an_added_solid_from_the_next_frame(empty_scene, level_cam):
    d = 1.5
    face = level_cam.mount_x_m + d
    with World(empty_scene, camera=level_cam) as w:
        H, W = level_cam.height_px, level_cam.width_px
        centre = lambda f: f.depth_m[H // 2 - 2:H // 2 + 2, W // 2 - 2:W // 2 + 2]  # noqa: E731
        before = centre(w.render(None, noise=False))
        body = w.add_solid(_crate(face, half_width_m=1.5, height_m=2.5))
        seen = centre(w.render(None, noise=False))
        w.remove_body(body)
        after = centre(w.render(None, noise=False))
    assert np.all(np.isnan(before)) and np.all(np.isnan(after))  # nothing ahead but floor below the view's centre
    assert np.allclose(seen, d, atol=0.02)


def test_a_scene_solid_can_be_removed_and_the_furniture_kind_is_kept(table_scene):
    with World(table_scene) as w:
        legs = [b for b, t in w.tags.items() if t.part == "leg"]
        w.remove_body(legs[0])
        assert sum(1 for t in w.tags.values() if t.part == "leg") == len(legs) - 1
        from sim.solids import box_solid
        body = w.add_solid(box_solid("t1", "leg", (2.0, 0.35, 0.35), (0.05, 0.05, 0.7)))
        assert w.tags[body].kind == "table"  # owned by the scene's table: drawn and reported as its part


@pytest.mark.parametrize("bad", [
    (1.0, 0.0, 0.3),
    dict(kind="sphere"),
    dict(size=(0.3, -0.2, 0.5)),
    dict(size=(0.3, 0.0, 0.5)),
    dict(center=(float("nan"), 0.0, 0.3)),
    dict(yaw_rad=float("inf")),
    dict(kind="cylinder", size=(0.2, 0.4, 0.5)),
    dict(center=("a", 0.0, 0.3)),
])
def test_bad_solids_are_refused(empty_scene, bad):
    solid = bad if isinstance(bad, tuple) else dataclasses.replace(_crate(1.5), **bad)
    with World(empty_scene) as w:
        n0 = p.getNumBodies(physicsClientId=w.client)
        with pytest.raises(InputError, match="add_solid"):
            w.add_solid(solid)
        assert p.getNumBodies(physicsClientId=w.client) == n0


def test_bad_removals_are_refused(empty_scene):
    with World(empty_scene) as w:
        body = w.add_solid(_crate(1.5))
        for bad, why in [(w.floor_id, "floor"), (w.chair.body_id, "wheelchair"), (body + 100, "no static body"),
                         ("1", "body id"), (True, "body id")]:
            with pytest.raises(InputError, match=why):
                w.remove_body(bad)
        w.remove_body(body)
        with pytest.raises(InputError, match="no static body"):
            w.remove_body(body)
        w.step(1)
    with pytest.raises(RuntimeError, match="after close"):
        w.add_solid(_crate(1.5))
