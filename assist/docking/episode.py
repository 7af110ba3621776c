"""One docking episode as an explicit state machine, wiring sim, perception and planning.

perceive -> choose -> plan -> drive (re-perceiving; refine the dock pose once, at the staging pose)
-> final approach -> docked. Named outcomes: docked, no_location, planning_failed, blocked,
timeout, cancelled, and misaligned (the approach ended outside the pose tolerance on every
try). An obstacle on the remaining path stops the chair ("blocked"); blocked means it then found
no way on. A failed approach retreats to the staging pose and tries again, up to `retries` times;
after the last failure the chair is back at the staging pose, never half under a table (the
retreat also runs after a time-out). A cancel request is checked at every control tick and
brakes at once. Every contact of the chair (or its user) with anything but the floor is
recorded and fails the episode.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from enum import Enum

import numpy as np

from assist.docking.controller import Reference, tracking_errors
from assist.docking.driver import Driver, FollowResult, Track
from assist.docking.config import EpisodeConfig
from assist.evaluation.episode_metrics import EpisodeResult, SeenLocation, episode_metrics
from assist.docking.sensing import (Candidate, map_points, nearest, observed_segments, oracle_candidates, perceive_in_odometry,
                            odom_to_world)
from assist.docking.perturb import perturb_candidates
from assist.stack import Stack
from common.geometry import Pose2D
from planning.errors import NoPathFound, PlanningError
from planning.occupancy import OccupancyGrid, ObstaclePolygon
from planning.planner import plan_docking
from planning.straight import plan_straight
from planning.validity import StateValidity
from sim.camera import camera_pose_world
from sim.world import World


class Outcome(str, Enum):
    DOCKED = "docked"
    NO_LOCATION = "no_location"
    PLANNING_FAILED = "planning_failed"
    BLOCKED = "blocked"
    TIMEOUT = "timeout"
    CANCELLED = "cancelled"
    MISALIGNED = "misaligned"   # reached the dock but outside the pose tolerance after every retry


class _End(Exception):
    def __init__(self, outcome: Outcome, why: str):
        super().__init__(why)
        self.outcome, self.why = outcome, why


@dataclass
class _State:
    grid: OccupancyGrid
    validity: StateValidity
    candidates: tuple = ()
    candidates_world: tuple = ()                  # SeenLocation of the first perception
    chosen: Candidate | None = None
    chosen_world: Pose2D | None = None
    refined: bool = False
    replans: int = 0
    tries: int = 0
    log: list = field(default_factory=list)       # (sim time, state, note)
    perception_ms: list = field(default_factory=list)
    # The table edges the last frame confirmed (sensing.observed_segments); None with perfect perception.
    observed_edges: tuple | None = None
    planning_ms: list = field(default_factory=list)
    plans: list = field(default_factory=list)     # DockingPlan summaries


class Episode:
    """Runs one episode in `world`; `run()` returns an EpisodeResult."""

    def __init__(self, world: World, stack: Stack, truth, rng: np.random.Generator, *, target=None,
                 progress=None, cancel_at_s: float | None = None, events=()):
        """`events`: (sim time, fn(world)) pairs run at the first control tick at or after their time,
        e.g. an obstacle put in the way (World.add_solid) while the chair drives."""
        self.w, self.k, self.truth, self.rng = world, stack, truth, rng
        self.cfg: EpisodeConfig = stack.episode
        self.target = target
        self.progress = progress
        self.cancel_at_s = cancel_at_s
        self.track = Track()
        self.driver = Driver(world, stack.controller, self.track, self.cfg.record_hz, self.cfg.timeout_s,
                             stop_at_s=cancel_at_s)
        for t_s, fn in events:
            self.driver.schedule(t_s, fn)
        self._merged_solids: set = set()   # oracle perception: bodies added while running, already in the map
        odom = world.odometry()
        half = self.cfg.map_half_size_m
        bounds = (odom.x_m - half, odom.y_m - half, odom.x_m + half, odom.y_m + half)
        grid = OccupancyGrid.empty(bounds, stack.planner.grid)
        self.s = _State(grid, StateValidity(grid, stack.chair))

    # ------------------------------------------------------------------ helpers
    def _enter(self, state: str, note: str = "") -> None:
        self.s.log.append((round(self.w.sim_time_s, 3), state, note))
        if self.progress:
            self.progress(f"[episode] t={self.w.sim_time_s:6.2f}s  {state}{'  ' + note if note else ''}")

    def _perceive(self, full: bool = True) -> tuple:
        """Perceive a frame, merge its obstacles into the map; returns the candidates (odometry frame)."""
        cfg, w = self.cfg, self.w
        odom, true = w.odometry(), w.true_pose()
        if self.k.episode.perception == "oracle":
            # Perfect perception: the scene's exact solids at the first call, and every solid added to the
            # world since (World.add_solid) as soon as it is there.
            solids = [] if self.s.candidates else list(w.scene.solids())
            added = getattr(w, "added_solids", {})
            solids += [sd for b, sd in added.items() if b not in self._merged_solids]
            self._merged_solids |= set(added)
            if solids:
                w2o = odom_to_world(odom, true).inverse()
                obst = [ObstaclePolygon(np.array([w2o.compose(Pose2D(x, y, 0)).as_tuple()[:2] for x, y in sd.footprint()]),
                                        sd.z_min, sd.z_max, f"{sd.owner} {sd.part}") for sd in solids]
                self._set_grid(self.s.grid.with_polygons(obst))
            self.s.observed_edges = None
            return self._with_error(oracle_candidates(self.truth, odom, true))
        t0 = time.perf_counter()
        frame = w.render(self.rng) if full else w.render(self.rng, width_px=cfg.monitor_width_px,
                                                         height_px=cfg.monitor_height_px)
        result, cands, pts = perceive_in_odometry(frame, odom, w.camera_config, self.k.perception, self.k.chair, self.rng)
        self.s.perception_ms.append((time.perf_counter() - t0) * 1e3)
        self.s.observed_edges = observed_segments(result)
        self._set_grid(self.s.grid.with_points(map_points(pts, camera_pose_world(odom, w.camera_config),
                                                          w.camera_config, cfg)))
        return self._with_error(cands)

    def _with_error(self, cands) -> tuple:
        """Injected perception error (config `location_error`), for studies of its effect; none by default."""
        return perturb_candidates(cands, self.cfg.location_error, self.k.chair, self.rng)

    def _set_grid(self, grid: OccupancyGrid) -> None:
        self.s.grid = grid
        self.s.validity = StateValidity(grid, self.k.chair)

    def _plan(self, c: Candidate, v0: float = 0.0, start: Pose2D | None = None):
        t0 = time.perf_counter()
        start = start if start is not None else self.w.odometry()
        try:
            plan = plan_docking(self.s.validity, start, c.dock_pose, c.staging_pose, self.k.planner, v0_mps=v0)
        finally:
            self.s.planning_ms.append((time.perf_counter() - t0) * 1e3)
        self.s.plans.append(plan.summary())
        self.track.planned.append(("plan", plan.trajectory.poses.copy()))
        self.track.planned_at.append((self.w.sim_time_s, odom_to_world(self.w.odometry(), self.w.true_pose())))
        return plan

    def _check_cancel(self):
        if self.driver.stop_requested():
            raise _End(Outcome.CANCELLED, f"cancelled by the user at t={self.cancel_at_s:.2f} s")

    def _follow(self, traj, phase: str, **kw):
        """Driver.follow; a stop request (checked at every control tick) ends the episode as cancelled."""
        res = self.driver.follow(traj, phase, **kw)
        if res.status == "cancelled":
            self._check_cancel()
        return res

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
        here = self.w.odometry()
        return sorted(usable, key=lambda c: math.hypot(c.staging_pose.x_m - here.x_m, c.staging_pose.y_m - here.y_m))

    def _plan_first(self, ranked: list[Candidate]):
        errors = []
        for c in ranked:
            try:
                plan = self._plan(c)
            except PlanningError as e:
                errors.append(f"{c.key}: {e}")
                continue
            self.s.chosen = c
            o2w = odom_to_world(self.w.odometry(), self.w.true_pose())
            self.s.chosen_world = o2w.compose(c.location)
            return plan
        raise _End(Outcome.PLANNING_FAILED, "; ".join(errors[:3]))

    def _refine_due(self, traj, t: float, pose: Pose2D) -> bool:
        """Refine once, when the chair has reached the staging pose and faces the table: perception is
        most accurate there (measured over the shipped scenes: the dock pose's error across the edge
        falls from 1.5-3 cm and up to 2-5 deg at 1-1.5 m before the staging pose to 0.3-0.5 cm and
        under 0.7 deg at it), and the straight final approach is still ahead to absorb a correction."""
        if not self.cfg.refine or self.s.refined:
            return False
        c = self.s.chosen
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
        s, c = self.s, self.s.chosen
        s.refined = True
        fresh = self._perceive(full=True)
        hit = nearest(fresh, c.location, self.cfg.match_distance_m, math.radians(self.cfg.match_heading_deg))
        if hit is None or hit.status != "free":
            self._enter("refine_skipped", "the chosen location was not seen again")
            return None
        shift = math.hypot(hit.location.x_m - c.location.x_m, hit.location.y_m - c.location.y_m)
        if shift > self.cfg.refine_max_shift_m:
            self._enter("refine_skipped", f"the fresh detection lies {shift * 100:.1f} cm away: another location")
            return None
        try:
            ref = traj.at_time(t)
            plan = self._plan(hit, v0=ref.v_mps, start=ref.pose)
        except PlanningError as e:
            self._enter("refine_skipped", f"no plan to the refined pose: {e}")
            return None
        self._enter("refine", f"dock pose moved {shift * 100:.1f} cm; {plan.path.length_m:.2f} m via {plan.planner}, "
                    f"{plan.path.cusps} cusp(s)")
        s.chosen = hit
        s.chosen_world = odom_to_world(self.w.odometry(), self.w.true_pose()).compose(hit.location)
        s.replans += 1
        return plan

    def _monitor(self, plan_box: list):
        """Called by the driver while moving: merge fresh frames, refine at the staging pose, and
        answer with "blocked", a new trajectory, or None to go on."""
        def check(pose: Pose2D, t: float):
            traj = plan_box[0].trajectory
            if self._refine_due(traj, t, pose):
                plan = self._refine(traj, t)
                if plan is not None:
                    return plan
            else:
                self._perceive(full=False)
            k = traj.index_at(t)
            if self.s.validity.first_invalid(traj.poses[k:]) >= 0:
                return "blocked"
            return None
        return check

    def _approach(self):
        """Plan from here and drive to the dock, re-perceiving on the way. An obstacle on the path
        stops the chair and triggers a replan; returns the last follow result."""
        box = [self._plan(self.s.chosen)]
        self._enter("drive", f"{box[0].path.length_m:.2f} m via {box[0].planner}, {box[0].path.cusps} cusp(s)")
        stops = 0
        while True:
            res = self._follow(box[0].trajectory, "drive", monitor=self._monitor(box),
                               monitor_every_s=1.0 / self.cfg.monitor_hz)
            if res.status == "switch":
                box[0] = res.new_plan
                continue
            if res.status != "blocked":
                return res
            self._enter("blocked", "obstacle on the path: braking, then replanning")
            self.driver.brake(self.cfg.brake_decel_mps2, "brake")
            self._check_cancel()
            at_dock = self._result_here()
            if self._docked(at_dock):
                # Stopped for something met in the last centimetres, already within the docking tolerance.
                self._enter("stopped_docked", "stopped within the docking tolerance of the dock pose")
                return at_dock
            stops += 1
            self._perceive(full=True)
            if stops > self.cfg.retries:
                return res
            try:
                box[0] = self._plan(self.s.chosen)
                self.s.replans += 1
            except PlanningError as e:
                self._enter("replan_failed", str(e))
                return res

    def _on_approach_line(self) -> bool:
        """True when the chair stands between the staging pose and the dock (partly under the table)."""
        c, here = self.s.chosen, self.w.odometry()
        rel = here.relative_to(c.staging_pose)
        return rel.x_m > 0.05 and abs(rel.y_m) < 0.3

    def _retreat(self) -> None:
        if self.s.chosen is None or not self._on_approach_line():
            return
        self._enter("retreat", "back to the staging pose")
        v, here = self.s.validity, self.w.odometry()
        try:
            if not v.is_valid_pose(here):
                here = self._back_out(here)
            traj = plan_straight(v, here, self.s.chosen.staging_pose, self.k.planner)
        except PlanningError as e:
            self._enter("retreat_failed", str(e))
            return
        self._follow_past_deadline(traj, "retreat")

    def _back_out(self, here: Pose2D) -> Pose2D:
        """The map says the chair cannot stand where it stands (a few cells of noise grazing its footprint
        under the table, seen from close by): reverse straight along its own heading, ignoring only the
        cells it stands on, to the first pose the map calls free. Straight back keeps the sides where
        they are and only pulls the front away. Returns the pose reached."""
        v = self.s.validity
        step = v.resolution_m
        back = next((k * step for k in range(1, int(self.k.chair.staging_distance_m / step) + 1)
                     if v.is_valid_pose(here.advanced(-k * step))), None)
        if back is None:
            raise NoPathFound(here, self.s.chosen.staging_pose, "no free pose straight behind the chair")
        traj = plan_straight(v.without_footprint_at(here), here, here.advanced(-back), self.k.planner)
        self._enter("back_out", f"{back * 100:.0f} cm straight back, off map cells under the chair")
        self._follow_past_deadline(traj, "retreat")
        return self.w.odometry()

    def _follow_past_deadline(self, traj, phase: str) -> None:
        """Backing out is never cut short by the episode's time budget: a timed-out chair must not stay
        half under the table."""
        d = self.driver
        deadline = d.deadline_s
        d.deadline_s = max(deadline, self.w.sim_time_s + traj.duration_s + self.k.controller.settle_timeout_s + 1.0)
        try:
            self._follow(traj, phase)
        finally:
            d.deadline_s = deadline

    def _result_here(self) -> FollowResult:
        """The chair's pose against the chosen dock pose, as a finished follow would report it."""
        goal = self.s.chosen.dock_pose
        return FollowResult("done", self.w.sim_time_s,
                            tracking_errors(self.w.odometry(), Reference(*goal.as_tuple(), 0.0, 0.0)))

    def _docked(self, res) -> bool:
        ex, ey, eth = res.final_error
        return res.status == "done" and math.hypot(ex, ey) <= self.cfg.docked_position_tol_m \
            and abs(eth) <= math.radians(self.cfg.docked_heading_tol_deg)

    def run(self) -> EpisodeResult:
        t_wall = time.perf_counter()
        try:
            self._enter("perceive")
            cands = self._perceive(full=True)
            self.s.candidates = cands
            o2w = odom_to_world(self.w.odometry(), self.w.true_pose())
            self.s.candidates_world = tuple(SeenLocation(c.key, o2w.compose(c.location), c.status, c.confidence)
                                            for c in cands)
            self._enter("choose", f"{len(cands)} location(s) perceived")
            ranked = self._choose(cands)
            self._enter("plan")
            self._plan_first(ranked)
            self._enter("chosen", self.s.chosen.key)
            outcome, why = self._tries()
        except _End as e:
            outcome, why = e.outcome, e.why
            if outcome == Outcome.CANCELLED:
                self.driver.brake(self.cfg.brake_decel_mps2, "brake")
        self._enter(outcome.value, why)
        self.driver.record("end")
        return episode_metrics(self, outcome.value, why, time.perf_counter() - t_wall)

    def _tries(self) -> tuple[Outcome, str]:
        last = None
        while self.s.tries <= self.cfg.retries:
            self.s.tries += 1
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
            if self._docked(res):
                return Outcome.DOCKED, "docked"
            last = res.status
            self._enter("retry", f"approach ended {res.status}; final error "
                        f"{100 * math.hypot(*res.final_error[:2]):.1f} cm, {math.degrees(res.final_error[2]):.1f} deg")
            self._retreat()
            self.s.refined = False
            self._perceive(full=True)
        return (Outcome.BLOCKED, "the path stayed blocked") if last == "blocked" else \
            (Outcome.MISALIGNED, f"not within {self.cfg.docked_position_tol_m * 100:g} cm after {self.s.tries} tries")
