"""The wheelchair and its depth camera: geometry, limits and the docking-pose convention.

Shared by every stage: the simulator builds the chair from it, the planner checks the
footprint, perception turns a docking location into a dock pose with it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from common.config import FieldProblem, param
from common.geometry import Pose2D


@dataclass(frozen=True)
class BodyPart:
    """A collision box on the chair in the base frame (origin: drive-axle midpoint on the floor)."""

    name: str
    x0_m: float = param()
    x1_m: float = param()
    half_width_m: float = param(gt=0.0)
    z0_m: float = param(ge=0.0)
    z1_m: float = param(gt=0.0)

    def check(self):
        if self.x1_m <= self.x0_m:
            raise FieldProblem("x1_m", "must be greater than x0_m")
        if self.z1_m <= self.z0_m:
            raise FieldProblem("z1_m", "must be greater than z0_m")


@dataclass(frozen=True)
class WheelchairConfig:
    """A mid-wheel-drive powered wheelchair with its seated user."""

    track_m: float = param(0.54, gt=0.2, le=1.0, doc="between the drive wheels' centre planes")
    wheel_radius_m: float = param(0.17, gt=0.05, le=0.4)
    wheel_width_m: float = param(0.07, gt=0.01, le=0.2)
    caster_radius_m: float = param(0.06, gt=0.01, le=0.2)
    caster_x_m: tuple[float, ...] = param((0.40, -0.40), doc="caster positions along x (front and rear pairs)")
    caster_half_track_m: float = param(0.22, gt=0.0)
    mass_kg: float = param(150.0, gt=10.0, doc="chair and batteries")
    user_mass_kg: float = param(75.0, ge=0.0)
    motor_max_torque_nm: float = param(80.0, gt=0.0, doc="per drive wheel")
    max_wheel_speed_radps: float = param(10.0, gt=0.0, doc="1.7 m/s at the rim")
    wheel_friction: float = param(1.0, gt=0.0)
    # Footprint about the axle midpoint (the outline that must clear legs, chairs and walls).
    front_m: float = param(0.55, gt=0.0, doc="axle to the front of the footrest")
    rear_m: float = param(0.55, gt=0.0, doc="axle to the back of the chair")
    half_width_m: float = param(0.32, gt=0.1, doc="half the overall width (0.64 m)")
    parts: tuple[BodyPart, ...] = param(default_factory=lambda: (
        BodyPart("base", -0.50, 0.45, 0.30, 0.08, 0.40),
        BodyPart("seat", -0.25, 0.20, 0.26, 0.40, 0.52),
        BodyPart("backrest", -0.32, -0.22, 0.24, 0.52, 1.00),
        BodyPart("footrest", 0.38, 0.55, 0.20, 0.06, 0.16),
        BodyPart("shins", 0.30, 0.46, 0.18, 0.16, 0.55),
        BodyPart("knees", 0.05, 0.48, 0.20, 0.52, 0.64),
        BodyPart("torso", -0.22, 0.02, 0.21, 0.52, 1.35),
    ))
    # Docking convention (see docs/architecture.md): the front goes `dock_insertion_m` past the edge.
    dock_insertion_m: float = param(0.38, ge=0.0, doc="how far the chair's front goes under the table edge")
    staging_distance_m: float = param(0.80, gt=0.0, doc="from the dock pose back along the approach line")

    def check(self):
        if self.half_width_m * 2 < self.track_m + self.wheel_width_m - 1e-9:
            raise FieldProblem("half_width_m", "the drive wheels stick out of the footprint")
        if self.dock_insertion_m >= self.front_m + self.rear_m:
            raise FieldProblem("dock_insertion_m", "is longer than the chair")
        for i, p in enumerate(self.parts):
            if p.x1_m > self.front_m + 1e-9 or p.x0_m < -self.rear_m - 1e-9 or p.half_width_m > self.half_width_m + 1e-9:
                raise FieldProblem(f"parts[{i}]", f"{p.name} lies outside the footprint (front_m, rear_m, half_width_m)")

    @property
    def length_m(self) -> float:
        return self.front_m + self.rear_m

    def dock_pose(self, location: Pose2D) -> Pose2D:
        """Base pose that puts the chair's front `dock_insertion_m` past the edge point `location`,
        facing along `location.yaw_rad` (which points under the table)."""
        return location.advanced(self.dock_insertion_m - self.front_m)

    def staging_pose(self, location: Pose2D) -> Pose2D:
        return self.dock_pose(location).advanced(-self.staging_distance_m)


@dataclass(frozen=True)
class CameraConfig:
    """Kinect v1 depth camera on a mast, with its noise model."""

    width_px: int = param(640, ge=16, le=4096)
    height_px: int = param(480, ge=12, le=4096)
    hfov_deg: float = param(57.0, gt=10.0, lt=170.0, doc="Kinect v1 datasheet")
    vfov_deg: float = param(43.0, gt=10.0, lt=170.0, doc="Kinect v1 datasheet")
    min_range_m: float = param(0.8, gt=0.0, doc="Kinect v1 datasheet")
    max_range_m: float = param(4.0, gt=0.0, doc="Kinect v1 datasheet")
    near_clip_m: float = param(0.1, gt=0.0)
    far_clip_m: float = param(10.0, gt=0.0)
    # Mount, in the wheelchair base frame.
    mount_x_m: float = param(-0.30)
    mount_y_m: float = param(0.0)
    mount_z_m: float = param(1.30, gt=0.0, doc="the paper's 130 cm")
    pitch_deg: float = param(30.0, ge=-89.0, le=89.0, doc="positive looks down")
    roll_deg: float = param(0.0)
    yaw_deg: float = param(0.0)
    # Noise (Khoshelham & Elberink 2012): sigma_z = noise_coeff * z^2 -> 1.4 mm at 1 m, 35 mm at 5 m.
    noise: bool = True
    noise_coeff_per_m: float = param(1.4e-3, ge=0.0)
    # Disparity quantisation: step = z^2 * disparity_step_px / (focal_ir_px * baseline_m) -> 7.2 cm at 5 m.
    baseline_m: float = param(0.075, gt=0.0)
    focal_ir_px: float = param(580.0, gt=0.0)
    disparity_step_px: float = param(0.125, ge=0.0, doc="1/8 pixel sub-pixel disparity steps")
    grazing_max_deg: float = param(80.0, gt=0.0, le=90.0, doc="beyond this incidence angle no return")
    lateral_noise_px: float = param(0.0, ge=0.0)

    def check(self):
        if self.max_range_m <= self.min_range_m:
            raise FieldProblem("max_range_m", "must exceed min_range_m")
        if self.far_clip_m <= max(self.near_clip_m, self.max_range_m):
            raise FieldProblem("far_clip_m", "must exceed near_clip_m and max_range_m")

    @property
    def intrinsics(self) -> tuple[float, float, float, float]:
        """(fx, fy, cx, cy) in pixels; 57 x 43 degrees at 4:3 is not square pixels."""
        fx = (self.width_px / 2) / math.tan(math.radians(self.hfov_deg) / 2)
        fy = (self.height_px / 2) / math.tan(math.radians(self.vfov_deg) / 2)
        return fx, fy, self.width_px / 2, self.height_px / 2

    def at_resolution(self, width_px: int, height_px: int) -> "CameraConfig":
        import dataclasses
        return dataclasses.replace(self, width_px=width_px, height_px=height_px)
