"""Controlled perception errors for studies of how they change docking success.

Each perceived docking location can be shifted along its edge (lateral), pushed across it
(depth) and turned (heading), by a fixed bias plus seeded Gaussian noise; its dock and staging
poses are then recomputed with the chair's docking convention. Applied to every perception of
an episode, including the re-perception near the staging pose, so the chair docks where the
erroneous perception says, as a real one would.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from common.config import param
from common.geometry import Pose2D
from common.robot import WheelchairConfig


@dataclass(frozen=True)
class LocationError:
    lateral_bias_m: float = param(0.0, doc="along the edge, to the left of the approach heading")
    depth_bias_m: float = param(0.0, doc="along the approach heading (positive: further under the table)")
    heading_bias_deg: float = param(0.0)
    lateral_sd_m: float = param(0.0, ge=0.0)
    depth_sd_m: float = param(0.0, ge=0.0)
    heading_sd_deg: float = param(0.0, ge=0.0)

    @property
    def active(self) -> bool:
        return any(getattr(self, f.name) != 0.0 for f in dataclasses.fields(self))


def perturb_location(loc: Pose2D, err: LocationError, rng: np.random.Generator) -> Pose2D:
    lat = err.lateral_bias_m + (rng.normal(0.0, err.lateral_sd_m) if err.lateral_sd_m else 0.0)
    dep = err.depth_bias_m + (rng.normal(0.0, err.depth_sd_m) if err.depth_sd_m else 0.0)
    head = err.heading_bias_deg + (rng.normal(0.0, err.heading_sd_deg) if err.heading_sd_deg else 0.0)
    return loc.compose(Pose2D(dep, lat, math.radians(head)))


def perturb_candidates(cands, err: LocationError, chair: WheelchairConfig, rng: np.random.Generator):
    """The candidates with their locations perturbed and dock/staging poses recomputed."""
    if not err.active:
        return tuple(cands)
    out = []
    for c in cands:
        loc = perturb_location(c.location, err, rng)
        out.append(dataclasses.replace(c, location=loc, dock_pose=chair.dock_pose(loc), staging_pose=chair.staging_pose(loc)))
    return tuple(out)
