"""One docking episode as an explicit state machine, wiring sim, perception and planning.

perceive -> choose -> plan -> drive (re-perceiving; refine the dock pose once, at the staging pose)
-> final approach -> confirm -> docked. Named outcomes: docked, no_location, planning_failed,
blocked, timeout, cancelled, sensor_fault (the camera gave no usable frame for
`sensor_fault_wait_s` while the chair stood braked), and misaligned (the approach ended outside
the pose tolerance on every try, by odometry or by the re-perceived table edge). An obstacle on the remaining path stops the chair ("blocked"); blocked means it then found
no way on. A failed approach retreats to the staging pose and tries again, up to `retries` times;
after the last failure the chair is back at the staging pose, never half under a table (the
retreat also runs after a time-out). A cancel request is checked at every control tick and
brakes at once; so does a sensor fault, found at the next look. Whatever fails inside the loop,
the wheels are commanded to zero before the error goes on. Every contact of the chair (or its user) with anything but the floor is
recorded and fails the episode.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass
from enum import Enum

from assist.docking.candidate import Candidate, nearest
from assist.docking.config import EpisodeConfig
from assist.docking.record import EpisodeRecord
from assist.docking.sensing import SensorFault
from assist.docking.stages import DockingStages
from common.geometry import Pose2D, angle_diff
from planning.errors import NoPathFound, PlanningError
from planning.straight import plan_straight


class Outcome(str, Enum):
    DOCKED = "docked"
    NO_LOCATION = "no_location"
    PLANNING_FAILED = "planning_failed"
    BLOCKED = "blocked"
    TIMEOUT = "timeout"
    CANCELLED = "cancelled"
    MISALIGNED = "misaligned"   # reached the dock but outside the pose tolerance after every retry
    SENSOR_FAULT = "sensor_fault"


class _End(Exception):
    def __init__(self, outcome: Outcome, why: str):
        super().__init__(why)
        self.outcome, self.why = outcome, why


@dataclass
class _State:
    candidates: tuple = ()                        # the first perception's locations
    candidates_o2w: Pose2D | None = None
    chosen: Candidate | None = None
    chosen_o2w: Pose2D | None = None              # ground-truth channel, when chosen or refined
    refined: bool = False
    replans: int = 0
    tries: int = 0


class Episode:
    """Runs one episode through its stages; `run()` returns an EpisodeRecord (what happened; the
    evaluation scores it against the ground truth, assist/evaluation/episode_metrics.py)."""

    def __init__(self, stages: DockingStages, *, target: Pose2D | None = None, cancel_at_s: float | None = None):
        """`target`: a docking location (odometry frame) to go to instead of the nearest free one.
        `cancel_at_s`: the user's stop request (sim time), checked at every control tick."""
        self.stages = stages
        self.cfg: EpisodeConfig = stages.cfg
        self.chair = stages.stack.chair
        self.target = target
        self.cancel_at_s = cancel_at_s
        self.driver = stages.driver
        self.state = _State()
        self._fault = ""                  # what the last failed look said

    def _check_cancel(self):
        if self.driver.stop_requested():
            raise _End(Outcome.CANCELLED, f"cancelled by the user at t={self.cancel_at_s:.2f} s")

    def _follow(self, traj, phase: str, **kw):
        """Driver.follow; a stop request (checked at every control tick) ends the episode as cancelled."""
        res = self.driver.follow(traj, phase, **kw)
        if res.status == "cancelled":
            self._check_cancel()
        return res

    def _look(self, full: bool = True) -> tuple:
        """A look that survives a sensor fault (assist/docking/sensing.py frame_fault)."""
        try:
            return self.stages.perceive(full=full)
        except SensorFault as e:
            return self._ride_out(str(e), full)

    def _ride_out(self, why: str, full: bool) -> tuple:
        """The sensor failed: brake to a stop, then look again at the monitor rate while standing, up
        to `sensor_fault_wait_s`; the locations of the first usable look, or the end (sensor_fault)."""
        self.stages.note("sensor_fault", why)
        self.driver.brake(self.cfg.brake_decel_mps2, "brake")
        t_end = self.stages.now_s + self.cfg.sensor_fault_wait_s
        while self.stages.now_s < t_end - 1e-9:
            self.driver.hold(1.0 / self.cfg.monitor_hz, "wait_sensor")
            self._check_cancel()
            try:
                cands = self.stages.perceive(full=full)
            except SensorFault as e:
                why = str(e)
                continue
            self.stages.note("sensor_ok", "a usable frame again")
            return cands
        raise _End(Outcome.SENSOR_FAULT, f"no usable frame within {self.cfg.sensor_fault_wait_s:g} s, stopped: {why}")

    def _confirm_docked(self) -> tuple[bool, str]:
        """Nav2's isDocked, without a marker: from the dock the chair perceives the table edge again
        and checks its heading against the edge's normal. Perception measures the edge relative to
        the camera, so odometry drift on the final approach shows here. Only the heading is checked:
        from under the edge the camera sees too little of the top to place a box along it (13-17 cm
        off on four shipped scenes) but finds its direction within 0.1 deg. Where no edge is found
        again (a round top seen from under its rim), the odometry's judgement stands, and the log says so."""
        c = self.state.chosen
        hit = nearest(self._look(full=True), c.location, self.cfg.match_distance_m, math.radians(self.cfg.match_heading_deg))
        if hit is None:
            self.stages.note("dock_unconfirmed", "the edge was not found again from the dock: odometry's judgement")
            return True, "docked (by odometry; the edge was not found again from the dock)"
        err = math.degrees(angle_diff(hit.location.yaw_rad, self.stages.odometry().yaw_rad))
        if abs(err) <= self.cfg.docked_heading_tol_deg:
            return True, "docked"
        return False, f"the table edge seen from the dock lies {err:+.1f} deg off the chair's heading"

    # ------------------------------------------------------------------ states
    def _choose(self, cands) -> list[Candidate]:
        # A location whose clear floor space is blocked (a chair pulled out in front) is reported, not
        # driven to: the chair would have nowhere to stand.
        usable = [c for c in cands if (c.status == "free" or self.cfg.allow_unobserved) and c.floor_clear is not False]
        if self.target is not None:
            hit = nearest(usable, self.target, self.cfg.match_distance_m, math.radians(self.cfg.match_heading_deg))
            if hit is None:
                raise _End(Outcome.NO_LOCATION, "no perceived free location near the requested one")
            return [hit]
        if not usable:
            why = "no free docking location perceived" + (f" ({len(cands)} unobserved)" if cands else "")
            raise _End(Outcome.NO_LOCATION, why)
        here = self.stages.odometry()
        return sorted(usable, key=lambda c: math.hypot(c.staging_pose.x_m - here.x_m, c.staging_pose.y_m - here.y_m))

    def _plan_first(self, ranked: list[Candidate]):
        errors = []
        for c in ranked:
            try:
                plan = self.stages.plan(c)
            except PlanningError as e:
                errors.append(f"{c.key}: {e}")
                continue
            self.state.chosen, self.state.chosen_o2w = c, self.stages.o2w()
            return plan
        raise _End(Outcome.PLANNING_FAILED, "; ".join(errors[:3]))

    def _refine_due(self, traj, t: float, pose: Pose2D) -> bool:
        """Refine once, when the chair has reached the staging pose and faces the table: perception is
        most accurate there (measured over the shipped scenes: the dock pose's error across the edge
        falls from 1.5-3 cm and up to 2-5 deg at 1-1.5 m before the staging pose to 0.3-0.5 cm and
        under 0.7 deg at it), and the straight final approach is still ahead to absorb a correction."""
        if not self.cfg.refine or self.state.refined:
            return False
        c = self.state.chosen
        t_approach = next((p.t0_s for p in traj.pieces if p.kind == "approach"), 0.0)
        if t < t_approach:
            return False
        rel = pose.relative_to(c.staging_pose)
        return abs(rel.yaw_rad) <= math.radians(self.cfg.match_heading_deg) and rel.x_m <= self.cfg.refine_window_m

    def _refine(self, traj, t: float):
        """Perceive in full at the staging pose; a fresh detection of the chosen location replaces it and
        the chair replans (returns the plan), else it goes on with the current one (None).

        The new plan starts from the reference state of the current trajectory at `t` (on the approach
        line, at its speed), not from the measured pose: the controller is still pulling the chair onto
        that line after the last curve (a few cm behind it), and a plan from the measured pose would
        count that transient as being off the line and back up to a new staging pose. From the
        reference, a refinement within the planner's on-approach tolerance is a straight line on."""
        state, c = self.state, self.state.chosen
        state.refined = True
        fresh = self.stages.perceive(full=True)
        hit = nearest(fresh, c.location, self.cfg.match_distance_m, math.radians(self.cfg.match_heading_deg))
        if hit is None or hit.status != "free":
            self.stages.note("refine_skipped", "the chosen location was not seen again")
            return None
        shift = math.hypot(hit.location.x_m - c.location.x_m, hit.location.y_m - c.location.y_m)
        if shift > self.cfg.refine_max_shift_m:
            self.stages.note("refine_skipped", f"the fresh detection lies {shift * 100:.1f} cm away: another location")
            return None
        try:
            ref = traj.at_time(t)
            plan = self.stages.plan(hit, v0_mps=ref.v_mps, start=ref.pose)
        except PlanningError as e:
            self.stages.note("refine_skipped", f"no plan to the refined pose: {e}")
            return None
        self.stages.note("refine", f"dock pose moved {shift * 100:.1f} cm; {plan.path.length_m:.2f} m via {plan.planner}, "
                    f"{plan.path.cusps} cusp(s)")
        state.chosen, state.chosen_o2w = hit, self.stages.o2w()
        state.replans += 1
        return plan

    def _monitor(self, plan_box: list):
        """Called by the driver while moving: merge fresh frames, refine at the staging pose, and
        answer with "blocked", "fault" (the sensor failed), a new trajectory, or None to go on."""
        def check(pose: Pose2D, t: float):
            traj = plan_box[0].trajectory
            try:
                if self._refine_due(traj, t, pose):
                    plan = self._refine(traj, t)
                    if plan is not None:
                        return plan
                else:
                    self.stages.perceive(full=False)
            except SensorFault as e:
                self._fault = str(e)
                return "fault"
            k = traj.index_at(t)
            if self.stages.validity.first_invalid(traj.poses[k:]) >= 0:
                return "blocked"
            return None
        return check

    def _approach(self):
        """Plan from here and drive to the dock, re-perceiving on the way. An obstacle on the path
        stops the chair and triggers a replan; returns the last follow result."""
        box = [self.stages.plan(self.state.chosen)]
        self.stages.note("drive", f"{box[0].path.length_m:.2f} m via {box[0].planner}, {box[0].path.cusps} cusp(s)")
        stops = 0
        while True:
            res = self._follow(box[0].trajectory, "drive", monitor=self._monitor(box),
                               monitor_every_s=1.0 / self.cfg.monitor_hz, clear_ahead=self.stages.clear_ahead)
            if res.status == "switch":
                box[0] = res.new_plan
                continue
            if res.status == "fault":
                self._ride_out(self._fault, full=True)
                self.state.refined = False       # the refinement may have been the look that failed
                if not self._replan_into(box):
                    return res
                continue
            if res.status != "blocked":
                return res
            self.stages.note("blocked", "obstacle on the path: braking, then replanning")
            self.driver.brake(self.cfg.brake_decel_mps2, "brake")
            self._check_cancel()
            at_dock = self.stages.result_here(self.state.chosen)
            if self.stages.is_docked(at_dock):
                # Stopped for something met in the last centimetres, already within the docking tolerance.
                self.stages.note("stopped_docked", "stopped within the docking tolerance of the dock pose")
                return at_dock
            stops += 1
            self._look(full=True)
            if stops > self.cfg.retries or not self._replan_into(box):
                return res

    def _replan_into(self, box: list) -> bool:
        """A new plan from here to the chosen location into `box`; False (logged) when there is none."""
        try:
            box[0] = self.stages.plan(self.state.chosen)
        except PlanningError as e:
            self.stages.note("replan_failed", str(e))
            return False
        self.state.replans += 1
        return True

    def _on_approach_line(self) -> bool:
        """True when the chair stands between the staging pose and the dock (partly under the table)."""
        c, here = self.state.chosen, self.stages.odometry()
        rel = here.relative_to(c.staging_pose)
        return rel.x_m > 0.05 and abs(rel.y_m) < 0.3

    def _retreat(self) -> None:
        if self.state.chosen is None or not self._on_approach_line():
            return
        self.stages.note("retreat", "back to the staging pose")
        v, here = self.stages.validity, self.stages.odometry()
        try:
            if not v.is_valid_pose(here):
                here = self._back_out(here)
            traj = plan_straight(v, here, self.state.chosen.staging_pose, self.stages.stack.planner)
        except PlanningError as e:
            self.stages.note("retreat_failed", str(e))
            return
        self._follow_past_deadline(traj, "retreat")

    def _back_out(self, here: Pose2D) -> Pose2D:
        """The map says the chair cannot stand where it stands (a few cells of noise grazing its footprint
        under the table, seen from close by): reverse straight along its own heading, ignoring only the
        cells it stands on, to the first pose the map calls free. Straight back keeps the sides where
        they are and only pulls the front away. Returns the pose reached."""
        v = self.stages.validity
        step = v.resolution_m
        back = next((k * step for k in range(1, int(self.chair.staging_distance_m / step) + 1)
                     if v.is_valid_pose(here.advanced(-k * step))), None)
        if back is None:
            raise NoPathFound(here, self.state.chosen.staging_pose, "no free pose straight behind the chair")
        traj = plan_straight(v.without_footprint_at(here), here, here.advanced(-back), self.stages.stack.planner)
        self.stages.note("back_out", f"{back * 100:.0f} cm straight back, off map cells under the chair")
        self._follow_past_deadline(traj, "retreat")
        return self.stages.odometry()

    def _follow_past_deadline(self, traj, phase: str) -> None:
        """Backing out is never cut short by the episode's time budget: a timed-out chair must not stay
        half under the table."""
        d = self.driver
        deadline = d.deadline_s
        d.deadline_s = max(deadline, self.stages.now_s + traj.duration_s + self.stages.stack.controller.settle_timeout_s + 1.0)
        try:
            self._follow(traj, phase, clear_ahead=self.stages.clear_behind)
        finally:
            d.deadline_s = deadline

    def run(self) -> EpisodeRecord:
        t_wall = time.perf_counter()
        try:
            self.stages.note("perceive")
            cands = self._look(full=True)
            self.state.candidates, self.state.candidates_o2w = cands, self.stages.o2w()
            self.stages.note("choose", f"{len(cands)} location(s) perceived")
            ranked = self._choose(cands)
            self.stages.note("plan")
            self._plan_first(ranked)
            self.stages.note("chosen", self.state.chosen.key)
            outcome, why = self._tries()
        except _End as e:
            outcome, why = e.outcome, e.why
            if outcome == Outcome.CANCELLED:
                self.driver.brake(self.cfg.brake_decel_mps2, "brake")
        except BaseException:
            self.driver.stop_wheels()
            raise
        self.stages.note(outcome.value, why)
        self.driver.record("end")
        return self._record(outcome, why, time.perf_counter() - t_wall)

    def _record(self, outcome: Outcome, why: str, wall_s: float) -> EpisodeRecord:
        st, s = self.stages, self.state
        return EpisodeRecord(
            outcome=outcome.value, reason=why, chosen=s.chosen, chosen_o2w=s.chosen_o2w, candidates=s.candidates,
            candidates_o2w=s.candidates_o2w, replans=s.replans, tries=s.tries, log=tuple(st.log),
            perception_ms=tuple(st.perception_ms), planning_ms=tuple(st.planning_ms), plans=tuple(st.plans),
            duration_s=st.now_s, wall_s=wall_s, final_true=st.truth_pose() if st.truth_pose is not None else None,
            track=st.track)

    def _tries(self) -> tuple[Outcome, str]:
        last = None
        while self.state.tries <= self.cfg.retries:
            self.state.tries += 1
            try:
                res = self._approach()
            except PlanningError as e:
                # The plan from here failed: the location became unreachable (or was never).
                self._retreat()
                return (Outcome.BLOCKED, f"blocked, then no way on: {e}") if last == "blocked" else \
                    (Outcome.PLANNING_FAILED, str(e))
            if res.status == "timeout":
                self._retreat()
                return Outcome.TIMEOUT, f"not docked within {self.cfg.timeout_s:g} s"
            if self.stages.is_docked(res):
                ok, why = self._confirm_docked()
                if ok:
                    return Outcome.DOCKED, why
                res = dataclasses.replace(res, status="misaligned")
                self.stages.note("not_docked", why)
            last = res.status
            self.stages.note("retry", f"approach ended {res.status}; final error "
                        f"{100 * math.hypot(*res.final_error[:2]):.1f} cm, {math.degrees(res.final_error[2]):.1f} deg")
            self._retreat()
            self.state.refined = False
            self._look(full=True)
        return (Outcome.BLOCKED, "the path stayed blocked") if last == "blocked" else \
            (Outcome.MISALIGNED, f"not within {self.cfg.docked_position_tol_m * 100:g} cm after {self.state.tries} tries")
