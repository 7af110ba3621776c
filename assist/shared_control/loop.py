"""A shared-control docking episode: a (scripted) user drives with the joystick, intent inference
works out which perceived location they are heading for, and the planner's command is blended in
by confidence (assist/intent/blend.py) until the chair is docked; or, as the unassisted
baseline, the user drives alone.

The episode reuses the docking episode's perception, map and planner (assist/docking/episode.py); what it
adds is the joystick loop: at each control tick the user's command updates the belief, a new
commitment gets a plan, the robot's command is the tracking law toward that plan, and the blend
decides what the wheels get. The user always has the last word. Besides:
- perceived locations out of the camera's view are remembered (assist/docking/location_memory.py), so a
  seat the chair turned away from stays in the belief;
- the plan is kept while the chair stays near it (planning/replan.py) and redone otherwise;
- with assistance, the blended command passes the safety filter (assist/docking/safety_filter.py): the
  user's share never drives the chair into what the map holds. The baseline has no filter;
- the episode ends when the user is done (UserPolicy.finished: a resting intermittent user is
  not) and the chair has been at rest for a second.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field

import numpy as np

from assist.docking.controller import Reference, kanayama
from assist.docking.episode import Episode
from assist.intent.belief import initial_belief
from assist.intent.config import IntentStageConfig, load_intent_config
from assist.intent.joystick import VelocityCommand, is_input, normalised, to_velocity
from assist.docking.location_memory import remember
from assist.docking.safety_filter import filter_command
from assist.docking.sensing import nearest, odom_to_world
from assist.intent.blend import BlendState, blend
from assist.stack import Stack, load_stack
from assist.evaluation.truth_match import seat_for
from assist.users.route import room_of
from assist.users.scripted import make_user
from common.geometry import Pose2D, angle_diff
from planning.errors import PlanningError
from planning.replan import replan
from sim.oracle import ground_truth
from sim.world import World


@dataclass(frozen=True)
class SharedResult:
    outcome: str                      # docked, stopped (the user let go short of a dock), no_location, timeout
    assisted: bool
    success: bool                     # docked at the intended seat (any seat for a user with no target), no collision
    intended_seat: str | None         # the seat the user heads for at the end (after any change of mind)
    final_seat: str | None            # the true seat the chair ended at (or aimed for)
    inferred_correct: bool | None     # the last commitment was the intended location
    time_to_correct_commit_s: float | None   # from the user's first input to a commitment to the seat then intended
    wrong_commitments: int            # commitments to a seat other than the one intended at that moment
    commitments: int
    lateral_error_m: float | None
    heading_error_deg: float | None
    collisions: tuple = ()
    longitudinal_error_m: float | None = None   # along the approach, + past the dock pose
    input_effort: float = 0.0         # integral of the normalised stick deflection (s)
    input_time_s: float = 0.0         # time with the stick out of its dead zone
    duration_s: float = 0.0
    wall_s: float = 0.0
    # A change of mind (the last one, when the user changes it): when it happened (sim time), and how
    # long after it the belief's top and the commitment were the new seat (None: never).
    change_at_s: float | None = None
    change_top_after_s: float | None = None
    change_commit_after_s: float | None = None
    plans: int = 0                    # plans made (new commitments and replans)
    limited_s: float = 0.0            # time the safety filter slowed or stopped the blended command
    # (t, committed seat, top seat, ((seat, posterior), ...)) every 0.1 s; a location on no true seat
    # is labelled "none@x,y".
    belief_trace: tuple = field(default=(), repr=False)
    intended_trace: tuple = field(default=(), repr=False)   # (t, seat) at each change of the intended seat
    labels: tuple = ()                # seat of each location perceived at the start

    def to_dict(self) -> dict:
        d = {k: getattr(self, k) for k in self.__dataclass_fields__}
        d["collisions"] = [c.to_dict() for c in self.collisions]
        d["belief_trace"] = [{"t_s": t, "committed": c, "top": top, "posterior": dict(ps)}
                             for t, c, top, ps in self.belief_trace]
        d["intended_trace"] = [list(r) for r in self.intended_trace]
        return d


def _progress_index(traj, pose: Pose2D, k0: int, window: int = 60) -> int:
    """Nearest trajectory sample to `pose` at or after k0 (the chair's progress along the plan)."""
    hi = min(len(traj.t_s), k0 + window)
    d = np.hypot(traj.x_m[k0:hi] - pose.x_m, traj.y_m[k0:hi] - pose.y_m)
    return k0 + int(np.argmin(d))


class _Labeller:
    """The true seat (id) each perceived location stands for, cached per location object."""

    def __init__(self, truth, chair):
        self.truth, self.chair, self._cache = truth, chair, {}

    def __call__(self, location: Pose2D, o2w: Pose2D) -> str:
        key = id(location)
        hit = self._cache.get(key)
        if hit is None or hit[0] is not location:
            w = o2w.compose(location)
            ref = seat_for(self.truth, w, self.chair)
            hit = (location, ref.seat_id if ref is not None and ref.seat_id else f"none@{w.x_m:.2f},{w.y_m:.2f}")
            self._cache[key] = hit
        return hit[1]


def _first_at(trace, t0: float, pick, seat: str) -> float | None:
    return next((t - t0 for t, *row in trace if t >= t0 and pick(row) == seat), None)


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
    label = _Labeller(truth, stack.chair)
    with World(scene, stack.chair, stack.camera, start=pose0, time_step_s=stack.episode.sim_time_step_s) as world:
        ep = Episode(world, stack, truth, rng_sense, progress=progress)
        drv, cfg = ep.driver, stack.episode
        free = usable_locations(ep._perceive(full=True))
        o2w = odom_to_world(world.odometry(), world.true_pose())
        labels = tuple(label(c.location, o2w) for c in free)
        if not free:
            return SharedResult("no_location", assisted, False, None, None, None, None, 0, 0, None, None,
                                duration_s=world.sim_time_s, wall_s=time.perf_counter() - t_wall)
        # The user sees the room as it is (the furniture in the odometry frame the poses come in).
        room = room_of(scene.solids(), stack.chair.half_width_m, o2w.inverse(), world.odometry().xy,
                       max(p.z1_m for p in stack.chair.parts))
        user = make_user(user_spec, room)
        shared_planner = dataclasses.replace(stack.planner, replan=dataclasses.replace(
            stack.planner.replan, tracking_tolerance_m=SHARED_TRACKING_TOLERANCE_M))
        belief = initial_belief(free, intent.belief, intent.joystick)
        state = BlendState(sc_cfg)
        plan, plan_serial, k, plan_cand = None, None, 0, None
        first_input = correct_at = None
        commits, wrong, last_commit, n_plans = 0, 0, None, 0
        intended, intended_trace, intended_spec = None, [], None
        misses: dict = {}
        # A fresh detection is the same location as the chosen one within the belief's carry-over gates.
        same_place = (intent.belief.match_distance_m, math.radians(intent.belief.match_heading_deg))
        effort = active_s = limited_s = 0.0
        trace = []
        next_look = 1.0 / cfg.monitor_hz
        outcome, still_s = "timeout", 0.0
        dt = drv.dt
        while world.sim_time_s < timeout_s:
            t = world.sim_time_s
            pose = world.odometry()
            o2w = odom_to_world(pose, world.true_pose())
            fresh, look = None, False
            if t >= next_look:
                look = True
                next_look += 1.0 / cfg.monitor_hz
                seen = usable_locations(ep._perceive(full=False))   # merges the frame into the map, always
                # Past the staging pose the camera sees only the near part of the top, and its edge
                # estimate degrades (as in the docking episode, which refines once there and then
                # keeps that pose): the locations are left as they were.
                if not (plan_cand is not None and past_staging(pose, plan_cand, cfg.refine_window_m)):
                    fresh = free = remember(free, seen, pose, stack.camera, stack.perception.min_height_m,
                                            stack.perception.box_width_m, math.radians(intent.belief.match_heading_deg),
                                            misses, MEMORY_MAX_MISSES, intent.belief.match_distance_m, MEMORY_REFINE_M,
                                            observed=ep.s.observed_edges)
            sample = user.command(t, pose, free, rng_user)
            # The intended seat is where the user's target first resolves, and again after each change of
            # mind; in between the user follows that place from frame to frame.
            goal = getattr(user, "goal", None)
            want = getattr(user, "goal_spec", None)
            if goal is not None and want != intended_spec:
                intended_spec, intended = want, label(goal.location, o2w)
                intended_trace.append((round(t, 3), intended))
            if is_input(sample, intent.joystick):
                first_input = t if first_input is None else first_input
                active_s += dt
                effort += float(np.linalg.norm(normalised(to_velocity(sample, intent.joystick), intent.joystick))) * dt
            belief = belief.update(pose, sample, dt, fresh)
            tgt = belief.committed_target
            # The user may drive off the plan at will. At every look the plan is kept while the chair
            # stays within SHARED_TRACKING_TOLERANCE_M of it and the location has not moved
            # (planning/replan.py); otherwise it is redone from where the chair is. Replanning at
            # every look instead switched between near-equal forward and reverse manoeuvres.
            if plan_cand is not None and fresh is not None:
                plan_cand = nearest(free, plan_cand.location, *same_place) or plan_cand
            if assisted and plan is not None and look and tgt is not None and belief.commit_serial == plan_serial:
                cand = plan_cand
                try:
                    r = replan(ep.s.validity, plan, pose, float(plan.trajectory.t_s[k]), shared_planner,
                               dock=cand.dock_pose, staging=cand.staging_pose, v_mps=drv.last_cmd[0])
                    if not r.kept:
                        plan, plan_cand, k, n_plans = r.plan, cand, 0, n_plans + 1
                except PlanningError:
                    pass
            if tgt is not None and belief.commit_serial != plan_serial:
                plan_serial = belief.commit_serial
                cand = nearest(free, tgt.location, *same_place)
                seat = label(tgt.location, o2w)
                commits += 1
                wrong += int(intended is not None and seat != intended)
                last_commit = seat
                if intended is not None and seat == intended and correct_at is None and first_input is not None:
                    correct_at = t - first_input
                plan, plan_cand, k = None, cand, 0
                if assisted and cand is not None:
                    try:
                        plan = ep._plan(cand, v0=drv.last_cmd[0])
                        n_plans += 1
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
            if assisted:
                u, limited = filter_command(u, pose, ep.s.validity, cfg.brake_decel_mps2, 1.0 / cfg.monitor_hz)
                limited_s += dt if limited else 0.0
            drv._apply(u.v_mps, u.omega_radps, state.phase)
            if len(trace) == 0 or t - trace[-1][0] >= 0.1 - 1e-9:
                names = [label(g.location, o2w) for g in belief.targets]
                post = belief.posterior
                trace.append((round(t, 3), names[belief.committed] if belief.committed is not None else None,
                              names[int(np.argmax(post))] if len(post) else None,
                              tuple((n, round(float(q), 4)) for n, q in zip(names, post))))
            # The episode ends when the user is done and the chair has been at rest for a second:
            # docked if it stands at a dock pose, otherwise the user stopped short.
            moving = abs(u.v_mps) > 1e-3 or abs(u.omega_radps) > 1e-3
            still_s = 0.0 if moving else still_s + dt
            if still_s >= 1.0 and t >= 2.0 and user.finished(t):
                outcome = "stopped"
                break
        final_true = world.true_pose()
        aim = plan_cand.location if (assisted and plan_cand is not None) else None
        if aim is None and getattr(user, "goal", None) is not None:
            aim = user.goal.location
        lat = head = lon = None
        final_seat = None
        if aim is not None:
            ref = seat_for(truth, odom_to_world(world.odometry(), final_true).compose(aim), stack.chair)
            if ref is not None:
                final_seat = ref.seat_id
                rel = final_true.relative_to(ref.dock)
                lat, lon, head = rel.y_m, rel.x_m, math.degrees(angle_diff(final_true.yaw_rad, ref.dock.yaw_rad))
                # Docked: stopped square on the seat's approach line (the loop's docking tolerance) and
                # no deeper than the paper's box, which perception checked free under the edge.
                deepest = stack.perception.box_depth_m - stack.chair.dock_insertion_m
                if outcome == "stopped" and abs(lat) <= cfg.docked_position_tol_m and -SHORT_OF_DOCK_M <= lon <= deepest \
                        and abs(head) <= cfg.docked_heading_tol_deg:
                    outcome = "docked"
        ok = outcome == "docked" and not ep.track.contacts and (intended is None or final_seat == intended)
        change_at = top_after = commit_after = None
        if len(intended_trace) > 1:
            change_at, new_seat = intended_trace[-1]
            top_after = _first_at(trace, change_at, lambda row: row[1], new_seat)
            commit_after = _first_at(trace, change_at, lambda row: row[0], new_seat)
        return SharedResult(outcome, assisted, ok, intended, final_seat,
                            None if intended is None or last_commit is None else last_commit == intended,
                            correct_at, wrong, commits, lat, head, tuple(ep.track.contacts), lon, effort, active_s,
                            world.sim_time_s, time.perf_counter() - t_wall, change_at, top_after, commit_after,
                            n_plans, limited_s, tuple(trace), tuple(intended_trace), labels)


# The user's share of every command pulls the chair off its plan; a fresh plan from each such pose
# may choose another manoeuvre (a back-out where the last one drove in), and re-planning at the
# planner's own 0.10 m made the chair shuttle. Kanayama tracking of the nearest point of the plan
# takes such offsets back; a new plan is made beyond this.
SHARED_TRACKING_TOLERANCE_M = 0.25
# A user who lets go this far short of the dock pose still counts as docked: the footrest is then
# 0.33 m under the edge instead of the 0.38 m of config/wheelchair.yaml's dock_insertion_m.
SHORT_OF_DOCK_M = 0.05


# A location in view but not detected is dropped after two looks in a row (1 s at the 2 Hz monitor):
# on the workbenches a single 320 x 240 frame often saw only part of the long free edge and listed
# one box where there are two, which took the user's commitment away for a look.
MEMORY_MAX_MISSES = 2
# A fresh box this close to a remembered place that the frame saw free is its re-detection and
# moves it; one further off but overlapping it is the place seen from a narrower view, and the
# place stays put (assist/docking/location_memory.py). The design's pose tolerance.
MEMORY_REFINE_M = 0.10


def past_staging(pose: Pose2D, cand, window_m: float) -> bool:
    """Is the chair more than `window_m` past the candidate's staging pose, near its approach line?"""
    rel = pose.relative_to(cand.staging_pose)
    return rel.x_m > window_m and abs(rel.y_m) <= 0.5 * cand_span(cand)


def cand_span(cand) -> float:
    return math.hypot(cand.dock_pose.x_m - cand.staging_pose.x_m, cand.dock_pose.y_m - cand.staging_pose.y_m)


def usable_locations(candidates) -> tuple:
    """The locations a user may be helped to: seen free, with clear floor space in front."""
    return tuple(c for c in candidates if c.status == "free" and c.floor_clear is not False)
