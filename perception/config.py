"""Perception settings: the paper's numbers and the measured tolerances around them.

Every value's justification sits next to it in config/perception.yaml; the limits here only keep
a hand-edited file from asking for nonsense.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from common.config import FieldProblem, load, load_stage, param

# The paper's eta is a point count at the Kinect's full resolution.
KINECT_PIXELS = 640 * 480


@dataclass(frozen=True)
class PerceptionConfig:
    # III-A candidate structures.
    surface_method: Literal["vertical_histogram", "ransac"] = "vertical_histogram"
    min_height_m: float = param(0.7112, gt=0.0, le=2.0, doc="tau: 28 in")
    max_height_m: float = param(1.22, gt=0.0, le=3.0, doc="ADA 308 forward reach: 48 in")
    min_points: int = param(3000, ge=1, doc="eta at 640 x 480")
    max_tilt_deg: float = param(5.0, gt=0.0, le=30.0)
    height_tol_m: float = param(0.015, gt=0.0, le=0.2)
    height_tol_per_m2: float = param(0.0056, ge=0.0, le=0.1)
    histogram_bin_m: float = param(0.01, gt=0.0, le=0.1)
    slope_probe_px: int = param(8, ge=1, le=64, doc="image rows between the points of a slope test, at 480 rows")
    max_slope_deg: float = param(10.0, gt=0.0, lt=90.0)
    working_points: int = param(80000, ge=1000, doc="points kept for reasoning after striding")
    max_surface_range_m: float = param(3.5, gt=0.5, le=20.0, doc="farthest top points used")
    min_valid_points: int = param(100, ge=3)
    cluster_cell_m: float = param(0.03, gt=0.0, le=0.5)
    cluster_gap_m: float = param(0.09, gt=0.0, le=1.0)
    ransac_voxel_m: float = param(0.03, gt=0.0, le=0.5)
    ransac_distance_m: float = param(0.02, gt=0.0, le=0.5)
    ransac_iterations: int = param(500, ge=10)
    ransac_max_planes: int = param(8, ge=1, le=50)
    # Floor estimation when no pose is given.
    floor_max_angle_deg: float = param(60.0, gt=0.0, le=89.0)
    floor_below_margin_m: float = param(0.05, gt=0.0)
    floor_max_below_fraction: float = param(0.02, ge=0.0, le=1.0)
    floor_min_points: int = param(3000, ge=1, doc="at 640 x 480, scaled like eta")
    # III-B shape.
    shape_grid_px: int = param(200, ge=32, le=2000)
    circle_tol_frac: float = param(0.04, gt=0.0, le=0.5)
    circle_tol_m: float = param(0.015, ge=0.0, le=0.2)
    circle_min_outline_fraction: float = param(0.6, gt=0.0, le=1.0)
    circle_min_arc_deg: float = param(150.0, gt=0.0, le=360.0)
    circle_ransac_iterations: int = param(200, ge=10)
    rim_probe_step_m: float = param(0.01, gt=0.0, le=0.1, doc="step of the outward probes that show where a top ends")
    rim_no_return_max_deg: float = param(75.0, gt=0.0, lt=90.0, doc="no return proves a rim only below this incidence")
    rim_min_arc_deg: float = param(60.0, gt=0.0, le=360.0, doc="rim evidence needed to refit the circle")
    # III-C corners and edges.
    corner_method: Literal["min_area_rect", "hough_lines"] = "min_area_rect"
    rect_trim_fraction: float = param(0.002, ge=0.0, lt=0.1)
    grid_cell_m: float = param(0.02, gt=0.0, le=0.2)
    edge_step_m: float = param(0.025, gt=0.0, le=0.5)
    edge_probe_m: float = param(0.08, gt=0.0, le=0.5)
    edge_max_incidence_deg: float = param(80.0, gt=0.0, lt=90.0)
    face_depth_m: float = param(0.06, gt=0.0, le=0.3)
    face_min_below_m: float = param(0.01, ge=0.0, le=0.1)
    face_band_m: float = param(0.03, gt=0.0, le=0.2)
    face_max_gap_m: float = param(0.05, ge=0.0, le=0.5)
    # III-E safe locations.
    box_height_m: float = param(0.6604, gt=0.0, doc="26 in")
    box_width_m: float = param(0.762, gt=0.0, doc="30 in")
    box_depth_m: float = param(0.4826, gt=0.0, doc="19 in")
    box_floor_margin_m: float = param(0.03, ge=0.0, le=0.3)
    box_margin_m: float = param(0.01, ge=0.0, le=0.3)
    box_max_points: int = param(20, ge=0, doc="at 640 x 480, scaled like eta")
    corner_clearance_m: float = param(0.0, ge=0.0)
    min_edge_support: float = param(0.8, ge=0.0, le=1.0)
    sweep_step_m: float = param(0.005, gt=0.0, le=0.1, doc="box-centre step of the free-stretch search")
    # Objects on the surface (object anchoring).
    object_min_above_m: float = param(0.02, ge=0.0, doc="Gamma lower bound: 2 cm")
    object_max_above_m: float = param(0.15, gt=0.0, doc="Gamma upper bound: 15 cm")
    object_min_points: int = param(150, ge=1, doc="at 640 x 480, scaled like eta")
    object_cell_m: float = param(0.01, gt=0.0, le=0.1)
    object_gap_m: float = param(0.03, gt=0.0, le=0.3)
    object_min_radius_m: float = param(0.025, gt=0.0)
    object_max_radius_m: float = param(0.2, gt=0.0)
    # Beyond the paper: observation, confidence, clear floor space.
    box_samples_depth: int = param(5, ge=1, le=50)
    box_samples_height: int = param(6, ge=1, le=50)
    free_min_observed_fraction: float = param(0.3, ge=0.0, le=1.0)
    depth_block_px: int = param(2, ge=1, le=16)
    plane_rms_scale_m: float = param(0.02, gt=0.0)
    floor_space_length_m: float = param(1.219, gt=0.0, doc="ADA 305.3: 48 in")
    floor_space_width_m: float = param(0.762, gt=0.0, doc="ADA 305.3: 30 in")
    floor_clear_min_height_m: float = param(0.05, ge=0.0, le=0.3)
    floor_clear_head_margin_m: float = param(0.15, ge=0.0, le=1.0, doc="above the chair's tallest part")
    floor_clear_max_points: int = param(20, ge=0, doc="at 640 x 480, scaled like eta")
    floor_clear_min_observed: float = param(0.5, ge=0.0, le=1.0)
    floor_blocked: Literal["keep_free", "keep", "drop"] = param("keep_free", doc="locations whose clear floor space is seen blocked")

    def check(self):
        if self.max_height_m <= self.min_height_m:
            raise FieldProblem("max_height_m", "must exceed min_height_m")
        if self.box_height_m >= self.min_height_m:
            raise FieldProblem("box_height_m", "must be below min_height_m: the box has to fit under the surface")
        if self.object_max_above_m <= self.object_min_above_m:
            raise FieldProblem("object_max_above_m", "must exceed object_min_above_m")
        if self.object_max_radius_m <= self.object_min_radius_m:
            raise FieldProblem("object_max_radius_m", "must exceed object_min_radius_m")
        if self.box_floor_margin_m >= self.box_height_m:
            raise FieldProblem("box_floor_margin_m", "must be below box_height_m")

    def height_tol(self, range_m):
        """Height tolerance at a range: the Kinect's depth error grows with the square of range."""
        return self.height_tol_m + self.height_tol_per_m2 * range_m * range_m


def load_perception_config(path=None) -> PerceptionConfig:
    """config/perception.yaml (or `path`), validated."""
    return load(PerceptionConfig, path) if path is not None else load_stage(PerceptionConfig, "perception")
