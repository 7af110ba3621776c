"""Scripted users: joystick policies read from YAML (`config/users/*.yaml`, see docs/users.md).

A user is a policy: `command(t_s, pose, candidates, rng) -> JoystickSample`, called at the
joystick rate with the chair's pose and the docking candidates perceived so far. Three kinds:

- `segments`: timed (forward, turn) deflections, nothing between them;
- `steer`: steers toward a target docking location (pure pursuit on its final approach, see
  `assist.intent.geometry.approach_guide`) with reaction delay, intermittent input, Gaussian noise and
  tremor; `changes` switches the target at given times (a change of mind);
- `none`: never touches the stick.

Policies keep state (the delay line, the on/off phase, the tracked target), so build a fresh one
per episode with `make_user(spec)`. All randomness comes from the `rng` passed in. The specs
(the YAML schema) and their loader are in assist/users/specs.py.
"""

from __future__ import annotations

import math
from collections import deque
from typing import Protocol, Sequence

import numpy as np

from assist.intent.config import IntentConfig
from assist.intent.geometry import DockingTarget, Target, approach_guide, build_targets, match_targets
from assist.intent.joystick import JoystickSample
from assist.users.route import RouteMap, route_aim
from assist.users.specs import NoInputUserSpec, SegmentsUserSpec, SteeringUserSpec, TargetSpec, UserSpec
from common.errors import InputError
from common.geometry import Pose2D, angle_diff

# The user sees the table edges as the belief's default geometry does.
_EDGES = IntentConfig()


class UserPolicy(Protocol):
    # The location the user heads for and the spec it was resolved from (None: a user with no target).
    goal: Target | None
    goal_spec: TargetSpec | None

    def command(self, t_s: float, pose: Pose2D, candidates: Sequence[DockingTarget],
                rng: np.random.Generator) -> JoystickSample: ...

    def finished(self, t_s: float) -> bool:
        """Has the user done all they mean to do (a simulation may end once the chair is at rest)?"""
        ...


def make_user(spec: UserSpec, room: RouteMap | None = None) -> UserPolicy:
    """A fresh policy (with empty state) for one episode. A steering user given the `room` (the
    furniture, in the frame of the poses it will be given) drives round it."""
    if isinstance(spec, SegmentsUserSpec):
        return SegmentsUser(spec)
    if isinstance(spec, SteeringUserSpec):
        return SteeringUser(spec, room)
    if isinstance(spec, NoInputUserSpec):
        return NoInputUser(spec)
    raise TypeError(f"make_user: not a user spec: {type(spec).__name__}")


class NoInputUser:
    goal = goal_spec = None

    def __init__(self, spec: NoInputUserSpec | None = None):
        self.spec = spec or NoInputUserSpec()

    def command(self, t_s, pose, candidates, rng) -> JoystickSample:
        return JoystickSample(t_s, 0.0, 0.0)

    def finished(self, t_s: float) -> bool:
        return True


class SegmentsUser:
    goal = goal_spec = None

    def __init__(self, spec: SegmentsUserSpec):
        self.spec = spec
        self._t0 = np.array([s.t0_s for s in spec.segments])

    def command(self, t_s, pose, candidates, rng) -> JoystickSample:
        i = int(np.searchsorted(self._t0, t_s, side="right")) - 1
        if i >= 0 and t_s < self.spec.segments[i].t1_s:
            s = self.spec.segments[i]
            return JoystickSample(t_s, s.forward, s.turn)
        return JoystickSample(t_s, 0.0, 0.0)

    def finished(self, t_s: float) -> bool:
        return t_s >= self.spec.segments[-1].t1_s


def resolve_target(spec: TargetSpec, candidates: Sequence[DockingTarget]) -> int:
    """Index into `candidates` of the location `spec` names. InputError when it names none."""
    targets = [Target.of(c, i) for i, c in enumerate(candidates)]
    pool = [i for i, t in enumerate(targets) if spec.structure is None or t.structure_id == spec.structure]
    if not pool:
        have = sorted({t.structure_id for t in targets})
        raise InputError(f"user target: no docking candidate on structure {spec.structure!r}; "
                         f"candidates are on: {', '.join(have) or 'nothing'}")
    if spec.near_xy_m is not None:
        xy = np.asarray(spec.near_xy_m)
        return min(pool, key=lambda i: float(np.hypot(*(targets[i].location.xy - xy))))
    if spec.index >= len(pool):
        where = f"on structure {spec.structure!r}" if spec.structure else "in all"
        raise InputError(f"user target: index {spec.index} but there are only {len(pool)} candidates {where}")
    return pool[spec.index]


class SteeringUser:
    """Steers at its target: heading error -> turn, forward proportional to alignment, clipped to
    [-1, 1]; then the reaction delay, the on/off gating, noise and tremor."""

    def __init__(self, spec: SteeringUserSpec, room: RouteMap | None = None):
        self.spec = spec
        self.room = room
        self._delay: deque[tuple[float, float, float]] = deque()
        self._held = (0.0, 0.0)
        self._goal: Target | None = None
        self._goal_spec: TargetSpec | None = None
        self._on: bool | None = None
        self._next_toggle_s = math.inf
        self._phase: np.ndarray | None = None
        self._retries_left = spec.retries
        self._backing_from: Pose2D | None = None   # where the current back-out started
        self._stall: tuple[float, Pose2D] | None = None   # (since, where) while pushing without moving
        self._done = False                         # stopped at the goal for good (until a change of mind)

    @property
    def attempts(self) -> int:
        """Approaches begun so far (1 + back-outs)."""
        return 1 + self.spec.retries - self._retries_left

    def target_spec(self, t_s: float) -> TargetSpec:
        spec = self.spec.target
        for ch in self.spec.changes:
            if t_s >= ch.at_s:
                spec = ch.target
        return spec

    @property
    def goal(self) -> Target | None:
        """The location the user is heading for, as last perceived."""
        return self._goal

    @property
    def goal_spec(self) -> TargetSpec | None:
        """The target `goal` was resolved from (lags `target_spec` until a changed target is seen)."""
        return self._goal_spec

    def _track(self, t_s: float, candidates: Sequence[DockingTarget]) -> Target | None:
        spec = self.target_spec(t_s)
        if not candidates:
            return self._goal
        targets = build_targets(candidates, _EDGES.edge_half_extent_m, _EDGES.match_distance_m,
                                math.radians(_EDGES.match_heading_deg))
        if spec != self._goal_spec:
            k = resolve_target(spec, candidates)
            # A place named by a point is the user's own: until perception lists a location there,
            # they keep heading where they were (or wait, at the start) rather than take another.
            if spec.near_xy_m is not None and float(np.hypot(*(targets[k].location.xy - np.asarray(spec.near_xy_m)))) \
                    > self.spec.track_distance_m:
                return self._goal
            if self._goal_spec is not None:         # a change of mind: a new approach
                self._done, self._backing_from = False, None
            self._goal, self._goal_spec = targets[k], spec
        else:
            m = match_targets([self._goal], targets, self.spec.track_distance_m, math.radians(self.spec.track_heading_deg))
            hit = [j for j, i in enumerate(m) if i is not None]
            if hit:
                self._goal = targets[hit[0]]
        return self._goal

    def steer(self, pose: Pose2D, goal: Target) -> tuple[float, float]:
        """The clean command toward `goal` (no delay or disturbance). With a `room`, a user whose
        straight way to the staging pose is blocked takes the way round (assist/users/route.py)."""
        s = self.spec
        way = None
        if self.room is not None and not self.room.clear_line(pose.xy, goal.staging_pose.xy):
            way = route_aim(self.room, pose, goal.staging_pose.xy, s.route_lookahead_m)
        if way is not None:
            d = way[1] - pose.xy
            err = angle_diff(math.atan2(d[1], d[0]), pose.yaw_rad)
            dist = way[0] + float(np.hypot(*(goal.location.xy - goal.staging_pose.xy)))
        else:
            dist, err = approach_guide(pose, goal, s.lookahead_m, s.corridor_m, s.clearance_m, 0.0, s.side_factor)
        if dist <= s.stop_distance_m:
            return 0.0, 0.0
        turn = float(np.clip(s.turn_gain_per_rad * err, -1.0, 1.0))
        align = max(0.0, 1.0 - abs(err) / math.radians(s.turn_in_place_deg))
        taper = 1.0 if s.slow_down_m <= 0 else min(1.0, dist / s.slow_down_m)
        forward = align * (s.min_forward + (s.cruise - s.min_forward) * taper)
        return float(np.clip(forward, -1.0, 1.0)), turn

    def finished(self, t_s: float) -> bool:
        """Stopped at the target for good: arrived, not backing out, no change of mind to come.
        (A pause of an intermittent user is not the end.)"""
        later = any(ch.at_s > t_s for ch in self.spec.changes)
        return self._done and not later

    def aligned(self, pose: Pose2D, goal: Target) -> bool:
        """Would the user accept stopping here: on the approach line and square to the edge?"""
        rel = pose.relative_to(goal.location)
        return (abs(rel.y_m) <= self.spec.accept_lateral_m
                and abs(math.degrees(rel.yaw_rad)) <= self.spec.accept_heading_deg)

    def _stalled(self, t_s: float, pose: Pose2D) -> bool:
        """Has the user pushed for `stall_s` without the chair moving 2 cm (against the table, or
        held by the assistance's safety filter)? A user then lets go, as at the target."""
        if self._stall is not None:
            p = self._stall[1]
            moved = math.hypot(pose.x_m - p.x_m, pose.y_m - p.y_m) > 0.02 or \
                abs(math.remainder(pose.yaw_rad - p.yaw_rad, 2 * math.pi)) > math.radians(3.0)
        if self._stall is None or moved:
            self._stall = (t_s, pose)
            return False
        return t_s - self._stall[0] >= self.spec.stall_s

    def _decide(self, t_s: float, pose: Pose2D, goal: Target, pushing: bool = True) -> tuple[float, float]:
        """The clean command with the user's own corrections: a user who stops misaligned backs out
        straight by `back_off_m` and steers in again, at most `retries` times."""
        s = self.spec
        if self._backing_from is not None:
            if math.hypot(pose.x_m - self._backing_from.x_m, pose.y_m - self._backing_from.y_m) < s.back_off_m:
                return -s.back_speed, 0.0
            self._backing_from = None
        if self._done:
            return 0.0, 0.0
        clean = self.steer(pose, goal)
        if not pushing:                          # resting: the chair stands still, and that is no stall
            self._stall = None
        if clean != (0.0, 0.0) and not (pushing and self._stalled(t_s, pose)):
            return clean
        self._stall = None
        if self._retries_left > 0 and not self.aligned(pose, goal):
            self._retries_left -= 1
            self._backing_from = pose
            return -s.back_speed, 0.0
        self._done = True
        return 0.0, 0.0

    def _gate(self, t_s: float, rng: np.random.Generator) -> bool:
        s = self.spec
        if s.duty >= 1.0:
            return True
        if s.duty <= 0.0:
            return False
        if self._on is None:
            self._on = bool(rng.random() < s.duty)
            self._next_toggle_s = t_s + self._dwell(rng)
        while t_s >= self._next_toggle_s:
            self._on = not self._on
            self._next_toggle_s += self._dwell(rng)
        return self._on

    def _dwell(self, rng: np.random.Generator) -> float:
        """Exponential on/off durations whose means give the duty cycle over `input_period_s`."""
        s = self.spec
        mean = s.duty * s.input_period_s if self._on else (1.0 - s.duty) * s.input_period_s
        return float(rng.exponential(mean))

    def command(self, t_s: float, pose: Pose2D, candidates: Sequence[DockingTarget],
                rng: np.random.Generator) -> JoystickSample:
        s = self.spec
        if self._phase is None and s.tremor_amplitude > 0:
            self._phase = rng.uniform(0.0, 2 * math.pi, 2)
        on = self._gate(t_s, rng)
        goal = self._track(t_s, candidates)
        clean = self._decide(t_s, pose, goal, on) if goal is not None else (0.0, 0.0)
        # Reaction delay: act now on what was decided reaction_delay_s ago.
        self._delay.append((t_s, *clean))
        while self._delay and self._delay[0][0] <= t_s - s.reaction_delay_s + 1e-9:
            self._held = self._delay.popleft()[1:]
        if not on or self._held == (0.0, 0.0):
            return JoystickSample(t_s, 0.0, 0.0)
        u = np.array(self._held, dtype=float)
        if s.noise_std > 0:
            u += rng.normal(0.0, s.noise_std, 2)
        if s.tremor_amplitude > 0:
            u += s.tremor_amplitude * np.sin(2 * math.pi * s.tremor_frequency_hz * t_s + self._phase)
        u = np.clip(u, -1.0, 1.0)
        return JoystickSample(t_s, float(u[0]), float(u[1]))
