"""The planner's obstacle map made from a scene's exact solids: the ground truth against which
clearance is measured, and the map `dockassist plan` plans on."""

from __future__ import annotations

from planning.config import PlannerConfig
from planning.occupancy import ObstaclePolygon, OccupancyGrid, bounds_around
from planning.validity import StateValidity


def scene_obstacles(scene) -> list[ObstaclePolygon]:
    """Every solid of a scene as an exact obstacle prism, labelled 'owner part'."""
    return [ObstaclePolygon(s.footprint(), s.z_min, s.z_max, f"{s.owner} {s.part}") for s in scene.solids()]


def scene_grid(scene, cfg: PlannerConfig, poses=()) -> OccupancyGrid:
    """An oracle-perfect obstacle map of the scene covering its furniture and `poses`, plus the margin."""
    obstacles = scene_obstacles(scene)
    xy = [p for ob in obstacles for p in ob.polygon.tolist()] + [(p.x_m, p.y_m) for p in poses]
    if not xy:
        xy = [(scene.wheelchair_start.x_m, scene.wheelchair_start.y_m)]
    return OccupancyGrid.from_polygons(obstacles, bounds_around(xy, cfg.grid.scene_margin_m), cfg.grid)


def exact_validity(scene, planner: PlannerConfig, chair, poses=()) -> StateValidity:
    """The footprint validity on the exact map covering `poses` (a driven track, say)."""
    return StateValidity(scene_grid(scene, planner, poses), chair)
