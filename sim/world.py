"""The simulated world: one PyBullet client with the scene, the wheelchair and its depth camera.

Every PyBullet call names this world's client, so several worlds live side by side in one
process without seeing each other.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
import pybullet as p

from common.config import load_stage
from common.errors import InputError
from common.geometry import Pose2D
from common.camera_mount import optical_from_link
from common.range_sensor_config import RangeReading, RangeSensorsConfig
from common.robot import CameraConfig, WheelchairConfig
from sim.camera import DepthFrame, backproject, check_resolution, render_depth_m
from sim.kinect_noise import ideal_depth, kinect_noise
from sim.odometry import WheelOdometry
from sim.range_sensors import RangeSensors, base_transform
from sim.scene import Scene
from sim.solids import Solid
from sim.static_bodies import BodyTag, add_solid, build_static_world, owner_kinds
from sim.wheelchair import ChairBody, base_pose_from_state, limit_wheel_speeds, load_wheelchair, unicycle_to_wheels

GRAVITY_MPS2 = 9.81


@dataclass(frozen=True)
class Contact:
    """The chair (or its user) touching something other than the floor, at one simulation instant."""

    time_s: float
    chair_part: str   # link name: a body part ("knees", "footrest", ...), "wheel_left", "caster_0_right", ...
    other_owner: str  # furniture id
    other_part: str   # "leg", "top", "panel", "seat", "wall", ...
    distance_m: float  # signed separation; negative is penetration
    position_m: tuple[float, float, float]  # world point on the chair

    def to_dict(self) -> dict:
        return {"time_s": self.time_s, "chair_part": self.chair_part, "other_owner": self.other_owner,
                "other_part": self.other_part, "distance_m": self.distance_m, "position_m": list(self.position_m)}


def _finite(name: str, *values: float) -> None:
    for v in values:
        if isinstance(v, bool) or not isinstance(v, (int, float, np.floating, np.integer)) or not math.isfinite(v):
            raise InputError(f"{name}: expected finite numbers, got {values!r}")


def _check_solid(s: Solid) -> None:
    name = f"World.add_solid: solid {s.part!r} of {s.owner!r}"
    if s.kind not in ("box", "cylinder"):
        raise InputError(f"{name}: kind must be 'box' or 'cylinder', got {s.kind!r}")
    try:
        values = [float(v) for v in (*s.center, *s.size, s.yaw_rad)]
    except (TypeError, ValueError):
        raise InputError(f"{name}: center, size and yaw_rad must be numbers") from None
    if len(s.center) != 3 or len(s.size) != 3 or not all(math.isfinite(v) for v in values):
        raise InputError(f"{name}: center and size must be 3 finite numbers each, yaw_rad finite")
    if min(s.size) <= 0.0:
        raise InputError(f"{name}: every size must be > 0 m, got {tuple(s.size)}")
    if s.kind == "cylinder" and not math.isclose(s.size[0], s.size[1]):
        raise InputError(f"{name}: an upright cylinder has size (2r, 2r, h), got {tuple(s.size)}")


class World:
    """A scene, the wheelchair on its floor and the mast Kinect, in one PyBullet DIRECT client.

    Use as a context manager (or call `close()`)."""

    def __init__(self, scene: Scene, chair: WheelchairConfig | None = None, camera: CameraConfig | None = None,
                 start: Pose2D | None = None, time_step_s: float = 1.0 / 240.0, camera_sees_chair: bool = False,
                 range_sensors: RangeSensorsConfig | None = None):
        _finite("World: time_step_s", time_step_s)
        # Up to 50 ms the chair still drives its commands (measured on a 0.5 m/s, 0.5 rad/s arc),
        # but odometry over 2 s drifts 3 cm at 50 ms against 0.2 mm at the default 1/240 s.
        if not 0.0 < time_step_s <= 0.05:
            raise InputError(f"World: time_step_s must be in (0, 0.05] s, got {time_step_s}")
        self.scene = scene
        self.chair_config = chair if chair is not None else load_stage(WheelchairConfig, "wheelchair")
        self.camera_config = camera if camera is not None else load_stage(CameraConfig, "camera")
        self.time_step_s = float(time_step_s)
        # The camera is mounted behind the user; seeing its own chair would only hide the scene,
        # and perception would have to crop it again (a robot self-filter), so by default it does not.
        self.camera_sees_chair = bool(camera_sees_chair)
        # The range sensors' config is read on first use, so a world that never asks costs nothing more.
        self._range_config, self._ranges = range_sensors, None
        start = start if start is not None else scene.wheelchair_start.pose
        self.client = p.connect(p.DIRECT)
        if self.client < 0:
            raise RuntimeError("World: could not start a PyBullet DIRECT client")
        try:
            self._build(start)
        except BaseException:
            self.close()
            raise

    def _build(self, start: Pose2D) -> None:
        c = self.client
        p.setGravity(0, 0, -GRAVITY_MPS2, physicsClientId=c)
        p.setTimeStep(self.time_step_s, physicsClientId=c)
        self.floor_id, self.tags = build_static_world(c, self.scene)
        self._added: dict[int, Solid] = {}  # bodies added while running (add_solid), by body id
        quat = p.getQuaternionFromEuler([0, 0, start.yaw_rad])
        self.chair: ChairBody = load_wheelchair(c, self.chair_config, self.camera_config,
                                                (start.x_m, start.y_m, 0.0), quat)
        self._chair_visuals = [(d[1], d[7]) for d in p.getVisualShapeData(self.chair.body_id, physicsClientId=c)]
        self._steps = 0
        self.set_wheel_speeds(0.0, 0.0)
        l, r = self._wheel_angles()
        # The encoders: the wheel angles as the odometry reads them. A fault injection may scale what
        # they read (set_encoder_scale): a biased wheel radius, or wheels that slip.
        self._wheels_seen, self._encoders, self._encoder_scale = (l, r), [l, r], (1.0, 1.0)
        self._odom = WheelOdometry(start, self.chair_config.wheel_radius_m, self.chair_config.track_m, l, r)
        # Contacts at the start pose are known before the first step.
        p.performCollisionDetection(physicsClientId=c)

    # ----------------------------------------------------------------- lifetime
    def close(self) -> None:
        if getattr(self, "client", -1) >= 0:
            try:
                p.disconnect(physicsClientId=self.client)
            except p.error:
                pass
            self.client = -1

    def __enter__(self) -> "World":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __del__(self):
        try:
            self.close()
        except Exception:  # interpreter shutdown: pybullet may already be gone
            pass

    def _live(self) -> int:
        if self.client < 0:
            raise RuntimeError("World: used after close()")
        return self.client

    # ----------------------------------------------------------------- time
    @property
    def sim_time_s(self) -> float:
        return self._steps * self.time_step_s

    def step(self, n: int = 1) -> None:
        """Advance the physics by `n` time steps, updating the wheel odometry after each."""
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 0:
            raise InputError(f"World.step: n must be a whole number >= 0, got {n!r}")
        c = self._live()
        for _ in range(int(n)):
            p.stepSimulation(physicsClientId=c)
            self._steps += 1
            self._odom.update(*self._read_encoders())

    # ----------------------------------------------------------------- driving
    def drive(self, v_mps: float, omega_radps: float) -> tuple[float, float]:
        """Command a forward speed and a turn rate (counter-clockwise positive). Returns the wheel
        speeds set, scaled down together if one would exceed `max_wheel_speed_radps`."""
        _finite("World.drive", v_mps, omega_radps)
        return self.set_wheel_speeds(*unicycle_to_wheels(float(v_mps), float(omega_radps), self.chair_config))

    def set_wheel_speeds(self, left_radps: float, right_radps: float) -> tuple[float, float]:
        """Target wheel speeds for the motors (rad/s, positive drives forward); returns the speeds set."""
        _finite("World.set_wheel_speeds", left_radps, right_radps)
        cfg = self.chair_config
        l, r = limit_wheel_speeds(float(left_radps), float(right_radps), cfg.max_wheel_speed_radps)
        p.setJointMotorControlArray(self.chair.body_id, [self.chair.left_wheel_joint, self.chair.right_wheel_joint],
                                    p.VELOCITY_CONTROL, targetVelocities=[l, r],
                                    forces=[cfg.motor_max_torque_nm] * 2, physicsClientId=self._live())
        self._wheel_cmd = (l, r)
        return l, r

    @property
    def wheel_command(self) -> tuple[float, float]:
        return self._wheel_cmd

    def _wheel_angles(self) -> tuple[float, float]:
        s = p.getJointStates(self.chair.body_id, [self.chair.left_wheel_joint, self.chair.right_wheel_joint],
                             physicsClientId=self.client)
        return s[0][0], s[1][0]

    # ----------------------------------------------------------------- state
    def true_pose(self) -> Pose2D:
        """Ground-truth base pose (drive-axle midpoint on the floor)."""
        pos, quat = p.getBasePositionAndOrientation(self.chair.body_id, physicsClientId=self._live())
        xyz, yaw = base_pose_from_state(pos, quat)
        return Pose2D(xyz[0], xyz[1], yaw)

    def base_velocity(self) -> tuple[float, float]:
        """Ground-truth (forward speed m/s, yaw rate rad/s) of the base."""
        lin, ang = p.getBaseVelocity(self.chair.body_id, physicsClientId=self._live())
        yaw = self.true_pose().yaw_rad
        return lin[0] * math.cos(yaw) + lin[1] * math.sin(yaw), ang[2]

    def teleport(self, pose: Pose2D, reset_odometry: bool = True) -> None:
        """Put the chair at `pose` standing still (motors commanded to 0); odometry restarts there unless told not to."""
        if not isinstance(pose, Pose2D):
            raise InputError(f"World.teleport: expected a Pose2D, got {type(pose).__name__}")
        c, b = self._live(), self.chair.body_id
        p.resetBasePositionAndOrientation(b, [pose.x_m, pose.y_m, 0.0], p.getQuaternionFromEuler([0, 0, pose.yaw_rad]),
                                          physicsClientId=c)
        p.resetBaseVelocity(b, [0, 0, 0], [0, 0, 0], physicsClientId=c)
        for j in (self.chair.left_wheel_joint, self.chair.right_wheel_joint):
            angle = p.getJointState(b, j, physicsClientId=c)[0]
            p.resetJointState(b, j, angle, 0.0, physicsClientId=c)
        self.set_wheel_speeds(0.0, 0.0)
        # Contacts at the new pose, without advancing time.
        p.performCollisionDetection(physicsClientId=c)
        if self._ranges is not None:
            self._ranges.forget()  # readings from the old pose no longer hold
        if reset_odometry:
            self.reset_odometry(pose)

    def odometry(self) -> Pose2D:
        """Dead-reckoned pose from the wheel encoders since the start (or the last reset)."""
        return self._odom.pose

    def reset_odometry(self, pose: Pose2D) -> None:
        self._odom.reset(pose, *self._read_encoders())

    def set_encoder_scale(self, left: float = 1.0, right: float = 1.0) -> None:
        """From now on the encoders read each wheel's turning scaled by `left` / `right` (1: exact). A
        wheel whose radius is 6 % larger than the odometry assumes reads as 1.06; wheels slipping by
        30 % turn 1 / 0.7 as far as the chair moves."""
        _finite("World.set_encoder_scale", left, right)
        if left <= 0.0 or right <= 0.0:
            raise InputError(f"World.set_encoder_scale: scales must be positive, got {left!r}, {right!r}")
        self._encoder_scale = (float(left), float(right))

    def _read_encoders(self) -> tuple[float, float]:
        l, r = self._wheel_angles()
        (l0, r0), (sl, sr) = self._wheels_seen, self._encoder_scale
        self._wheels_seen = (l, r)
        self._encoders[0] += (l - l0) * sl
        self._encoders[1] += (r - r0) * sr
        return self._encoders[0], self._encoders[1]

    # ----------------------------------------------------------------- bodies added while running
    def add_solid(self, solid: Solid, kind: str = "obstacle") -> int:
        """Add a static body for `solid` to the running world (an obstacle that appears mid-episode,
        say) and return its body id. Contacts with it name `solid.owner` and `solid.part`; the camera
        sees it from the next frame on. `kind` picks the colour unless the owner is furniture of the
        scene, whose kind it then takes."""
        if not isinstance(solid, Solid):
            raise InputError(f"World.add_solid: expected a sim.solids.Solid, got {type(solid).__name__}")
        _check_solid(solid)
        c = self._live()
        kind = owner_kinds(self.scene).get(solid.owner, str(kind))
        body = add_solid(c, solid, kind)
        self.tags[body] = BodyTag(solid.owner, solid.part, kind)
        self._added[body] = solid
        # Contacts with the new body are known before the next step.
        p.performCollisionDetection(physicsClientId=c)
        return body

    def remove_body(self, body_id: int) -> None:
        """Take a static body out of the world: one added by `add_solid`, or a solid of the scene
        (a chair pulled away). The floor and the wheelchair stay."""
        c = self._live()
        if isinstance(body_id, bool) or not isinstance(body_id, (int, np.integer)):
            raise InputError(f"World.remove_body: expected a body id (int), got {body_id!r}")
        body_id = int(body_id)
        if body_id in (self.floor_id, self.chair.body_id):
            raise InputError(f"World.remove_body: body {body_id} is the {'floor' if body_id == self.floor_id else 'wheelchair'}, "
                             "which cannot be removed")
        if body_id not in self.tags:
            raise InputError(f"World.remove_body: no static body {body_id} in this world "
                             f"(ids: {sorted(b for b in self.tags if b != self.floor_id)})")
        p.removeBody(body_id, physicsClientId=c)
        del self.tags[body_id]
        self._added.pop(body_id, None)
        p.performCollisionDetection(physicsClientId=c)

    def move_body(self, body_id: int, x_m: float, y_m: float, yaw_rad: float = 0.0) -> None:
        """Put a body added by `add_solid` at (x, y, yaw) on the floor: a person walking, a chair pulled
        out. Kinematic: the chair meets it as it stands at each step."""
        if body_id not in self._added:
            raise InputError(f"World.move_body: {body_id!r} is no body added by add_solid")
        _finite("World.move_body", x_m, y_m, yaw_rad)
        sd = self._added[body_id]
        moved = dataclasses.replace(sd, center=(float(x_m), float(y_m), sd.center[2]), yaw_rad=float(yaw_rad))
        c = self._live()
        p.resetBasePositionAndOrientation(body_id, list(moved.center), p.getQuaternionFromEuler([0.0, 0.0, moved.yaw_rad]),
                                          physicsClientId=c)
        self._added[body_id] = moved
        p.performCollisionDetection(physicsClientId=c)

    @property
    def added_solids(self) -> dict[int, Solid]:
        """Solids added by `add_solid` and still present, by body id."""
        return dict(self._added)

    # ----------------------------------------------------------------- contacts
    def contacts(self) -> list[Contact]:
        """Chair-to-anything-but-floor contacts found by the last step (or teleport), one per pair of
        chair link and other body (the deepest point), sorted by depth."""
        c, b = self._live(), self.chair.body_id
        best: dict[tuple[int, int], tuple] = {}
        for cp in p.getContactPoints(bodyA=b, physicsClientId=c):
            other = cp[2]
            if other == self.floor_id or other == b or cp[8] > 0.0:
                continue
            key = (cp[3], other)
            if key not in best or cp[8] < best[key][8]:
                best[key] = cp
        out = []
        for (link, other), cp in best.items():
            tag = self.tags.get(other, BodyTag(f"body{other}", "", ""))
            out.append(Contact(self.sim_time_s, self.chair.link_names.get(link, f"link{link}"), tag.owner, tag.part,
                               float(cp[8]), tuple(float(v) for v in cp[5])))
        return sorted(out, key=lambda k: (k.distance_m, k.chair_part, k.other_owner))

    # ----------------------------------------------------------------- camera
    def camera_pose(self) -> np.ndarray:
        """4x4 T_world_optical of the mast camera as it stands now (optical: x right, y down, z forward)."""
        st = p.getLinkState(self.chair.body_id, self.chair.camera_link, computeForwardKinematics=True,
                            physicsClientId=self._live())
        T = np.eye(4)
        T[:3, :3] = np.array(p.getMatrixFromQuaternion(st[5])).reshape(3, 3)
        T[:3, 3] = st[4]
        return optical_from_link(T)

    def render(self, rng: np.random.Generator | None, noise: bool = True, width_px: int | None = None,
               height_px: int | None = None) -> DepthFrame:
        """A Kinect depth frame from the mast camera.

        With `noise` (and `camera.noise` in the config) the Kinect error model is applied with
        `rng`; without it the frame is the noise-free sensor (still limited to its range and
        incidence). The resolution defaults to the config's; the field of view stays the same."""
        W = self.camera_config.width_px if width_px is None else width_px
        H = self.camera_config.height_px if height_px is None else height_px
        check_resolution(W, H)
        cam = self.camera_config.at_resolution(int(W), int(H))
        noisy = bool(noise) and cam.noise
        if noisy and not isinstance(rng, np.random.Generator):
            raise InputError("World.render: noise is on, so pass rng=np.random.default_rng(seed) (or noise=False)")
        T = self.camera_pose()
        c = self._live()
        if not self.camera_sees_chair:
            self._set_chair_alpha(0.0)
        try:
            depth = render_depth_m(c, T, cam)
        finally:
            if not self.camera_sees_chair:
                self._set_chair_alpha(None)
        depth = kinect_noise(depth, cam, rng) if noisy else ideal_depth(depth, cam)
        return DepthFrame(backproject(depth, cam.intrinsics), depth, T, cam.intrinsics, self.sim_time_s)

    def _set_chair_alpha(self, alpha: float | None) -> None:
        # Fully transparent shapes are skipped by the TINY renderer; None restores the colours.
        for link, rgba in self._chair_visuals:
            colour = list(rgba) if alpha is None else [rgba[0], rgba[1], rgba[2], alpha]
            p.changeVisualShape(self.chair.body_id, link, rgbaColor=colour, physicsClientId=self.client)

    # ----------------------------------------------------------------- range sensors
    def range_readings(self, rng: np.random.Generator) -> tuple[RangeReading, ...]:
        """The latest reading of every range sensor round the base (config/range_sensors.yaml), at the
        chair's true pose: a new measurement, with noise and dropouts from `rng`, once a sensor period
        has passed since the last one, else the last one again (`time_s` says when it was measured)."""
        if not isinstance(rng, np.random.Generator):
            raise InputError("World.range_readings: pass rng=np.random.default_rng(seed)")
        c = self._live()
        if self._ranges is None:
            self._ranges = RangeSensors(self._range_config or load_stage(RangeSensorsConfig, "range_sensors"))
        return self._ranges.latest(c, base_transform(c, self.chair.body_id), rng, self.sim_time_s)
