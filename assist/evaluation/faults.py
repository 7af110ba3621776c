"""Faults injected by name and time into a simulated episode, for `dockassist experiment faults`.

The loop never knows: frame faults change what the camera returns (`FaultyWorld.render`), encoder
faults what the wheel odometry reads (`World.set_encoder_scale`), body faults put things in the
world while the chair drives (`World.add_solid`, `World.move_body`), and a planner fault takes the
planner's time away (`faulty_stack`). All randomness comes from a generator of the harness's own,
so a fault leaves the loop's random stream as it was.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from common.errors import InputError
from common.geometry import Pose2D
from sim.camera import DepthFrame
from sim.solids import box_solid, cylinder_solid

# What each kind does, and what its `magnitude` means.
FAULT_KINDS = {
    "blackout": "every pixel NaN (magnitude unused)",
    "sparse": "only `magnitude` valid pixels left, the rest NaN",
    "noise": "extra Gaussian depth noise, sigma `magnitude` m",
    "stale": "the last frame from before the fault returned again and again",
    "camera_pose": "the camera pitched `magnitude` deg more than the chair assumes",
    "lose_table": "no return from anything above 0.55 m (a glossy top): perception loses the table",
    "odometry_bias": "the right encoder reads `magnitude` (0.06: 6 %) too much",
    "wheel_slip": "both wheels slip by `magnitude` (0.3: the encoders read 1 / 0.7 of the motion)",
    "obstacle": "a 0.4 x 0.4 x 0.8 m box appears 1.2 m ahead of the chair",
    "person": "a person (0.25 m radius, 1.7 m tall) walks across 1.5 m ahead at `magnitude` m/s, then stands",
    "chair_onto_seat": "a chair is put in the clear floor space of the nearest free seat",
    "planner_timeout": "the planner's search gets no time, and direct curves are not tried first",
}
FRAME_FAULTS = ("blackout", "sparse", "noise", "stale", "camera_pose", "lose_table")
TABLE_Z_M = 0.55   # above the seats of the shipped chairs (0.45 m), below every shipped top (0.68 m and up)


@dataclass(frozen=True)
class Fault:
    kind: str
    t0_s: float = 0.0
    duration_s: float = math.inf
    magnitude: float = 0.0

    def __post_init__(self):
        if self.kind not in FAULT_KINDS:
            raise InputError(f"fault {self.kind!r}: unknown; one of {', '.join(FAULT_KINDS)}")

    def active(self, t_s: float) -> bool:
        return self.t0_s <= t_s < self.t0_s + self.duration_s


class FaultyWorld:
    """A World whose camera, encoders and bodies suffer the given faults; everything else is the
    world's own."""

    def __init__(self, world, faults, rng: np.random.Generator, truth=None):
        self._world, self.faults, self._rng, self._truth = world, tuple(faults), rng, truth
        self._held: DepthFrame | None = None
        self._bodies: dict = {}            # fault -> body id
        self._encoder_faulty = False

    def __getattr__(self, name):
        return getattr(self._world, name)

    # ------------------------------------------------------------------ camera
    def render(self, rng, *args, **kw) -> DepthFrame:
        frame = self._world.render(rng, *args, **kw)
        t = self._world.sim_time_s
        for f in self.faults:
            if f.kind in FRAME_FAULTS and f.active(t):
                frame = self._spoil(frame, f)
        if not any(f.kind == "stale" and f.active(t) for f in self.faults):
            self._held = frame
        return frame

    def _spoil(self, frame: DepthFrame, f: Fault) -> DepthFrame:
        d = np.array(frame.depth_m, dtype=np.float32)
        if f.kind == "stale":
            return self._held if self._held is not None else frame
        if f.kind == "blackout":
            d[:] = np.nan
        elif f.kind == "sparse":
            valid = np.flatnonzero(np.isfinite(d))
            keep = self._rng.choice(valid, size=min(len(valid), int(f.magnitude)), replace=False) if len(valid) else valid
            mask = np.zeros(d.size, bool)
            mask[keep] = True
            d.ravel()[~mask] = np.nan
        elif f.kind == "noise":
            d = d + self._rng.normal(0.0, f.magnitude, d.shape).astype(np.float32)
            d[d <= 0.0] = np.nan
        elif f.kind == "lose_table":
            P = frame.points.reshape(-1, 3).astype(np.float64)
            z = P @ frame.T_world_camera[2, :3] + frame.T_world_camera[2, 3]
            d.ravel()[z > TABLE_Z_M] = np.nan
        pts = frame.points * (d / frame.depth_m)[..., None] if f.kind == "noise" else np.where(
            np.isfinite(d)[..., None], frame.points, np.nan)
        if f.kind == "camera_pose":
            a = math.radians(f.magnitude)
            R = np.array([[1.0, 0.0, 0.0], [0.0, math.cos(a), -math.sin(a)], [0.0, math.sin(a), math.cos(a)]])
            pts = (frame.points.reshape(-1, 3) @ R.T).reshape(frame.points.shape)
            d = pts[..., 2].astype(np.float32)
        return DepthFrame(np.ascontiguousarray(pts, dtype=np.float32), d, frame.T_world_camera, frame.intrinsics,
                          frame.stamp_s)

    # ------------------------------------------------------------------ encoders and bodies
    def step(self, n: int = 1) -> None:
        t = self._world.sim_time_s
        self._encoders_at(t)
        for f in self.faults:
            if f.kind in ("obstacle", "person", "chair_onto_seat") and t >= f.t0_s:
                self._body(f, t)
        self._world.step(n)

    def _encoders_at(self, t: float) -> None:
        left = right = 1.0
        for f in self.faults:
            if f.active(t) and f.kind == "odometry_bias":
                right *= 1.0 + f.magnitude
            elif f.active(t) and f.kind == "wheel_slip":
                left, right = left / (1.0 - f.magnitude), right / (1.0 - f.magnitude)
        faulty = (left, right) != (1.0, 1.0)
        if faulty or self._encoder_faulty:
            self._world.set_encoder_scale(left, right)
        self._encoder_faulty = faulty

    def _body(self, f: Fault, t: float) -> None:
        w = self._world
        if f not in self._bodies:
            self._bodies[f] = (w.true_pose(), w.add_solid(self._solid_for(f, w.true_pose()), "obstacle"))
        if f.kind == "person":
            at0, body = self._bodies[f]
            walked = min(t - f.t0_s, f.duration_s) * f.magnitude
            q = at0.compose(Pose2D(1.5, 1.5 - walked, 0.0))
            w.move_body(body, q.x_m, q.y_m)

    def _solid_for(self, f: Fault, pose: Pose2D):
        if f.kind == "obstacle":
            q = pose.compose(Pose2D(1.2, 0.0, 0.0))
            return box_solid("box", "obstacle", (q.x_m, q.y_m, 0.4), (0.4, 0.4, 0.8), q.yaw_rad)
        if f.kind == "person":
            q = pose.compose(Pose2D(1.5, 1.5, 0.0))
            return cylinder_solid("person", "body", (q.x_m, q.y_m), 0.25, 0.0, 1.7)
        seats = [s for s in (self._truth.seats if self._truth is not None else ()) if s.dock_free]
        if not seats:
            raise InputError("fault chair_onto_seat: the scene has no free seat")
        s = min(seats, key=lambda s: math.hypot(s.staging.x_m - pose.x_m, s.staging.y_m - pose.y_m))
        q = s.location.compose(Pose2D(-0.45, 0.0, 0.0))   # in front of the edge, where the chair would stand
        return box_solid("chair_moved", "seat", (q.x_m, q.y_m, 0.45), (0.5, 0.5, 0.9), q.yaw_rad)


def faulty_stack(stack, faults):
    """The stack with the planner faults applied (the others act on the world)."""
    if not any(f.kind == "planner_timeout" for f in faults):
        return stack
    search = dataclasses.replace(stack.planner.search, time_budget_s=1e-6, direct_first=False)
    return dataclasses.replace(stack, planner=dataclasses.replace(stack.planner, search=search))
