"""Random docking layouts for `dockassist experiment intent-sweep` (assist/experiments/intent_sweep.py).

A layout is 1-3 rectangular tables (0.8-2.0 m by 0.6-1.2 m, any orientation, footprints at least
1.5 m apart so that approach lines stay clear), each with 1-3 docking sides; along a side the
locations are one per disjoint box width (perception's `box_width_m`, the paper's 30 in), as
perception places them on a free edge, with the box's half width kept clear of the corners. Layouts with fewer than 2
or more than 10 locations are drawn again. The chair starts 2.5-5 m from its target location,
within 60 deg of the target's approach line on the approach side, facing the table to within
30 deg, and outside every table by at least 1 m.

Everything is drawn from the generator passed in.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from common.geometry import Pose2D, oriented_box_corners, polygons_overlap
from common.robot import WheelchairConfig

TABLE_LENGTH_M = (0.8, 2.0)
TABLE_DEPTH_M = (0.6, 1.2)
TABLES = (1, 3)
SIDES = (1, 3)
LOCATIONS = (2, 10)
TABLE_GAP_M = 1.5
START_DISTANCE_M = (2.5, 5.0)
START_BEARING_DEG = 60.0
START_FACING_DEG = 30.0
START_CLEAR_M = 1.0
AREA_M = 6.0                 # tables are centred in a square of this side


@dataclass(frozen=True)
class Place:
    """A docking location as intent needs it (perception's candidates carry the same three fields)."""

    location: Pose2D
    staging_pose: Pose2D
    structure_id: str


@dataclass(frozen=True)
class Table:
    centre: Pose2D
    length_m: float
    depth_m: float

    def corners(self, margin_m: float = 0.0) -> np.ndarray:
        return oriented_box_corners(self.centre.xy, self.centre.yaw_rad, self.length_m + 2 * margin_m,
                                    self.depth_m + 2 * margin_m)


@dataclass(frozen=True)
class Layout:
    tables: tuple[Table, ...]
    places: tuple[Place, ...]


def _side_places(table: Table, side: int, sid: str, chair: WheelchairConfig, box_width_m: float) -> list[Place]:
    """The locations along one side: side 0/2 are the long sides (+y/-y in the table frame), 1/3 the
    short ones (+x/-x). Each heads into the table, perpendicular to its edge."""
    c = table.centre
    half_l, half_d = table.length_m / 2, table.depth_m / 2
    normal_yaw = [math.pi / 2, 0.0, -math.pi / 2, math.pi][side]     # outward normal in the table frame
    offset = half_d if side in (0, 2) else half_l
    length = table.length_m if side in (0, 2) else table.depth_m
    n = int((length - box_width_m) // box_width_m) + 1 if length >= box_width_m else 0
    out = []
    for k in range(n):
        s = (k - (n - 1) / 2) * box_width_m
        along = np.array([-math.sin(normal_yaw), math.cos(normal_yaw)])
        p_local = offset * np.array([math.cos(normal_yaw), math.sin(normal_yaw)]) + s * along
        p = c.xy + np.array([[math.cos(c.yaw_rad), -math.sin(c.yaw_rad)],
                             [math.sin(c.yaw_rad), math.cos(c.yaw_rad)]]) @ p_local
        loc = Pose2D(float(p[0]), float(p[1]), c.yaw_rad + normal_yaw + math.pi)
        out.append(Place(loc, chair.staging_pose(loc), sid))
    return out


def _tables(rng: np.random.Generator) -> tuple[Table, ...]:
    n = int(rng.integers(TABLES[0], TABLES[1] + 1))
    tables: list[Table] = []
    while len(tables) < n:
        t = Table(Pose2D(float(rng.uniform(0, AREA_M)), float(rng.uniform(0, AREA_M)), float(rng.uniform(-math.pi, math.pi))),
                  float(rng.uniform(*TABLE_LENGTH_M)), float(rng.uniform(*TABLE_DEPTH_M)))
        if all(not polygons_overlap(t.corners(TABLE_GAP_M / 2), o.corners(TABLE_GAP_M / 2)) for o in tables):
            tables.append(t)
    return tuple(tables)


def random_layout(rng: np.random.Generator, chair: WheelchairConfig, box_width_m: float) -> Layout:
    while True:
        tables = _tables(rng)
        places: list[Place] = []
        for i, t in enumerate(tables):
            k = int(rng.integers(SIDES[0], SIDES[1] + 1))
            for side in sorted(rng.choice(4, size=k, replace=False)):
                places.extend(_side_places(t, int(side), f"table{i}", chair, box_width_m))
        if LOCATIONS[0] <= len(places) <= LOCATIONS[1]:
            return Layout(tables, tuple(places))


def _inside_any(xy: np.ndarray, tables: tuple[Table, ...], margin_m: float) -> bool:
    for t in tables:
        q = Pose2D(float(xy[0]), float(xy[1]), 0.0).relative_to(t.centre)
        if abs(q.x_m) <= t.length_m / 2 + margin_m and abs(q.y_m) <= t.depth_m / 2 + margin_m:
            return True
    return False


def random_start(rng: np.random.Generator, layout: Layout, target: Place) -> Pose2D | None:
    """A start on the approach side of `target` (None when 50 draws found none clear of the tables)."""
    loc = target.location
    for _ in range(50):
        d = float(rng.uniform(*START_DISTANCE_M))
        b = loc.yaw_rad + math.pi + math.radians(float(rng.uniform(-START_BEARING_DEG, START_BEARING_DEG)))
        xy = loc.xy + d * np.array([math.cos(b), math.sin(b)])
        if _inside_any(xy, layout.tables, START_CLEAR_M):
            continue
        facing = math.atan2(loc.y_m - xy[1], loc.x_m - xy[0]) + math.radians(float(rng.uniform(-START_FACING_DEG,
                                                                                                   START_FACING_DEG)))
        return Pose2D(float(xy[0]), float(xy[1]), facing)
    return None
