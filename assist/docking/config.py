"""Config of one docking episode (config/episode.yaml) and of the tracking controller (config/controller.yaml)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from assist.docking.perturb import LocationError
from common.config import FieldProblem, param


@dataclass(frozen=True)
class EpisodeConfig:
    perception: Literal["perceived", "oracle"] = "perceived"
    allow_unobserved: bool = False
    retries: int = param(2, ge=0, le=10, doc="further tries through the staging pose after a failed approach")
    timeout_s: float = param(120.0, gt=0.0, doc="simulated seconds for the whole episode")
    monitor_hz: float = param(2.0, gt=0.0, le=30.0, doc="re-perception rate while driving")
    monitor_width_px: int = param(320, ge=16)
    monitor_height_px: int = param(240, ge=12)
    refine: bool = True
    match_distance_m: float = param(0.30, gt=0.0, doc="a fresh detection refines the chosen location within this")
    match_heading_deg: float = param(20.0, gt=0.0, le=180.0)
    refine_max_shift_m: float = param(0.15, gt=0.0, doc="larger refinements are treated as a different location")
    refine_window_m: float = param(0.3, ge=0.0, doc="refine at the staging pose, or up to this far past it on the approach")
    map_half_size_m: float = param(6.0, gt=1.0, le=50.0, doc="the obstacle map spans this far around the start")
    map_level_on_floor: bool = True
    floor_fit_band_m: float = param(0.06, gt=0.0, le=0.5, doc="points this close to z = 0 are fitted as the floor")
    floor_fit_min_points: int = param(500, ge=3, doc="fewer floor points: the frame is not levelled")
    floor_fit_max_tilt_deg: float = param(1.0, gt=0.0, le=10.0, doc="a steeper floor fit is not trusted")
    floor_fit_max_offset_m: float = param(0.02, gt=0.0, doc="nor one this far above or below z = 0")
    floor_noise_sigmas: float = param(5.0, ge=0.0, doc="points under this many Kinect sigmas above the floor are floor")
    brake_decel_mps2: float = param(0.8, gt=0.0, doc="deceleration when an obstacle appears")
    frame_min_valid_fraction: float = param(0.2, gt=0.0, le=1.0, doc="a frame with fewer valid pixels is a sensor fault")
    frame_max_age_s: float = param(0.5, gt=0.0, le=10.0, doc="a frame older than this is a sensor fault (stale)")
    sensor_fault_wait_s: float = param(3.0, ge=0.0, le=60.0, doc="after a fault the chair waits this long, stopped, "
                                       "for a usable frame before it ends with sensor_fault")
    docked_position_tol_m: float = param(0.03, gt=0.0, doc="final pose error (odometry) that counts as arrived")
    docked_heading_tol_deg: float = param(2.0, gt=0.0)
    record_hz: float = param(10.0, gt=0.0, le=240.0, doc="rate of the recorded track")
    location_error: LocationError = param(default_factory=LocationError,
                                          doc="injected error on every perceived location (studies); zero by default")
    sim_time_step_s: float = param(1.0 / 240.0, gt=0.0, le=0.02)

    def check(self):
        if self.docked_position_tol_m > self.match_distance_m:
            raise FieldProblem("docked_position_tol_m", "must not exceed match_distance_m")
