"""Wheel-encoder dead reckoning for a differential drive.

Fed with the two wheel angles after every physics step; integrates the arc each wheel rolled
(no knowledge of the true pose, so slip and bumps show up as drift just as on a real chair).
"""

from __future__ import annotations

import math

from common.geometry import Pose2D, wrap_angle


class WheelOdometry:
    """Integrates wheel-angle increments into a planar pose (exact for constant-curvature steps)."""

    def __init__(self, start: Pose2D, wheel_radius_m: float, track_m: float, left_rad: float, right_rad: float):
        if wheel_radius_m <= 0 or track_m <= 0:
            raise ValueError("WheelOdometry: wheel_radius_m and track_m must be positive")
        self._r, self._track = float(wheel_radius_m), float(track_m)
        self.reset(start, left_rad, right_rad)

    def reset(self, pose: Pose2D, left_rad: float, right_rad: float) -> None:
        self._x, self._y, self._yaw = pose.x_m, pose.y_m, pose.yaw_rad
        self._left, self._right = float(left_rad), float(right_rad)
        self.distance_m = 0.0  # path length travelled since the last reset (forward and back)

    def update(self, left_rad: float, right_rad: float) -> Pose2D:
        dl = self._r * (left_rad - self._left)
        dr = self._r * (right_rad - self._right)
        self._left, self._right = float(left_rad), float(right_rad)
        ds = 0.5 * (dl + dr)
        dth = (dr - dl) / self._track
        if abs(dth) < 1e-9:
            self._x += ds * math.cos(self._yaw + 0.5 * dth)
            self._y += ds * math.sin(self._yaw + 0.5 * dth)
        else:
            # Exact arc of radius ds/dth: chord length 2 (ds/dth) sin(dth/2) along the mid heading.
            chord = 2.0 * ds / dth * math.sin(0.5 * dth)
            self._x += chord * math.cos(self._yaw + 0.5 * dth)
            self._y += chord * math.sin(self._yaw + 0.5 * dth)
        self._yaw = wrap_angle(self._yaw + dth)
        self.distance_m += abs(ds)
        return self.pose

    @property
    def pose(self) -> Pose2D:
        return Pose2D(self._x, self._y, self._yaw)
