"""Shared builders for the planning tests: synthetic maps with known geometry and an independent
brute-force collision reference."""

from __future__ import annotations

import math

import numpy as np

from common.config import from_dict, load_stage
from common.geometry import oriented_box_corners, polygons_overlap
from common.robot import WheelchairConfig
from planning.config import load_planner_config
from planning.occupancy import ObstaclePolygon, OccupancyGrid

CHAIR = load_stage(WheelchairConfig, "wheelchair")
CFG = load_planner_config()


def box(cx, cy, length, width, yaw=0.0, z0=0.0, z1=0.7, label="box") -> ObstaclePolygon:
    return ObstaclePolygon(oriented_box_corners((cx, cy), yaw, length, width), z0, z1, label)


def grid_of(obstacles, bounds=(0.0, 0.0, 8.0, 8.0), cfg=None) -> OccupancyGrid:
    return OccupancyGrid.from_polygons(obstacles, bounds, (cfg or CFG).grid)


def brute_valid(grid: OccupancyGrid, chair: WheelchairConfig, x: float, y: float, yaw: float,
                tol_m: float = -1e-9) -> bool:
    """Every occupied cell square against every body part reaching into its layer, with the separating-axis
    test of common.geometry (touching counts as a collision; a positive `tol_m` lets overlaps that
    small count as apart)."""
    res = grid.resolution_m
    for layer in ("low", "high"):
        z_from, z_to = grid.band(layer)
        occ = grid.occupied(layer)
        ii, jj = np.nonzero(occ)
        if len(ii) == 0:
            continue
        cx = grid.origin_x_m + (jj + 0.5) * res
        cy = grid.origin_y_m + (ii + 0.5) * res
        for p in chair.parts:
            if not (p.z0_m < z_to and p.z1_m > z_from):
                continue
            xc = 0.5 * (p.x0_m + p.x1_m)
            px, py = x + math.cos(yaw) * xc, y + math.sin(yaw) * xc
            rect = oriented_box_corners((px, py), yaw, p.x1_m - p.x0_m, 2 * p.half_width_m)
            reach = math.hypot(0.5 * (p.x1_m - p.x0_m), p.half_width_m) + res
            near = np.hypot(cx - px, cy - py) <= reach
            for qx, qy in zip(cx[near], cy[near]):
                sq = oriented_box_corners((qx, qy), 0.0, res, res)
                if polygons_overlap(rect, sq, tol_m=tol_m):
                    return False
    return True


def dining_scene(chairs: bool = True):
    """A 1.2 x 0.8 m table at the origin with 5 cm legs and four chairs around it (two on the back side,
    one at each end), in a 7 x 6 m room with walls."""
    from sim.scene import Scene
    doc = {
        "name": "dining_test",
        "tables": [{"id": "table", "x_m": 0.0, "y_m": 0.0, "length_m": 1.2, "width_m": 0.8, "height_m": 0.74}],
        "chairs": ([{"id": "c1", "x_m": -0.3, "y_m": 0.75, "yaw_deg": -90.0},
                    {"id": "c2", "x_m": 0.3, "y_m": 0.75, "yaw_deg": -90.0},
                    {"id": "c3", "x_m": -1.0, "y_m": 0.0, "yaw_deg": 0.0},
                    {"id": "c4", "x_m": 1.0, "y_m": 0.0, "yaw_deg": 180.0}] if chairs else []),
        "walls": [{"id": "south", "x0_m": -3.4, "y0_m": -3.5, "x1_m": 3.4, "y1_m": -3.5},
                  {"id": "north", "x0_m": -3.4, "y0_m": 2.5, "x1_m": 3.4, "y1_m": 2.5},
                  {"id": "west", "x0_m": -3.5, "y0_m": -3.5, "x1_m": -3.5, "y1_m": 2.5},
                  {"id": "east", "x0_m": 3.5, "y0_m": -3.5, "x1_m": 3.5, "y1_m": 2.5}],
        "wheelchair_start": {"x_m": 0.0, "y_m": -2.5, "yaw_deg": 90.0},
    }
    return from_dict(Scene, doc)


def front_dock(chair: WheelchairConfig = CHAIR):
    """Dock and staging poses at the middle of the dining table's front (-y) edge, facing +y."""
    from common.geometry import Pose2D
    loc = Pose2D(0.0, -0.4, math.pi / 2)
    return chair.dock_pose(loc), chair.staging_pose(loc)
