"""Execute a trajectory on the simulated chair: track it at the controller rate on the chair's own
odometry, watch for new obstacles, record the track and every contact."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from assist.docking.controller import ControllerConfig, Reference, kanayama, settle, tracking_errors
from assist.docking.record import Track
from common.geometry import Pose2D


@dataclass(frozen=True)
class FollowResult:
    status: str              # "done", "blocked", "fault" (the sensor failed), "switch" (the monitor handed over a new
    #                          plan), "timeout", "cancelled"
    t_end_s: float           # sim time at the end
    final_error: tuple[float, float, float]  # along, cross, heading of the goal in the chair's (odometry) frame
    new_plan: object = None  # with "switch"


class Driver:
    """Binds a World, the controller config and a Track; `follow()` runs one trajectory."""

    def __init__(self, world, ctrl: ControllerConfig, track: Track, record_hz: float, deadline_s: float,
                 stop_at_s: float | None = None, truth_pose: Callable[[], Pose2D] | None = None):
        """`truth_pose`: the ground-truth channel (the simulator's true pose), recorded in the track
        beside the odometry and never used to drive; None on a chair that has no such thing."""
        self.world, self.ctrl, self.track = world, ctrl, track
        self.truth_pose = truth_pose
        self.steps = max(1, round(1.0 / (ctrl.rate_hz * world.time_step_s)))
        self.dt = self.steps * world.time_step_s
        self.record_every = max(1, round(1.0 / (record_hz * self.dt)))
        self.deadline_s = deadline_s
        # The user's stop request (sim time): every follow() checks it at each control tick, so the
        # chair starts braking within one tick of it (the monitor runs far less often).
        self.stop_at_s = stop_at_s
        self._events: list = []   # (sim time, fn(world)), due first
        self._tick = 0
        self.last_cmd = (0.0, 0.0)
        self.on_tick: Callable[[], object] | None = None   # called at every control tick (the range sensors)

    def schedule(self, t_s: float, fn: Callable) -> None:
        """Run `fn(world)` at the first control tick at or after sim time `t_s` (e.g. put an obstacle in the
        way while the chair drives; sim.world.World.add_solid)."""
        self._events.append((float(t_s), fn))
        self._events.sort(key=lambda e: e[0])

    def _run_due(self) -> None:
        while self._events and self.world.sim_time_s >= self._events[0][0]:
            self._events.pop(0)[1](self.world)

    def stop_requested(self) -> bool:
        return self.stop_at_s is not None and self.world.sim_time_s >= self.stop_at_s

    def apply(self, v: float, w: float, phase: str) -> None:
        """One control tick: run what is due, read the per-tick sensors, command (v, w), step the world, record."""
        self._run_due()
        if self.on_tick is not None:
            self.on_tick()
        self.world.drive(v, w)
        self.world.step(self.steps)
        self.last_cmd = (v, w)
        self.track.add_contacts(self.world.contacts())
        self._tick += 1
        if self._tick % self.record_every == 0:
            self.record(phase)

    def record(self, phase: str) -> None:
        self.track.t_s.append(self.world.sim_time_s)
        if self.truth_pose is not None:
            self.track.true.append(self.truth_pose().as_tuple())
        self.track.odom.append(self.world.odometry().as_tuple())
        self.track.cmd.append(self.last_cmd)
        self.track.phase.append(phase)

    def brake(self, decel_mps2: float, phase: str) -> None:
        """Ramp the speed down to zero at `decel_mps2`, keeping the curvature."""
        v, w = self.last_cmd
        while abs(v) > 1e-3 and self.world.sim_time_s < self.deadline_s:
            k = max(0.0, abs(v) - decel_mps2 * self.dt) / abs(v)
            v, w = v * k, w * k
            self.apply(v, w, phase)
        for _ in range(max(1, round(0.3 / self.dt))):  # let the chair come to rest
            self.apply(0.0, 0.0, phase)

    def stop_wheels(self) -> None:
        """Last resort, when the loop cannot go on: command zero wheel speed at once, without stepping
        the world (the loop may be failing inside a step)."""
        self.world.drive(0.0, 0.0)
        self.last_cmd = (0.0, 0.0)

    def hold(self, seconds: float, phase: str) -> None:
        for _ in range(max(1, round(seconds / self.dt))):
            self.apply(0.0, 0.0, phase)

    def follow(self, traj, phase: str, monitor: Callable[[Pose2D, float], object] | None = None,
               monitor_every_s: float = 0.5, settle_on_end: bool = True,
               clear_ahead: Callable[[object, float, float], bool] | None = None) -> FollowResult:
        """Track `traj` (planning.types.Trajectory, odometry frame). `monitor(pose, t_traj)` is called
        every `monitor_every_s`: "blocked" or "fault" ends the follow (the caller brakes), a plan (anything with a
        `.trajectory`) is handed back as "switch" without stopping, None goes on. A stop request
        (`stop_at_s`) ends it as "cancelled" at the next tick, still moving (the caller brakes).
        `clear_ahead(traj, t, v)`, checked at every tick: is the plan still free over the chair's
        stopping distance? When not, the follow ends "blocked" at once (the caller brakes)."""
        ctrl = self.ctrl
        goal = Pose2D(float(traj.x_m[-1]), float(traj.y_m[-1]), float(traj.yaw_rad[-1]))
        t, next_check = 0.0, monitor_every_s
        while t <= traj.duration_s:
            if self.world.sim_time_s >= self.deadline_s:
                self.brake(1.0, phase)
                return FollowResult("timeout", self.world.sim_time_s, tracking_errors(self.world.odometry(), _ref(goal)))
            pose = self.world.odometry()
            if self.stop_requested():
                return self._cancelled(pose, goal)
            if monitor is not None and t >= next_check:
                next_check += monitor_every_s
                verdict = monitor(pose, t)
                if verdict in ("blocked", "fault"):
                    return FollowResult(verdict, self.world.sim_time_s, tracking_errors(pose, _ref(goal)))
                if verdict is not None:
                    return FollowResult("switch", self.world.sim_time_s, tracking_errors(pose, _ref(goal)), verdict)
            s = traj.at_time(t)
            if clear_ahead is not None and not clear_ahead(traj, t, s.v_mps):
                return FollowResult("blocked", self.world.sim_time_s, tracking_errors(pose, _ref(goal)))
            v, w = kanayama(pose, Reference(s.x_m, s.y_m, s.yaw_rad, s.v_mps, s.omega_radps), ctrl)
            self.apply(v, w, phase)
            t += self.dt
        if settle_on_end:
            # Straight creep onto the goal's along-track position (controller.settle): it never steers,
            # so it cannot swing the chair into a leg, and it stops within tolerance instead of hunting.
            t_end = self.world.sim_time_s + ctrl.settle_timeout_s
            while self.world.sim_time_s < min(t_end, self.deadline_s):
                pose = self.world.odometry()
                if self.stop_requested():
                    return self._cancelled(pose, goal)
                if abs(tracking_errors(pose, _ref(goal))[0]) <= ctrl.settle_position_m:
                    break
                self.apply(*settle(pose, goal, ctrl), phase)
        self.hold(0.2, phase)
        return FollowResult("done", self.world.sim_time_s, tracking_errors(self.world.odometry(), _ref(goal)))

    def _cancelled(self, pose: Pose2D, goal: Pose2D) -> FollowResult:
        self.record("cancel")   # the pose and speed at the moment of the request, for the brake distance
        return FollowResult("cancelled", self.world.sim_time_s, tracking_errors(pose, _ref(goal)))


def _ref(p: Pose2D) -> Reference:
    return Reference(p.x_m, p.y_m, p.yaw_rad, 0.0, 0.0)
