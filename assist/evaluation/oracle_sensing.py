"""Perfect perception, for comparison: the exact ground-truth seats and furniture handed to the
loop as if perceived (config/episode.yaml `perception: oracle`). It reads the true pose, which a
real chair does not have, so it lives with the evaluation, not with the control code."""

from __future__ import annotations

import numpy as np

from assist.docking.candidate import Candidate, odom_to_world
from assist.docking.sensing import Percept
from common.geometry import Pose2D
from planning.occupancy import ObstaclePolygon


class OracleSensor:
    """Stands in for the camera and perception: every call returns the true seats whose dock pose is
    free, and the solids not yet handed over (the scene's at the first call, then every solid added
    to the world while running, World.add_solid, as soon as it is there), in the odometry frame. It
    sees everything: the map it feeds knows every cell, free where no solid stands."""

    def __init__(self, world, truth):
        self.world, self.truth = world, truth
        self._first = True
        self._merged: set = set()

    def perceive(self, odom: Pose2D, full: bool = True) -> Percept:
        true = self.world.true_pose()
        solids = list(self.world.scene.solids()) if self._first else []
        self._first = False
        added = self.world.added_solids
        solids += [sd for b, sd in added.items() if b not in self._merged]
        self._merged |= set(added)
        w2o = odom_to_world(odom, true).inverse()
        obstacles = tuple(ObstaclePolygon(np.array([w2o.compose(Pose2D(x, y, 0)).as_tuple()[:2] for x, y in sd.footprint()]),
                                          sd.z_min, sd.z_max, f"{sd.owner} {sd.part}") for sd in solids)
        return Percept(oracle_candidates(self.truth, odom, true), obstacle_polygons=obstacles, sees_everything=True)


def oracle_candidates(truth, odom: Pose2D, true: Pose2D) -> tuple[Candidate, ...]:
    """The ground-truth seats, expressed in the odometry frame."""
    w2o = odom_to_world(odom, true).inverse()
    return tuple(Candidate(s.id, s.structure_id, w2o.compose(s.location), w2o.compose(s.dock), w2o.compose(s.staging),
                           "free", 1.0, "oracle", s.floor_clear) for s in truth.seats if s.dock_free)


