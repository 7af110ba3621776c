"""A last check on a blended command: the chair does not drive into what its map holds.

Blending leaves the user a share of every command, so an unsteady hand can push a chair that
the planner would have stopped at the dock further under the table, or swing it into a table
leg. Before a command is applied, the motion it would make over the stopping time (the time to
brake from its speed at the loop's braking deceleration, plus one look of the monitor) is checked
against the planner's own validity function, footprint and body parts included (planning sees the
world only through it). A command whose motion is not free is scaled down; when even a crawl is
not free, the chair turns on the spot if that is free, and otherwise stops. The user's release
and cancel keep their meaning: the filter only ever slows the chair.

Given the range sensors' readings (`ranges`), the command is first slowed, curvature kept, to the
speed whose stopping distance fits in the free travel the sensors facing its way report
(assist/docking/range_sensing.py): they see behind the chair and low in front of it, where the
camera, and so the map, cannot. Without them the filter is the map check alone.
"""

from __future__ import annotations

import math

import numpy as np

from assist.docking.range_sensing import range_speed_limit_mps
from assist.intent.joystick import VelocityCommand
from common.errors import InputError
from common.geometry import Pose2D
from common.robot import WheelchairConfig

SCALES = (1.0, 0.5, 0.25)


def sweep(pose: Pose2D, v_mps: float, w_radps: float, horizon_s: float, step_s: float = 0.05) -> np.ndarray:
    """(N, 3) poses of a constant-command (unicycle) motion from `pose` over `horizon_s`."""
    t = np.arange(1, max(1, int(math.ceil(horizon_s / step_s))) + 1) * step_s
    yaw = pose.yaw_rad + w_radps * t
    if abs(w_radps) < 1e-9:
        x = pose.x_m + v_mps * t * math.cos(pose.yaw_rad)
        y = pose.y_m + v_mps * t * math.sin(pose.yaw_rad)
    else:
        r = v_mps / w_radps
        x = pose.x_m + r * (np.sin(yaw) - math.sin(pose.yaw_rad))
        y = pose.y_m - r * (np.cos(yaw) - math.cos(pose.yaw_rad))
    return np.column_stack([x, y, yaw])


def _free(validity, poses: np.ndarray) -> bool:
    ok = validity.is_valid
    return all(ok(*p) for p in poses.tolist())


def filter_command(u: VelocityCommand, pose: Pose2D, validity, brake_decel_mps2: float,
                   look_s: float, ranges=None, chair: WheelchairConfig | None = None) -> tuple[VelocityCommand, bool]:
    """(the command to apply, whether it was limited). A chair already touching something in the
    map is let be: the filter cannot tell which way is out, and the user (or the plan) can.

    `ranges`: the range sensors' latest readings (RangeReading items), or None to check the map
    alone. Their speed limit is measured from the outline of `chair` (default: the validity
    function's chair)."""
    if ranges is None:
        return _map_filter(u, pose, validity, brake_decel_mps2, look_s)
    footprint = chair if chair is not None else getattr(validity, "chair", None)
    if not isinstance(footprint, WheelchairConfig):
        raise InputError("filter_command: with ranges, pass chair= (the footprint the ranges are measured from)")
    v_max = range_speed_limit_mps(ranges, u.v_mps, footprint, brake_decel_mps2)
    slowed = abs(u.v_mps) > v_max
    if slowed:
        k = v_max / abs(u.v_mps)
        u = VelocityCommand(u.v_mps * k, u.omega_radps * k)
    out, limited = _map_filter(u, pose, validity, brake_decel_mps2, look_s)
    return out, limited or slowed


def _map_filter(u: VelocityCommand, pose: Pose2D, validity, brake_decel_mps2: float,
                look_s: float) -> tuple[VelocityCommand, bool]:
    if validity is None or not validity.is_valid(pose.x_m, pose.y_m, pose.yaw_rad):
        return u, False
    if abs(u.v_mps) < 1e-6 and abs(u.omega_radps) < 1e-6:
        return u, False
    for k, s in enumerate(SCALES):
        v, w = u.v_mps * s, u.omega_radps * s
        horizon = abs(v) / brake_decel_mps2 + look_s
        if _free(validity, sweep(pose, v, w, horizon)):
            return (u if k == 0 else VelocityCommand(v, w)), k > 0
    spin = VelocityCommand(0.0, u.omega_radps)
    if abs(u.omega_radps) > 1e-6 and _free(validity, sweep(pose, 0.0, spin.omega_radps, look_s)):
        return spin, True
    return VelocityCommand(0.0, 0.0), True
