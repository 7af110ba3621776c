"""What one shared-control run measured, computed from its record (assist/shared_control/record.py)
and the ground truth: which true seat each location the chair believed in stands for, the seat the
user wanted (from the scripted user's own target), whether and when the belief committed to it,
wrong commitments, the change of mind, and the final pose against the seat's exact dock pose."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from assist.docking.candidate import odom_to_world
from assist.evaluation.truth_match import seat_for, within_dock_tolerance
from common.geometry import Pose2D, angle_diff



@dataclass(frozen=True)
class SharedResult:
    outcome: str                      # docked, stopped (the user let go short of a dock), no_location, timeout, sensor_fault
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


class Labeller:
    """The true seat (id) each perceived location stands for, fixed when the location object is
    first labelled (with the odometry-to-world transform of that instant); "none@x,y" for a location
    on no true seat."""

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


@dataclass(frozen=True)
class GoalChange:
    """The scripted user's target resolved to a location (first, and after each change of mind)."""

    t_s: float
    location: Pose2D          # odometry frame
    o2w: Pose2D


def _first_at(trace, t0: float, pick, seat: str) -> float | None:
    return next((t - t0 for t, *row in trace if t >= t0 and pick(row) == seat), None)


def _replay(record, goals, label: Labeller):
    """The run's labelled story, in the order it happened (within a tick: the user's goal, the
    commitment, the belief sample): (intended trace, commitment stats, belief trace)."""
    events = sorted([(g.t_s, 0, i) for i, g in enumerate(goals)] + [(c.t_s, 1, i) for i, c in enumerate(record.commitments)]
                    + [(b.t_s, 2, i) for i, b in enumerate(record.belief)], key=lambda e: (e[0], e[1]))
    intended, intended_trace, trace = None, [], []
    wrong, last, correct_at = 0, None, None
    for _, kind, i in events:
        if kind == 0:
            g = goals[i]
            intended = label(g.location, g.o2w)
            intended_trace.append((round(g.t_s, 3), intended))
        elif kind == 1:
            c = record.commitments[i]
            seat = label(c.location, c.o2w)
            wrong += int(intended is not None and seat != intended)
            last = seat
            if intended is not None and seat == intended and correct_at is None and record.first_input_s is not None \
                    and record.first_input_s <= c.t_s:
                correct_at = c.t_s - record.first_input_s
        else:
            b = record.belief[i]
            names = [label(loc, b.o2w) for loc in b.locations]
            trace.append((b.t_s, names[b.committed] if b.committed is not None else None,
                          names[b.top] if b.top is not None else None, tuple(zip(names, b.posterior))))
    return intended, intended_trace, (wrong, last, correct_at), trace


def _final_errors(record, aim, truth, chair, episode_cfg, box_depth_m):
    """(outcome, final seat, lateral, longitudinal, heading deg) of the true final pose against the
    exact dock pose of the true seat `aim` (odometry frame) stands for."""
    outcome = record.outcome
    if aim is None:
        return outcome, None, None, None, None
    final_true = record.final_true
    ref = seat_for(truth, odom_to_world(record.final_odom, final_true).compose(aim), chair)
    if ref is None:
        return outcome, None, None, None, None
    rel = final_true.relative_to(ref.dock)
    lat, lon, head = rel.y_m, rel.x_m, math.degrees(angle_diff(final_true.yaw_rad, ref.dock.yaw_rad))
    if outcome == "stopped" and within_dock_tolerance(lat, lon, head, episode_cfg, chair, box_depth_m):
        outcome = "docked"
    return outcome, ref.seat_id, lat, lon, head


def shared_metrics(record, goals, user_goal: Pose2D | None, truth, stack) -> SharedResult:
    """The run's figures against the ground truth. `goals`: the scripted user's GoalChange list;
    `user_goal`: the user's target at the end (odometry frame), aimed at when the run had no plan."""
    if record.outcome == "no_location":
        return SharedResult(outcome="no_location", assisted=record.assisted, success=False, intended_seat=None,
                            final_seat=None, inferred_correct=None, time_to_correct_commit_s=None, wrong_commitments=0,
                            commitments=0, lateral_error_m=None, heading_error_deg=None,
                            duration_s=record.duration_s, wall_s=record.wall_s)
    label = Labeller(truth, stack.chair)
    labels = tuple(label(c.location, record.start_o2w) for c in record.start_locations)
    intended, intended_trace, (wrong, last, correct_at), trace = _replay(record, goals, label)
    aim = record.aim if record.aim is not None else user_goal
    outcome, final_seat, lat, lon, head = _final_errors(record, aim, truth, stack.chair, stack.episode,
                                                        stack.perception.box_depth_m)
    contacts = tuple(record.track.contacts)
    change_at = top_after = commit_after = None
    if len(intended_trace) > 1:
        change_at, new_seat = intended_trace[-1]
        top_after = _first_at(trace, change_at, lambda row: row[1], new_seat)
        commit_after = _first_at(trace, change_at, lambda row: row[0], new_seat)
    return SharedResult(
        outcome=outcome, assisted=record.assisted,
        success=outcome == "docked" and not contacts and (intended is None or final_seat == intended),
        intended_seat=intended, final_seat=final_seat,
        inferred_correct=None if intended is None or last is None else last == intended,
        time_to_correct_commit_s=correct_at, wrong_commitments=wrong, commitments=len(record.commitments),
        lateral_error_m=lat, heading_error_deg=head, collisions=contacts, longitudinal_error_m=lon,
        input_effort=record.input_effort, input_time_s=record.input_time_s, duration_s=record.duration_s,
        wall_s=record.wall_s, change_at_s=change_at, change_top_after_s=top_after, change_commit_after_s=commit_after,
        plans=record.plans, limited_s=record.limited_s, belief_trace=tuple(trace),
        intended_trace=tuple(intended_trace), labels=labels)
