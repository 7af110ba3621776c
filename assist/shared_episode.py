"""A shared-control docking episode: a (scripted) user drives with the joystick, intent inference
works out which perceived location they are heading for, and the planner's command is blended in
by confidence (assist/shared_control.py) until the chair is docked; or, as the unassisted
baseline, the user drives alone.

The episode reuses the docking episode's perception, map and planner (assist/episode.py); what it
adds is the joystick loop: at each control tick the user's command updates the belief, a new
commitment gets a plan, the robot's command is the tracking law toward that plan, and the blend
decides what the wheels get. The user always has the last word.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field

import numpy as np

from assist.controller import Reference, kanayama, tracking_errors
from assist.episode import Episode
from assist.intent import initial_belief
from assist.intent_config import IntentStageConfig, load_intent_config
from assist.joystick import VelocityCommand, is_input, normalised, to_velocity
from assist.sensing import nearest, odom_to_world
from assist.shared_control import BlendState, blend
from assist.stack import Stack, load_stack
from assist.truth_match import seat_for
from assist.users import SteeringUserSpec, make_user, resolve_target
from common.geometry import Pose2D, angle_diff
from planning.errors import PlanningError
from sim.oracle import ground_truth
from sim.world import World


@dataclass(frozen=True)
class SharedResult:
    outcome: str                      # docked, stopped (the user let go short of a dock), no_location, timeout
    assisted: bool
    success: bool                     # docked within the pose tolerance of a true seat, no collision
    intended_seat: str | None
    final_seat: str | None            # the true seat the chair ended at (or aimed for)
    inferred_correct: bool | None     # the last commitment was the intended location
    time_to_correct_commit_s: float | None   # from the user's first input
    wrong_commitments: int
    commitments: int
    lateral_error_m: float | None
    heading_error_deg: float | None
    collisions: tuple = ()
    input_effort: float = 0.0         # integral of the normalised stick deflection (s)
    input_time_s: float = 0.0         # time with the stick out of its dead zone
    duration_s: float = 0.0
    wall_s: float = 0.0
    belief_trace: tuple = field(default=(), repr=False)   # (t, committed index, posterior...)
    labels: tuple = ()                # seat of each candidate index

    def to_dict(self) -> dict:
        d = {k: getattr(self, k) for k in self.__dataclass_fields__}
        d["collisions"] = [c.to_dict() for c in self.collisions]
        d["belief_trace"] = [list(r) for r in self.belief_trace]
        return d


def _progress_index(traj, pose: Pose2D, k0: int, window: int = 60) -> int:
    """Nearest trajectory sample to `pose` at or after k0 (the chair's progress along the plan)."""
    hi = min(len(traj.t_s), k0 + window)
    d = np.hypot(traj.x_m[k0:hi] - pose.x_m, traj.y_m[k0:hi] - pose.y_m)
    return k0 + int(np.argmin(d))


def run_shared_episode(scene, user_spec, *, view: str | None = None, start: Pose2D | None = None, seed: int = 0,
                       assisted: bool = True, stack: Stack | None = None, intent: IntentStageConfig | None = None,
                       timeout_s: float = 60.0, lead_s: float = 0.3, progress=None) -> SharedResult:
    stack = stack or load_stack()
    intent = intent or load_intent_config()
    sc_cfg = intent.shared_control if assisted else dataclasses.replace(intent.shared_control, mode="off")
    pose0 = start if start is not None else (scene.viewpoint(view).pose if view is not None else scene.wheelchair_start.pose)
    truth = ground_truth(scene, stack.chair)
    root = np.random.default_rng(seed)
    rng_sense, rng_user = root.spawn(2)
    t_wall = time.perf_counter()
    with World(scene, stack.chair, stack.camera, start=pose0, time_step_s=stack.episode.sim_time_step_s) as world:
        ep = Episode(world, stack, truth, rng_sense, progress=progress)
        drv, cfg = ep.driver, stack.episode
        free = tuple(c for c in ep._perceive(full=True) if c.status == "free")
        o2w = odom_to_world(world.odometry(), world.true_pose())
        labels = tuple((seat_for(truth, o2w.compose(c.location), stack.chair) or _NoSeat).seat_id for c in free)
        if not free:
            return SharedResult("no_location", assisted, False, None, None, None, None, 0, 0, None, None,
                                duration_s=world.sim_time_s, wall_s=time.perf_counter() - t_wall)
        intended = None
        if isinstance(user_spec, SteeringUserSpec):
            intended = labels[resolve_target(user_spec.target, free)]
        user = make_user(user_spec)
        belief = initial_belief(free, intent.belief, intent.joystick)
        state = BlendState(sc_cfg)
        plan, plan_serial, k, plan_cand = None, None, 0, None
        first_input = correct_at = None
        commits, wrong, last_commit = 0, 0, None
        effort = active_s = 0.0
        trace = []
        next_look = 1.0 / cfg.monitor_hz
        outcome, still_s = "timeout", 0.0
        dt = drv.dt
        while world.sim_time_s < timeout_s:
            t = world.sim_time_s
            pose = world.odometry()
            fresh, look = None, False
            if t >= next_look:
                look = True
                next_look += 1.0 / cfg.monitor_hz
                seen = tuple(c for c in ep._perceive(full=False) if c.status == "free")
                if seen:
                    fresh = free = seen
            sample = user.command(t, pose, free, rng_user)
            if is_input(sample, intent.joystick):
                first_input = t if first_input is None else first_input
                active_s += dt
                effort += float(np.linalg.norm(normalised(to_velocity(sample, intent.joystick), intent.joystick))) * dt
            belief = belief.update(pose, sample, dt, fresh)
            tgt = belief.committed_target
            # The user may drive off the plan at will: it is redone from where the chair is at
            # every look (2 Hz; a plan costs a few ms) and at every new commitment.
            if assisted and plan_cand is not None and look and tgt is not None and belief.commit_serial == plan_serial:
                try:
                    plan, k = ep._plan(nearest(free, plan_cand.location, 0.3, math.radians(20)) or plan_cand,
                                       v0=drv.last_cmd[0]), 0
                except PlanningError:
                    pass
            if tgt is not None and belief.commit_serial != plan_serial:
                plan_serial = belief.commit_serial
                cand = nearest(free, tgt.location, 0.3, math.radians(20))
                seat = (seat_for(truth, odom_to_world(pose, world.true_pose()).compose(tgt.location), stack.chair)
                        or _NoSeat).seat_id
                commits += 1
                wrong += int(intended is not None and seat != intended)
                last_commit = seat
                if intended is not None and seat == intended and correct_at is None and first_input is not None:
                    correct_at = t - first_input
                plan, plan_cand, k = None, cand, 0
                if assisted and cand is not None:
                    try:
                        plan = ep._plan(cand, v0=drv.last_cmd[0])
                    except PlanningError as e:
                        ep._enter("plan_failed", str(e))
            u_robot = None
            if plan is not None:
                traj = plan.trajectory
                k = _progress_index(traj, pose, k)
                s = traj.at_time(min(traj.t_s[k] + lead_s, traj.duration_s))
                u_robot = VelocityCommand(*kanayama(pose, Reference(s.x_m, s.y_m, s.yaw_rad, s.v_mps, s.omega_radps),
                                                    stack.controller))
            u, state = blend(sample, u_robot, belief, state)
            drv._apply(u.v_mps, u.omega_radps, state.phase)
            if len(trace) == 0 or t - trace[-1][0] >= 0.1 - 1e-9:
                trace.append((round(t, 3), belief.committed, *np.round(belief.posterior, 4).tolist()))
            # The episode ends when the chair has been at rest for a second after moving: docked
            # if it stands at a dock pose, otherwise the user stopped short.
            moving = abs(u.v_mps) > 1e-3 or abs(u.omega_radps) > 1e-3
            still_s = 0.0 if moving else still_s + dt
            if first_input is not None and still_s >= 1.0 and t - first_input > 2.0:
                outcome = "stopped"
                break
        final_true = world.true_pose()
        aim = plan_cand.location if (assisted and plan_cand is not None) else None
        if aim is None and intended is not None:
            aim = free[resolve_target(user_spec.target, free)].location
        lat = head = None
        final_seat = None
        if aim is not None:
            ref = seat_for(truth, odom_to_world(world.odometry(), final_true).compose(aim), stack.chair)
            if ref is not None:
                final_seat = ref.seat_id
                rel = final_true.relative_to(ref.dock)
                lat, head = rel.y_m, math.degrees(angle_diff(final_true.yaw_rad, ref.dock.yaw_rad))
                if outcome == "stopped" and abs(lat) <= cfg.docked_position_tol_m * 2 and abs(rel.x_m) <= 0.05 \
                        and abs(head) <= cfg.docked_heading_tol_deg * 2:
                    outcome = "docked"
        ok = outcome == "docked" and not ep.track.contacts and lat is not None and abs(lat) <= 0.03 and abs(head) <= 2.0
        return SharedResult(outcome, assisted, ok, intended, final_seat,
                            None if intended is None or last_commit is None else last_commit == intended,
                            correct_at, wrong, commits, lat, head, tuple(ep.track.contacts), effort, active_s,
                            world.sim_time_s, time.perf_counter() - t_wall, tuple(trace), labels)


class _NoSeat:
    seat_id = None
