"""Planar poses and the array functions under them. World frame: x forward, y left, z up (REP 103)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


def wrap_angle(a_rad):
    """Wrap to [-pi, pi). Works on scalars and arrays."""
    return (np.asarray(a_rad) + np.pi) % (2.0 * np.pi) - np.pi if isinstance(a_rad, np.ndarray) else (
        (a_rad + math.pi) % (2.0 * math.pi) - math.pi)


def rot2(yaw_rad: float) -> np.ndarray:
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    return np.array([[c, -s], [s, c]])


def transform_points_2d(xy: np.ndarray, x_m: float, y_m: float, yaw_rad: float) -> np.ndarray:
    """Map (N,2) points from a pose's local frame into the parent frame."""
    return np.asarray(xy, float) @ rot2(yaw_rad).T + (x_m, y_m)


@dataclass(frozen=True)
class Pose2D:
    """A planar pose: position in metres, heading in radians (counter-clockwise from +x)."""

    x_m: float
    y_m: float
    yaw_rad: float

    def __post_init__(self):
        for name in ("x_m", "y_m", "yaw_rad"):
            v = getattr(self, name)
            if not isinstance(v, (int, float, np.floating, np.integer)) or not math.isfinite(v):
                raise ValueError(f"Pose2D.{name} must be a finite number, got {v!r}")
        object.__setattr__(self, "x_m", float(self.x_m))
        object.__setattr__(self, "y_m", float(self.y_m))
        object.__setattr__(self, "yaw_rad", float(wrap_angle(float(self.yaw_rad))))

    @property
    def xy(self) -> np.ndarray:
        return np.array([self.x_m, self.y_m])

    @property
    def heading(self) -> np.ndarray:
        return np.array([math.cos(self.yaw_rad), math.sin(self.yaw_rad)])

    def as_tuple(self) -> tuple[float, float, float]:
        return (self.x_m, self.y_m, self.yaw_rad)

    def compose(self, other: "Pose2D") -> "Pose2D":
        """self * other: `other` expressed in self's frame, returned in the parent frame."""
        x, y = transform_points_2d(np.array([[other.x_m, other.y_m]]), *self.as_tuple())[0]
        return Pose2D(x, y, self.yaw_rad + other.yaw_rad)

    def inverse(self) -> "Pose2D":
        c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        return Pose2D(-c * self.x_m - s * self.y_m, s * self.x_m - c * self.y_m, -self.yaw_rad)

    def relative_to(self, frame: "Pose2D") -> "Pose2D":
        """This pose expressed in `frame`."""
        return frame.inverse().compose(self)

    def advanced(self, distance_m: float) -> "Pose2D":
        """The pose moved `distance_m` along its own heading (negative: backwards)."""
        return Pose2D(self.x_m + distance_m * math.cos(self.yaw_rad),
                      self.y_m + distance_m * math.sin(self.yaw_rad), self.yaw_rad)

    def to_dict(self) -> dict:
        return {"x_m": self.x_m, "y_m": self.y_m, "yaw_rad": self.yaw_rad}


def angle_diff(a_rad: float, b_rad: float) -> float:
    """Signed smallest difference a - b in [-pi, pi)."""
    return float(wrap_angle(a_rad - b_rad))


def oriented_box_corners(center_xy, yaw_rad: float, length_m: float, width_m: float) -> np.ndarray:
    """(4,2) corners of a rectangle with `length_m` along its heading, counter-clockwise."""
    hl, hw = length_m / 2.0, width_m / 2.0
    local = np.array([[hl, hw], [-hl, hw], [-hl, -hw], [hl, -hw]])
    return transform_points_2d(local, float(center_xy[0]), float(center_xy[1]), yaw_rad)


def polygons_overlap(a: np.ndarray, b: np.ndarray, tol_m: float = 0.0) -> bool:
    """Separating-axis test for two convex polygons (N,2), (M,2). Touching within tol_m counts as apart."""
    for poly in (a, b):
        n = len(poly)
        for i in range(n):
            e = poly[(i + 1) % n] - poly[i]
            axis = np.array([-e[1], e[0]])
            norm = np.hypot(*axis)
            if norm == 0:
                continue
            axis /= norm
            pa, pb = a @ axis, b @ axis
            if pa.max() <= pb.min() + tol_m or pb.max() <= pa.min() + tol_m:
                return False
    return True
