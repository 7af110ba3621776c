import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from common.geometry import Pose2D
from planning.reeds_shepp import assemble, make_space, sample_curve, se2

BOUNDS = (-10.0, -10.0, 10.0, 10.0)


def _path(a, b, kind="rs", rho=0.5, step=0.025):
    sp = make_space(kind, rho, BOUNDS)
    return assemble([sample_curve(sp, a, b, step, rho)], None, kind), sp


def test_straight_forward_and_reverse_have_no_cusp():
    fwd, _ = _path(Pose2D(0, 0, 0), Pose2D(1.5, 0, 0))
    assert fwd.cusps == 0 and set(fwd.directions.tolist()) == {1}
    assert fwd.length_m == pytest.approx(1.5) and fwd.reverse_length_m == 0.0
    rev, _ = _path(Pose2D(0, 0, 0), Pose2D(-1.0, 0, 0))
    assert rev.cusps == 0 and set(rev.directions.tolist()) == {-1}
    assert rev.reverse_length_m == pytest.approx(1.0)
    assert np.allclose(rev.curvature_1pm, 0.0)


def test_sideways_shift_has_two_cusps_located_exactly():
    wide, _ = _path(Pose2D(0, 0, 0), Pose2D(0, 1.0, 0), rho=0.8)
    assert wide.cusps == 2 and wide.length_m == pytest.approx(2.920 * 0.8, rel=1e-3)   # deps.md: 2.920 radii
    p, sp = _path(Pose2D(0, 0, 0), Pose2D(0, 1.0, 0))
    assert p.cusps == 2
    for k in p.cusp_indices:                                       # at a cusp the motion reverses: the pose is an extreme
        before, at, after = p.poses[k - 1], p.poses[k], p.poses[k + 1]
        h = np.array([math.cos(at[2]), math.sin(at[2])])
        assert np.sign(h @ (at[:2] - before[:2])) == -np.sign(h @ (after[:2] - at[:2]))
    assert abs(np.abs(p.curvature_1pm).max() - 2.0) < 1e-6        # arcs at 1 / 0.5 m


def test_forward_only_dubins_never_reverses():
    p, _ = _path(Pose2D(0, 0, 0), Pose2D(0, 1.0, 0), kind="dubins")
    assert p.cusps == 0 and p.reverse_length_m == 0.0
    assert p.length_m > _path(Pose2D(0, 0, 0), Pose2D(0, 1.0, 0))[0].length_m


@settings(max_examples=60, deadline=None)
@given(x=st.floats(-4, 4), y=st.floats(-4, 4), yaw=st.floats(-math.pi, math.pi), yaw0=st.floats(-math.pi, math.pi))
def test_sampled_curves_are_exact_and_consistent(x, y, yaw, yaw0):
    a, b = Pose2D(0.0, 0.0, yaw0), Pose2D(x, y, yaw)
    p, sp = _path(a, b)
    assert np.allclose(p.poses[0], a.as_tuple()) and np.allclose(p.poses[-1], b.as_tuple())
    if len(p.poses) == 1:
        assert p.length_m == 0.0 and math.hypot(x, y) < 1e-6
        return
    assert p.length_m == pytest.approx(sp.distance(se2(sp, a), se2(sp, b)), abs=1e-9)
    ds = np.diff(p.s_m)
    assert np.all(ds >= 0) and ds.max() <= 0.025 + 1e-9
    # chord lengths never exceed arc lengths, and they are nearly equal: no cusp hides inside a stretch
    # (only the sub-micrometre stretches that end at a cusp are exempt)
    chord = np.hypot(*np.diff(p.poses[:, :2], axis=0).T)
    assert np.all(chord <= ds + 1e-9)
    assert np.all((chord >= ds * 0.999 - 1e-9) | (ds < 2e-7))
    # the gear agrees with the motion on every stretch
    mid = p.poses[:-1, 2] + 0.5 * np.vectorize(math.remainder)(np.diff(p.poses[:, 2]), 2 * math.pi)
    along = np.cos(mid) * np.diff(p.poses[:, 0]) + np.sin(mid) * np.diff(p.poses[:, 1])
    moving = ds > 1e-6
    assert np.all(np.sign(along[moving]) == p.directions[:-1][moving])
    assert p.reverse_length_m <= p.length_m + 1e-12
    assert p.cusps <= 3      # an optimal Reeds-Shepp word has at most 3 gear changes (CCSCC types have 2)


def test_assemble_joins_segments_and_marks_the_approach():
    sp = make_space("rs", 0.5, BOUNDS)
    s = Pose2D(0, 0, 0)
    stg = Pose2D(2.0, 1.0, math.pi / 2)
    dock = stg.advanced(0.8)
    p = assemble([sample_curve(sp, s, stg, 0.025, 0.5), sample_curve(sp, stg, dock, 0.025, 0.5)], 1, "test")
    assert np.allclose(p.poses[p.approach_index], stg.as_tuple())
    assert p.s_m[-1] - p.s_m[p.approach_index] == pytest.approx(0.8)
    assert np.all(np.diff(p.s_m) > 0)                              # the joint sample is not repeated
    assert p.waypoints[0] == s and p.waypoints[-1] == dock
