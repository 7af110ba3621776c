import math

import numpy as np
import pytest
from hypothesis import given, strategies as st

from common.geometry import Pose2D, angle_diff, oriented_box_corners, polygons_overlap, wrap_angle

finite = st.floats(min_value=-50, max_value=50, allow_nan=False)
angles = st.floats(min_value=-20, max_value=20, allow_nan=False)


@given(finite, finite, angles, finite, finite, angles)
def test_compose_inverse_roundtrip(x, y, a, u, v, b):
    p, q = Pose2D(x, y, a), Pose2D(u, v, b)
    r = p.compose(q).relative_to(p)
    assert r.x_m == pytest.approx(q.x_m, abs=1e-6) and r.y_m == pytest.approx(q.y_m, abs=1e-6)
    assert abs(angle_diff(r.yaw_rad, q.yaw_rad)) < 1e-6


@given(angles)
def test_wrap_range(a):
    w = wrap_angle(a)
    assert -math.pi <= w < math.pi and math.isclose(math.cos(w), math.cos(a), abs_tol=1e-9)


def test_pose_rejects_non_finite():
    with pytest.raises(ValueError, match="x_m"):
        Pose2D(float("nan"), 0, 0)


def test_advanced_moves_along_heading():
    p = Pose2D(1, 2, math.pi / 2).advanced(0.5)
    assert p.x_m == pytest.approx(1) and p.y_m == pytest.approx(2.5)


@given(finite, finite, angles, st.floats(0.1, 3), st.floats(0.1, 3), st.floats(-5, 5), st.floats(-5, 5))
def test_box_overlap_symmetric_and_matches_separation(x, y, a, L, W, dx, dy):
    A = oriented_box_corners((x, y), a, L, W)
    B = oriented_box_corners((x + dx, y + dy), -a, L, W)
    assert polygons_overlap(A, B) == polygons_overlap(B, A)
    if math.hypot(dx, dy) > math.hypot(L, W):   # beyond both circumscribed circles
        assert not polygons_overlap(A, B)
    if math.hypot(dx, dy) < min(L, W) / 2:      # centre inside the inscribed circle of each
        assert polygons_overlap(A, B)
