"""The one interface through which both docking loops use their stages: perceive (a sensor and the
map it feeds), plan (OMPL Reeds-Shepp + Ruckig on that map), drive (the tracking driver and its
record) and judge (is the chair docked?), in the manner of Nav2's docking server calling a dock
plugin (`getStagingPose`, `getRefinedPose`, `isDocked`).

The autonomous state machine (assist/docking/episode.py) and the shared-control loop
(assist/shared_control/loop.py) hold a `DockingStages` each and nothing else of the world. The
sensor is anything with `perceive(odom, full) -> Percept`: the camera with the perception pipeline
(assist/docking/sensing.py) or perfect perception (assist/evaluation/oracle_sensing.py).
"""

from __future__ import annotations

import math
import time
from typing import Callable

import numpy as np

from assist.docking.candidate import Candidate, odom_to_world
from assist.docking.controller import Reference, tracking_errors
from assist.docking.driver import Driver, FollowResult
from assist.docking.map_update import merge_percept
from assist.docking.perturb import perturb_candidates
from assist.docking.range_sensing import merge_nearest, range_speed_limit_mps
from assist.docking.record import Track
from assist.stack import Stack
from common.geometry import Pose2D
from planning.occupancy import OccupancyGrid
from planning.planner import plan_docking
from planning.validity import StateValidity


class DockingStages:
    """Binds a world (the chair: odometry, wheels, clock), a sensor, the map and the planner.

    `truth_pose` is the ground-truth channel: when given (the simulator's true pose), the record
    carries the true track and the odometry-to-world transform at every instant a location is
    fixed, for the evaluation; nothing here decides anything from it."""

    def __init__(self, world, stack: Stack, sensor, rng: np.random.Generator, *,
                 truth_pose: Callable[[], Pose2D] | None = None, progress=None, stop_at_s: float | None = None,
                 events=()):
        """`events`: (sim time, fn(world)) pairs run at the first control tick at or after their time,
        e.g. an obstacle put in the way (World.add_solid) while the chair drives."""
        self.world, self.stack, self.sensor, self.rng = world, stack, sensor, rng
        self.cfg = stack.episode
        self.truth_pose = truth_pose
        self.progress = progress
        self.track = Track()
        self.driver = Driver(world, stack.controller, self.track, self.cfg.record_hz, self.cfg.timeout_s,
                             stop_at_s=stop_at_s, truth_pose=truth_pose)
        for t_s, fn in events:
            self.driver.schedule(t_s, fn)
        # The base range sensors: read at every control tick (each sensor at its own rate); they limit
        # reversing, where the mast camera cannot see. Their rays are not merged into the map: a 27 deg
        # cone places an echo only to within r tan(13.5 deg) across (0.24 m at 1 m), and in the shipped
        # table_4_chairs (oracle, view 0, seed 2) such a phantom landed on the dock pose and blocked it.
        # Their own generator leaves the camera's draws as they were.
        self.range_rng = rng.spawn(1)[0]
        self.ranges: tuple = ()                 # the latest readings, a dropout held against the one before
        self._last_ranges: tuple = ()
        self.driver.on_tick = self.sense_ranges
        self.sense_ranges()                     # a first reading, for the first look's map
        odom = world.odometry()
        half = self.cfg.map_half_size_m
        bounds = (odom.x_m - half, odom.y_m - half, odom.x_m + half, odom.y_m + half)
        # The map starts known free: the rays clear and mark it from there. Starting it unknown (the
        # planner treats unknown as not free) leaves the camera's near blind zone beside and behind
        # the staging pose unknown, and the first plan fails (table_4_chairs: the staging pose's
        # backrest and base against unknown cells 0.6-0.7 m from the start).
        self._set_grid(OccupancyGrid.empty(bounds, stack.planner.grid))
        self.log: list = []               # (sim time, state, note)
        self.perception_ms: list = []
        self.planning_ms: list = []
        self.plans: list = []             # DockingPlan summaries
        # The table edges the last frame confirmed (sensing.observed_segments); None with perfect perception.
        self.observed_edges: tuple | None = None

    # ------------------------------------------------------------------ the chair
    @property
    def now_s(self) -> float:
        return self.world.sim_time_s

    def odometry(self) -> Pose2D:
        return self.world.odometry()

    def o2w(self) -> Pose2D | None:
        """Ground-truth channel: the odometry-to-world transform now (None without a truth probe)."""
        return odom_to_world(self.world.odometry(), self.truth_pose()) if self.truth_pose is not None else None

    def note(self, state: str, text: str = "") -> None:
        """Log a state change (and print it as progress)."""
        self.log.append((round(self.now_s, 3), state, text))
        if self.progress:
            self.progress(f"[episode] t={self.now_s:6.2f}s  {state}{'  ' + text if text else ''}")

    # ------------------------------------------------------------------ perceive
    def perceive(self, full: bool = True) -> tuple[Candidate, ...]:
        """One look: merge its obstacle evidence into the map; the docking locations (odometry frame)
        with the injected study error of config/episode.yaml `location_error` (none by default)."""
        p = self.sensor.perceive(self.world.odometry(), full)
        if p.perception_ms is not None:
            self.perception_ms.append(p.perception_ms)
        self.observed_edges = p.observed_edges
        grid = merge_percept(self.grid, p)

        if grid is not self.grid:
            self._set_grid(grid)
        return perturb_candidates(p.candidates, self.cfg.location_error, self.stack.chair, self.rng)

    def sense_ranges(self) -> tuple:
        """Read the range sensors (World.range_readings); a new measurement limits reversing at once."""
        new = self.world.range_readings(self.range_rng)
        if new and (not self._last_ranges or new[0].time_s != self._last_ranges[0].time_s):
            self.ranges, self._last_ranges = merge_nearest(self._last_ranges, new), new
        return self.ranges

    def reverse_clear(self, v_mps: float) -> bool:
        """May the chair back up at `v_mps` (< 0)? The rear range sensors see what the mast camera
        cannot: the speed must stop within the free travel they report."""
        if v_mps >= 0.0 or not self.ranges:
            return True
        return abs(v_mps) <= range_speed_limit_mps(self.ranges, v_mps, self.stack.chair, self.cfg.brake_decel_mps2)

    def _set_grid(self, grid: OccupancyGrid) -> None:
        self.grid = grid
        self.validity = StateValidity(grid, self.stack.chair)

    # ------------------------------------------------------------------ plan
    @staticmethod
    def staging_pose(c: Candidate) -> Pose2D:
        """Nav2's getStagingPose: where the straight final approach to `c` begins."""
        return c.staging_pose

    def plan(self, c: Candidate, v0_mps: float = 0.0, start: Pose2D | None = None):
        """A docking plan from `start` (default: where the chair is) to `c`'s dock pose on the map."""
        t0 = time.perf_counter()
        start = start if start is not None else self.world.odometry()
        try:
            plan = plan_docking(self.validity, start, c.dock_pose, c.staging_pose, self.stack.planner, v0_mps=v0_mps)
        finally:
            self.planning_ms.append((time.perf_counter() - t0) * 1e3)
        self.plans.append(plan.summary())
        self.track.planned.append(("plan", plan.trajectory.poses.copy()))
        self.track.planned_at.append((self.now_s, self.o2w()))
        return plan

    def clear_ahead(self, traj, t_s: float, v_mps: float) -> bool:
        """Is the plan free on the map over the chair's stopping distance from `t_s`: the time to brake
        from `v_mps` at the braking limit, plus one control step? Checked at every control step, so a
        map that changed between looks (the base range sensors) stops the chair in time."""
        horizon_s = abs(v_mps) / self.cfg.brake_decel_mps2 + self.driver.dt
        k0, k1 = traj.index_at(t_s), traj.index_at(t_s + horizon_s) + 1
        poses = np.column_stack([traj.x_m[k0:k1], traj.y_m[k0:k1], traj.yaw_rad[k0:k1]])
        return self.validity.first_invalid(poses) < 0 and self.reverse_clear(v_mps)

    def clear_behind(self, traj, t_s: float, v_mps: float) -> bool:
        """For backing out from under a table, where the map may hold noise under the chair's own
        footprint: only the range sensors decide."""
        return self.reverse_clear(v_mps)

    # ------------------------------------------------------------------ judge
    def result_here(self, c: Candidate) -> FollowResult:
        """The chair's pose against `c`'s dock pose, as a finished follow would report it."""
        return FollowResult("done", self.now_s,
                            tracking_errors(self.world.odometry(), Reference(*c.dock_pose.as_tuple(), 0.0, 0.0)))

    def is_docked(self, res: FollowResult) -> bool:
        """Nav2's isDocked: the follow ended and the chair stands within the docking tolerance."""
        ex, ey, eth = res.final_error
        return res.status == "done" and math.hypot(ex, ey) <= self.cfg.docked_position_tol_m \
            and abs(eth) <= math.radians(self.cfg.docked_heading_tol_deg)
