"""Solid primitives that every piece of furniture is made of.

The PyBullet builder, the ground-truth oracle and the scene's overlap check all read the
same list of solids, so the physics, the rendering and the scoring see one geometry.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from common.geometry import oriented_box_corners, polygons_overlap

# A cylinder's footprint as a polygon for 2-D overlap tests; 24 sides keep the error under 1 %.
_CYL_SIDES = 24


@dataclass(frozen=True)
class Solid:
    """A box (size = full extents along its local x, y, z) or an upright cylinder (size = (2r, 2r, h)).

    `center` is the solid's centre in the world frame; boxes turn by `yaw_rad` about z.
    """

    kind: Literal["box", "cylinder"]
    center: tuple[float, float, float]
    size: tuple[float, float, float]
    yaw_rad: float
    owner: str  # id of the furniture item
    part: str   # e.g. "top", "leg", "panel", "pedestal", "seat", "back"

    @property
    def z_min(self) -> float:
        return self.center[2] - self.size[2] / 2.0

    @property
    def z_max(self) -> float:
        return self.center[2] + self.size[2] / 2.0

    @property
    def radius_m(self) -> float:
        return self.size[0] / 2.0

    def footprint(self) -> np.ndarray:
        """(N,2) convex polygon of the solid seen from above, counter-clockwise."""
        if self.kind == "box":
            return oriented_box_corners(self.center[:2], self.yaw_rad, self.size[0], self.size[1])
        a = np.linspace(0.0, 2.0 * math.pi, _CYL_SIDES, endpoint=False)
        # Circumscribed polygon: never smaller than the true circle, so overlap tests stay conservative.
        r = self.radius_m / math.cos(math.pi / _CYL_SIDES)
        return np.stack([self.center[0] + r * np.cos(a), self.center[1] + r * np.sin(a)], 1)


def solids_intersect(a: Solid, b: Solid, tol_m: float = 1e-6) -> bool:
    """True when two solids share volume (touching faces do not count)."""
    if a.z_max <= b.z_min + tol_m or b.z_max <= a.z_min + tol_m:
        return False
    if a.kind == "cylinder" and b.kind == "cylinder":
        d = math.dist(a.center[:2], b.center[:2])
        return d < a.radius_m + b.radius_m - tol_m
    if a.kind == "cylinder" or b.kind == "cylinder":
        cyl, box = (a, b) if a.kind == "cylinder" else (b, a)
        return _circle_box_overlap(np.array(cyl.center[:2]), cyl.radius_m, box, tol_m)
    return polygons_overlap(a.footprint(), b.footprint(), tol_m)


def _circle_box_overlap(c: np.ndarray, r: float, box: Solid, tol_m: float) -> bool:
    cs, sn = math.cos(box.yaw_rad), math.sin(box.yaw_rad)
    d = c - np.array(box.center[:2])
    local = np.array([cs * d[0] + sn * d[1], -sn * d[0] + cs * d[1]])
    half = np.array(box.size[:2]) / 2.0
    nearest = np.clip(local, -half, half)
    return float(np.hypot(*(local - nearest))) < r - tol_m


def box_solid(owner: str, part: str, center, size, yaw_rad: float = 0.0) -> Solid:
    return Solid("box", tuple(float(v) for v in center), tuple(float(v) for v in size), float(yaw_rad), owner, part)


def cylinder_solid(owner: str, part: str, center_xy, radius_m: float, z0_m: float, z1_m: float) -> Solid:
    return Solid("cylinder", (float(center_xy[0]), float(center_xy[1]), (z0_m + z1_m) / 2.0),
                 (2.0 * radius_m, 2.0 * radius_m, z1_m - z0_m), 0.0, owner, part)
