import math
from dataclasses import dataclass

import numpy as np
import pytest
from hypothesis import given, strategies as st

from assist.docking.perturb import LocationError, perturb_candidates, perturb_location
from common.geometry import Pose2D, angle_diff
from common.robot import WheelchairConfig


@dataclass(frozen=True)
class Cand:
    location: Pose2D
    dock_pose: Pose2D
    staging_pose: Pose2D


small = st.floats(-0.2, 0.2)


def test_no_error_leaves_candidates_unchanged():
    chair = WheelchairConfig()
    loc = Pose2D(1.0, 2.0, 0.3)
    c = Cand(loc, chair.dock_pose(loc), chair.staging_pose(loc))
    assert perturb_candidates([c], LocationError(), chair, np.random.default_rng(0)) == (c,)


@given(small, small, st.floats(-10, 10), st.floats(-math.pi, math.pi))
def test_bias_moves_the_location_in_its_own_frame(lat, dep, head_deg, yaw):
    loc = Pose2D(0.5, -0.5, yaw)
    out = perturb_location(loc, LocationError(lateral_bias_m=lat, depth_bias_m=dep, heading_bias_deg=head_deg),
                           np.random.default_rng(0))
    rel = out.relative_to(loc)
    assert rel.x_m == pytest.approx(dep, abs=1e-9) and rel.y_m == pytest.approx(lat, abs=1e-9)
    assert angle_diff(out.yaw_rad, loc.yaw_rad) == pytest.approx(math.radians(head_deg), abs=1e-9)


def test_noise_is_seeded_and_has_the_stated_spread():
    err = LocationError(lateral_sd_m=0.02)
    loc = Pose2D(0, 0, 0)
    a = [perturb_location(loc, err, np.random.default_rng(5)).y_m for _ in range(3)]
    assert a[0] == a[1] == a[2]
    rng = np.random.default_rng(1)
    ys = np.array([perturb_location(loc, err, rng).y_m for _ in range(4000)])
    assert abs(ys.std() - 0.02) < 0.002 and abs(ys.mean()) < 0.002


def test_dock_and_staging_follow_the_perturbed_location():
    chair = WheelchairConfig()
    loc = Pose2D(1.0, 0.0, math.pi / 2)
    c = Cand(loc, chair.dock_pose(loc), chair.staging_pose(loc))
    (p,) = perturb_candidates([c], LocationError(lateral_bias_m=0.05), chair, np.random.default_rng(0))
    assert p.dock_pose == chair.dock_pose(p.location) and p.staging_pose == chair.staging_pose(p.location)
    assert p.location.x_m == pytest.approx(1.0 - 0.05)   # heading +y: its left is -x
