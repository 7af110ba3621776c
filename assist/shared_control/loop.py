"""The shared-control docking loop: a user drives with the joystick, intent inference works out
which perceived location they are heading for, and the planner's command is blended in by
confidence (assist/intent/blend.py) until the chair is docked; or, as the unassisted baseline, the
user drives alone.

The loop uses the same stages as the autonomous episode (assist/docking/stages.py: perception,
map, planner, driver); what it adds is the joystick loop, one named step each: at each control
tick it looks (at the monitor rate), reads the user, updates the belief, keeps or redoes the plan,
commits, works out the robot's command, blends and drives. The user always has the last word.
Besides:
- perceived locations out of the camera's view are remembered (assist/docking/location_memory.py),
  so a seat the chair turned away from stays in the belief;
- the plan is kept while the chair stays near it (planning/replan.py) and redone otherwise;
- with assistance, the blended command passes the safety filter (assist/docking/safety_filter.py):
  the user's share never drives the chair into what the map holds. The baseline has no filter;
- a frame the camera cannot give (assist/docking/sensing.py frame_fault) brakes the chair to a stop
  whatever the stick says; it goes on at the next usable frame, or ends as sensor_fault after
  config/episode.yaml `sensor_fault_wait_s`;
- the loop ends when the user is done (`finished`: a resting intermittent user is not) and the
  chair has been at rest for a second.
It returns a SharedRecord; which true seats these were is the evaluation's business.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from assist.docking.candidate import nearest
from assist.docking.controller import Reference, kanayama
from assist.docking.location_memory import remember
from assist.docking.safety_filter import filter_command
from assist.docking.sensing import SensorFault
from assist.docking.stages import DockingStages
from assist.intent.belief import initial_belief
from assist.intent.blend import BlendState, blend
from assist.intent.config import IntentStageConfig
from assist.intent.joystick import VelocityCommand, is_input, normalised, to_velocity
from assist.shared_control.record import BeliefSample, Commitment, SharedRecord
from common.geometry import Pose2D
from planning.errors import PlanningError
from planning.replan import replan

# The user's share of every command pulls the chair off its plan; a fresh plan from each such pose
# may choose another manoeuvre (a back-out where the last one drove in), and re-planning at the
# planner's own 0.10 m made the chair shuttle. Kanayama tracking of the nearest point of the plan
# takes such offsets back; a new plan is made beyond this.
SHARED_TRACKING_TOLERANCE_M = 0.25
# A location in view but not detected is dropped after two looks in a row (1 s at the 2 Hz monitor):
# on the workbenches a single 320 x 240 frame often saw only part of the long free edge and listed
# one box where there are two, which took the user's commitment away for a look.
MEMORY_MAX_MISSES = 2
# A fresh box this close to a remembered place that the frame saw free is its re-detection and
# moves it; one further off but overlapping it is the place seen from a narrower view, and the
# place stays put (assist/docking/location_memory.py). The design's pose tolerance.
MEMORY_REFINE_M = 0.10
BELIEF_SAMPLE_S = 0.1      # the record's belief trace rate
REST_S = 1.0               # the chair at rest this long, with the user done, ends the loop


class SharedLoop:
    """One shared-control run through `stages`. `user` is the input device: `command(t_s, pose,
    locations) -> JoystickSample` and `finished(t_s) -> bool`."""

    def __init__(self, stages: DockingStages, user, intent: IntentStageConfig, *, assisted: bool = True,
                 timeout_s: float = 60.0, lead_s: float = 0.3):
        self.st, self.user, self.intent = stages, user, intent
        self.assisted, self.timeout_s, self.lead_s = assisted, timeout_s, lead_s
        self.cfg, self.drv = stages.cfg, stages.driver
        self.blend_cfg = intent.shared_control if assisted else dataclasses.replace(intent.shared_control, mode="off")
        self.planner = dataclasses.replace(stages.stack.planner, replan=dataclasses.replace(
            stages.stack.planner.replan, tracking_tolerance_m=SHARED_TRACKING_TOLERANCE_M))
        # A fresh detection is the same location as the chosen one within the belief's carry-over gates.
        self.same_place = (intent.belief.match_distance_m, math.radians(intent.belief.match_heading_deg))
        self.plan = self.plan_serial = self.plan_cand = None
        self.k = 0                      # the chair's progress along the plan (sample index)
        self.misses: dict = {}
        self.commitments, self.samples = [], []
        self.first_input_s = None
        self.effort = self.active_s = self.limited_s = 0.0
        self.n_plans = 0
        self.next_look_s = 1.0 / self.cfg.monitor_hz
        self.fault_since_s = None       # since when the camera has given no usable frame

    def run(self) -> SharedRecord:
        t_wall = time.perf_counter()
        self.free = usable_locations(self.st.perceive(full=True))
        start, start_o2w = self.free, self.st.o2w()
        if not self.free:
            return SharedRecord("no_location", self.assisted, duration_s=self.st.now_s,
                                wall_s=time.perf_counter() - t_wall, track=self.st.track)
        self.belief = initial_belief(self.free, self.intent.belief, self.intent.joystick)
        self.blend_state = BlendState(self.blend_cfg)
        try:
            outcome = self._ticks()
        except BaseException:
            self.drv.stop_wheels()      # whatever failed, the wheels stop before the error goes on
            raise
        return SharedRecord(
            outcome=outcome, assisted=self.assisted, start_locations=start, start_o2w=start_o2w,
            commitments=tuple(self.commitments), belief=tuple(self.samples), first_input_s=self.first_input_s,
            input_effort=self.effort, input_time_s=self.active_s, limited_s=self.limited_s, plans=self.n_plans,
            aim=self.plan_cand.location if (self.assisted and self.plan_cand is not None) else None,
            final_odom=self.st.odometry(), final_true=self.st.truth_pose() if self.st.truth_pose else None,
            duration_s=self.st.now_s, wall_s=time.perf_counter() - t_wall, track=self.st.track)

    def _ticks(self) -> str:
        """Control ticks until the user is done and the chair at rest ("stopped"), or the time is up."""
        still_s, dt = 0.0, self.drv.dt
        while self.st.now_s < self.timeout_s:
            t, pose, o2w = self.st.now_s, self.st.odometry(), self.st.o2w()
            look = t >= self.next_look_s
            fresh = self._look(pose) if look else None
            sample = self.user.command(t, pose, self.free)
            self._read_input(t, sample, dt)
            self.belief = self.belief.update(pose, sample, dt, fresh)
            tgt = self.belief.committed_target
            if self.plan_cand is not None and fresh is not None:
                self.plan_cand = nearest(self.free, self.plan_cand.location, *self.same_place) or self.plan_cand
            if self.assisted and self.plan is not None and look and tgt is not None \
                    and self.belief.commit_serial == self.plan_serial:
                self._keep_or_replan(pose)
            if tgt is not None and self.belief.commit_serial != self.plan_serial:
                self._commit(t, tgt, o2w)
            u, self.blend_state = blend(sample, self._robot_command(pose), self.belief, self.blend_state)
            if self.fault_since_s is not None:
                if t - self.fault_since_s >= self.cfg.sensor_fault_wait_s - 1e-9:
                    self.drv.brake(self.cfg.brake_decel_mps2, "brake")
                    return "sensor_fault"
                u = self._braking(dt)
            elif self.assisted:
                # The rear range sensors guard reversing, where the mast camera has never looked.
                ranges = self.st.ranges if u.v_mps < 0.0 else None
                u, limited = filter_command(u, pose, self.st.validity, self.cfg.brake_decel_mps2, 1.0 / self.cfg.monitor_hz,
                                            ranges=ranges, chair=self.st.stack.chair)
                self.limited_s += dt if limited else 0.0
            self.drv.apply(u.v_mps, u.omega_radps, self.blend_state.phase)
            self._sample_belief(t, o2w)
            moving = abs(u.v_mps) > 1e-3 or abs(u.omega_radps) > 1e-3
            still_s = 0.0 if moving else still_s + dt
            if still_s >= REST_S and t >= 2.0 and self.user.finished(t):
                return "stopped"
        return "timeout"

    def _look(self, pose: Pose2D):
        """Perceive (the frame is merged into the map, always) and update the remembered locations;
        returns them, or None when the chair is past the staging pose of the location it is docking at:
        there the camera sees only the near part of the top and its edge estimate degrades (as in the
        docking episode, which refines once there and then keeps that pose)."""
        self.next_look_s += 1.0 / self.cfg.monitor_hz
        try:
            seen = usable_locations(self.st.perceive(full=False))
        except SensorFault as e:
            if self.fault_since_s is None:
                self.fault_since_s = self.st.now_s
                self.st.note("sensor_fault", str(e))
            return None
        if self.fault_since_s is not None:
            self.fault_since_s = None
            self.st.note("sensor_ok", "a usable frame again")
        if self.plan_cand is not None and past_staging(pose, self.plan_cand, self.cfg.refine_window_m):
            return None
        stack, b = self.st.stack, self.intent.belief
        self.free = remember(self.free, seen, pose, stack.camera, stack.perception.min_height_m,
                             stack.perception.box_width_m, math.radians(b.match_heading_deg), self.misses,
                             MEMORY_MAX_MISSES, b.match_distance_m, MEMORY_REFINE_M, observed=self.st.observed_edges)
        return self.free

    def _braking(self, dt: float) -> VelocityCommand:
        """While the camera is out the chair brakes to a stop at the loop's braking deceleration,
        keeping its curvature, whatever the stick says, and stands until a usable frame comes."""
        v, w = self.drv.last_cmd
        if abs(v) <= 1e-3:
            return VelocityCommand(0.0, 0.0)
        k = max(0.0, abs(v) - self.cfg.brake_decel_mps2 * dt) / abs(v)
        return VelocityCommand(v * k, w * k)

    def _read_input(self, t: float, sample, dt: float) -> None:
        js = self.intent.joystick
        if is_input(sample, js):
            self.first_input_s = t if self.first_input_s is None else self.first_input_s
            self.active_s += dt
            self.effort += float(np.linalg.norm(normalised(to_velocity(sample, js), js))) * dt

    def _keep_or_replan(self, pose: Pose2D) -> None:
        """The user may drive off the plan at will. At every look the plan is kept while the chair
        stays within SHARED_TRACKING_TOLERANCE_M of it and the location has not moved
        (planning/replan.py); otherwise it is redone from where the chair is. Replanning at every
        look instead switched between near-equal forward and reverse manoeuvres."""
        cand = self.plan_cand
        try:
            r = replan(self.st.validity, self.plan, pose, float(self.plan.trajectory.t_s[self.k]), self.planner,
                       dock=cand.dock_pose, staging=cand.staging_pose, v_mps=self.drv.last_cmd[0])
        except PlanningError:
            return
        if not r.kept:
            self.plan, self.plan_cand, self.k = r.plan, cand, 0
            self.n_plans += 1

    def _commit(self, t: float, tgt, o2w: Pose2D | None) -> None:
        """A new commitment: recorded, and with assistance given a plan from the same planner."""
        self.plan_serial = self.belief.commit_serial
        cand = nearest(self.free, tgt.location, *self.same_place)
        self.commitments.append(Commitment(t, tgt.location, o2w))
        self.plan, self.plan_cand, self.k = None, cand, 0
        if self.assisted and cand is not None:
            try:
                self.plan = self.st.plan(cand, v0_mps=self.drv.last_cmd[0])
                self.n_plans += 1
            except PlanningError as e:
                self.st.note("plan_failed", str(e))

    def _robot_command(self, pose: Pose2D) -> VelocityCommand | None:
        """The tracking law toward the plan, `lead_s` ahead of the chair's progress along it."""
        if self.plan is None:
            return None
        traj = self.plan.trajectory
        self.k = progress_index(traj, pose, self.k)
        s = traj.at_time(min(traj.t_s[self.k] + self.lead_s, traj.duration_s))
        return VelocityCommand(*kanayama(pose, Reference(s.x_m, s.y_m, s.yaw_rad, s.v_mps, s.omega_radps),
                                         self.st.stack.controller))

    def _sample_belief(self, t: float, o2w: Pose2D | None) -> None:
        if self.samples and t - self.samples[-1].t_s < BELIEF_SAMPLE_S - 1e-9:
            return
        b = self.belief
        post = b.posterior
        self.samples.append(BeliefSample(round(t, 3), tuple(g.location for g in b.targets), b.committed,
                                         int(np.argmax(post)) if len(post) else None,
                                         tuple(round(float(q), 4) for q in post), o2w))


def progress_index(traj, pose: Pose2D, k0: int, window: int = 60) -> int:
    """Nearest trajectory sample to `pose` at or after k0 (the chair's progress along the plan)."""
    hi = min(len(traj.t_s), k0 + window)
    d = np.hypot(traj.x_m[k0:hi] - pose.x_m, traj.y_m[k0:hi] - pose.y_m)
    return k0 + int(np.argmin(d))


def past_staging(pose: Pose2D, cand, window_m: float) -> bool:
    """Is the chair more than `window_m` past the candidate's staging pose, near its approach line?"""
    rel = pose.relative_to(cand.staging_pose)
    return rel.x_m > window_m and abs(rel.y_m) <= 0.5 * approach_length_m(cand)


def approach_length_m(cand) -> float:
    """From the staging pose to the dock pose."""
    return math.hypot(cand.dock_pose.x_m - cand.staging_pose.x_m, cand.dock_pose.y_m - cand.staging_pose.y_m)


def usable_locations(candidates) -> tuple:
    """The locations a user may be helped to: seen free, with clear floor space in front."""
    return tuple(c for c in candidates if c.status == "free" and c.floor_clear is not False)
