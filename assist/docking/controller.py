"""Trajectory tracking for a differential-drive chair (Kanayama et al. 1990).

Kanayama's law is Lyapunov-stable for forward reference motion. For reverse pieces the chair
is tracked in a frame turned by pi (heading flipped, speed negated), where the same forward law
applies, so one proven law covers both gears.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from common.config import param
from common.geometry import Pose2D, wrap_angle


@dataclass(frozen=True)
class ControllerConfig:
    rate_hz: float = param(50.0, gt=1.0, le=1000.0, doc="control loop rate")
    k_x_per_s: float = param(2.0, gt=0.0, doc="Kanayama K_x: along-track gain")
    k_y_per_m2: float = param(12.0, gt=0.0, doc="Kanayama K_y: cross-track gain (per m^2)")
    k_theta_per_m: float = param(7.0, gt=0.0, doc="Kanayama K_theta: heading gain (per m)")
    max_speed_mps: float = param(0.8, gt=0.0)
    max_turn_radps: float = param(1.2, gt=0.0)
    settle_position_m: float = param(0.01, gt=0.0, doc="end-of-trajectory settling tolerance (along-track)")
    settle_timeout_s: float = param(3.0, ge=0.0)
    settle_speed_mps: float = param(0.05, gt=0.0, doc="speed cap while settling on the final pose")


@dataclass(frozen=True)
class Reference:
    x_m: float
    y_m: float
    yaw_rad: float
    v_mps: float
    omega_radps: float


def tracking_errors(pose: Pose2D, ref: Reference) -> tuple[float, float, float]:
    """Reference pose expressed in the chair's frame: (along, cross, heading) errors."""
    dx, dy = ref.x_m - pose.x_m, ref.y_m - pose.y_m
    c, s = math.cos(pose.yaw_rad), math.sin(pose.yaw_rad)
    return c * dx + s * dy, -s * dx + c * dy, float(wrap_angle(ref.yaw_rad - pose.yaw_rad))


def kanayama(pose: Pose2D, ref: Reference, cfg: ControllerConfig) -> tuple[float, float]:
    """(v, omega) command that drives `pose` onto the moving reference."""
    reverse = ref.v_mps < 0.0
    if reverse:
        pose = Pose2D(pose.x_m, pose.y_m, pose.yaw_rad + math.pi)
        ref = Reference(ref.x_m, ref.y_m, ref.yaw_rad + math.pi, -ref.v_mps, ref.omega_radps)
    ex, ey, eth = tracking_errors(pose, ref)
    v = ref.v_mps * math.cos(eth) + cfg.k_x_per_s * ex
    w = ref.omega_radps + ref.v_mps * (cfg.k_y_per_m2 * ey + cfg.k_theta_per_m * math.sin(eth))
    if reverse:
        v = -v
    return clip_command(v, w, cfg.max_speed_mps, cfg.max_turn_radps)


def settle(pose: Pose2D, goal: Pose2D, cfg: ControllerConfig) -> tuple[float, float]:
    """Creep along the chair's own heading onto the goal's along-track position after the trajectory ended.

    Only the along-track error is corrected, at no more than `settle_speed_mps` and never past the goal
    (the speed is proportional to the remaining error, a first-order approach that cannot overshoot at
    the controller rate). It never steers: turning on the spot near the dock swings the footrest and the
    base's corners sideways toward table legs, and a cross-track error cannot be removed by a
    differential-drive chair without driving a curve anyway. A pose still off in cross-track or heading
    is the caller's to judge (the episode backs out to the staging pose and approaches again)."""
    ex, _, _ = tracking_errors(pose, Reference(*goal.as_tuple(), 0.0, 0.0))
    v = max(-cfg.settle_speed_mps, min(cfg.settle_speed_mps, cfg.k_x_per_s * ex))
    return clip_command(v, 0.0, cfg.max_speed_mps, cfg.max_turn_radps)


def clip_command(v: float, w: float, v_max: float, w_max: float) -> tuple[float, float]:
    """Scale (v, omega) together so both fit their limits; the path's curvature is kept."""
    k = max(1.0, abs(v) / v_max, abs(w) / w_max)
    return v / k, w / k
