"""The planner's config (config/planner.yaml): obstacle grid, Reeds-Shepp search, path cost, timing, replanning.

Each number is justified next to its value in config/planner.yaml.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Literal

from common.config import FieldProblem, load, load_stage, param

# OMPL geometric planners that are bound in OMPL 2.0.1's Python wheel and solved the Reeds-Shepp problem
# (/work/shared/deps.md, section 1). Batch planners (FMT, BFMT) and PRM variants are left out: they take
# hundreds of milliseconds per query.
PlannerName = Literal["RRTConnect", "RRT", "RRTstar", "InformedRRTstar", "SORRTstar", "AORRTC", "BITstar",
                      "KPIECE1", "BKPIECE1", "LBKPIECE1"]


@dataclass(frozen=True)
class GridConfig:
    """The 2.5-D obstacle grid: cell size, the height bands of its two layers, how rays clear it and
    whether space no sensor has seen is free."""

    resolution_m: float = param(0.025, gt=0.001, le=0.5, doc="cell side")
    floor_clearance_m: float = param(0.03, ge=0.0, le=0.3, doc="points lower than this are floor")
    knee_height_m: float = param(0.66, gt=0.0, le=2.0, doc="LOW below, HIGH above")
    head_height_m: float = param(1.50, gt=0.0, le=3.0, doc="points higher than this cannot touch the chair")
    min_points_per_cell: int = param(2, ge=1, le=10000, doc="points (summed over frames) that make a cell occupied")
    max_points_per_cell: float = param(6.0, gt=0.0, le=1e6, doc="a cell's count is clamped here (bounds how long "
                                       "clearing takes)")
    miss_points_per_frame: float = param(1.0, gt=0.0, le=1e6, doc="count a cell loses in a frame whose rays pass "
                                         "through it without a hit")
    hit_protects_cells: int = param(1, ge=0, le=10, doc="a cell within this many cells of one hit in the same "
                                    "frame is not cleared by that frame")
    ray_spacing_m: float = param(0.025, gt=0.0, le=1.0, doc="a depth camera's rays are traced this far apart "
                                 "across at its maximum range (the nearest whole pixel stride)")
    ray_row_spacing_m: float = param(0.05, gt=0.0, le=1.0, doc="and this far apart up and down")
    unknown_is_free: bool = param(False, doc="true: cells no sensor has seen count as free (the map before "
                                  "issue #16); false: they are obstacles to the planner")
    max_cells: int = param(16_000_000, ge=100, doc="refuse grids larger than this (memory guard)")
    scene_margin_m: float = param(1.7, ge=0.0, le=20.0, doc="free border around a scene's furniture and poses "
                                  "when a map is built for a whole scene")

    def check(self):
        if self.knee_height_m <= self.floor_clearance_m:
            raise FieldProblem("knee_height_m", "must be above floor_clearance_m")
        if self.head_height_m <= self.knee_height_m:
            raise FieldProblem("head_height_m", "must be above knee_height_m")
        if self.max_points_per_cell < self.min_points_per_cell:
            raise FieldProblem("max_points_per_cell", "must be at least min_points_per_cell (a cell could never be occupied)")


@dataclass(frozen=True)
class SearchConfig:
    """Reeds-Shepp geometry and the OMPL search used when no direct curve is free."""

    turning_radius_m: float = param(0.5, gt=0.05, le=5.0, doc="Reeds-Shepp radius of the axle midpoint")
    planner: PlannerName = "RRTConnect"
    time_budget_s: float = param(1.0, gt=0.0, le=60.0, doc="for all OMPL runs of one query")
    runs: int = param(2, ge=1, le=50, doc="OMPL solutions to collect (each to its first exact solution)")
    simplify: Literal["fast", "full", "none"] = param("fast", doc="fast: OMPL's reduceVertices, collapseCloseVertices "
                                                     "and partialShortcutPath once each; full: OMPL's simplifySolution")
    simplify_time_s: float = param(0.05, ge=0.0, le=10.0, doc="time limit of simplify: full")
    check_step_m: float = param(0.0125, gt=0.0, le=0.5, doc="OMPL motion-check spacing along a curve")
    sample_step_m: float = param(0.025, gt=0.0, le=0.5, doc="spacing of the returned path's samples")
    staging_extensions_m: tuple[float, ...] = param((0.4, 0.8), ge=0.0, le=5.0,
                                                    doc="extra straight run-ups before the staging pose tried as direct candidates")
    approach_joins_m: tuple[float, ...] = param((), ge=0.0, le=5.0,
                                                doc="points past the staging pose, toward the dock, where a direct "
                                                    "curve may join the straight final approach")
    try_forward_only: bool = param(True, doc="also try Dubins (forward-only) curves as direct candidates")
    direct_first: bool = param(True, doc="try direct curves before OMPL (off: always search, for experiments)")
    seed: int = param(7, ge=0, doc="OMPL's random seed (set once per process)")


@dataclass(frozen=True)
class CostConfig:
    """cost = length + reverse_weight * reverse_length + cusp_penalty_m * cusps (metres)."""

    reverse_weight: float = param(1.0, ge=0.0, le=100.0, doc="extra cost per metre driven backwards")
    cusp_penalty_m: float = param(1.2, ge=0.0, le=100.0, doc="cost of one gear change, in metres")


@dataclass(frozen=True)
class MotionLimits:
    """Speed, acceleration and jerk along the path (magnitudes)."""

    v_max_mps: float = param(gt=0.0, le=3.0)
    a_max_mps2: float = param(gt=0.0, le=10.0)
    j_max_mps3: float = param(gt=0.0, le=100.0)


@dataclass(frozen=True)
class TimingConfig:
    """Ruckig time-parameterisation: limits per kind of piece and the output rate."""

    rate_hz: float = param(50.0, ge=1.0, le=1000.0, doc="controller rate of the sampled trajectory")
    omega_max_radps: float = param(0.8, gt=0.0, le=10.0, doc="turn-rate limit")
    forward: MotionLimits = MotionLimits(0.6, 0.4, 0.8)
    reverse: MotionLimits = MotionLimits(0.3, 0.3, 0.6)
    approach: MotionLimits = MotionLimits(0.2, 0.2, 0.4)


@dataclass(frozen=True)
class ReplanConfig:
    """When a new map or a refined dock pose arrives: keep the trajectory or plan again."""

    goal_tolerance_m: float = param(0.03, ge=0.0, le=1.0, doc="dock moved less than this: keep")
    goal_tolerance_deg: float = param(3.0, ge=0.0, le=90.0)
    tracking_tolerance_m: float = param(0.10, gt=0.0, le=2.0, doc="chair farther than this from the trajectory: replan")
    on_approach_tolerance_m: float = param(0.03, ge=0.0, le=0.5,
                                           doc="a start this close to the approach line drives straight in")
    on_approach_tolerance_deg: float = param(3.0, ge=0.0, le=45.0)


@dataclass(frozen=True)
class PlannerConfig:
    grid: GridConfig = GridConfig()
    search: SearchConfig = SearchConfig()
    cost: CostConfig = CostConfig()
    timing: TimingConfig = TimingConfig()
    replan: ReplanConfig = ReplanConfig()

    def check(self):
        if self.search.check_step_m > self.grid.resolution_m:
            raise FieldProblem("search.check_step_m", "must not exceed grid.resolution_m (a thin obstacle could slip between checks)")


def load_planner_config(path: str | Path | None = None) -> PlannerConfig:
    """config/planner.yaml, or `path`; built-in defaults when config/planner.yaml does not exist."""
    return load(PlannerConfig, path) if path is not None else load_stage(PlannerConfig, "planner")
