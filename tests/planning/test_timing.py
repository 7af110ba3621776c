import math

import numpy as np
import pytest
from hypothesis import example, given, settings, strategies as st

from common.geometry import Pose2D
from planning.config import TimingConfig
from planning.reeds_shepp import assemble, make_space, sample_curve
from planning.timing import time_path

TC = TimingConfig()
SP = make_space("rs", 0.5, (-10.0, -10.0, 10.0, 10.0))
TOL = 1e-6   # relative tolerance on every limit (Ruckig's profiles are exact up to rounding)


def _docking_path(start: Pose2D, staging: Pose2D, approach_m: float = 0.8):
    dock = staging.advanced(approach_m)
    return assemble([sample_curve(SP, start, staging, 0.025, 0.5), sample_curve(SP, staging, dock, 0.025, 0.5)], 1, "t")


def assert_within_limits(traj, cfg=TC):
    for pc in traj.pieces:
        lim = {"forward": cfg.forward, "reverse": cfg.reverse, "approach": cfg.approach}[pc.kind]
        assert pc.v_cap_mps <= lim.v_max_mps + 1e-12 and pc.a_max_mps2 == lim.a_max_mps2
        sel = (traj.t_s >= pc.t0_s - 1e-12) & (traj.t_s <= pc.t0_s + pc.duration_s + 1e-12)
        if not sel.any():       # a piece shorter than the sampling interval has no samples to check
            assert pc.duration_s < 1.0 / cfg.rate_hz + 1e-9
            continue
        assert np.abs(traj.v_mps[sel]).max() <= pc.v_cap_mps * (1 + TOL) + 1e-12
        assert np.abs(traj.accel_mps2[sel]).max() <= pc.a_max_mps2 * (1 + TOL) + 1e-12
        assert np.abs(traj.jerk_mps3[sel]).max() <= pc.j_max_mps3 * (1 + TOL) + 1e-12
        # a piece never runs against its gear
        assert np.all(traj.v_mps[sel] * pc.direction >= -1e-9)
    assert np.abs(traj.omega_radps).max() <= cfg.omega_max_radps * (1 + TOL) + 1e-12


def test_sideways_docking_splits_at_cusps_and_staging():
    p = _docking_path(Pose2D(0, 0, 0), Pose2D(0, 1.0, 0))
    assert p.cusps == 2
    tr = time_path(p, TC)
    kinds = [pc.kind for pc in tr.pieces]
    assert kinds[-1] == "approach" and kinds.count("reverse") >= 1 and len(kinds) == 4
    for a, b in zip(tr.pieces, tr.pieces[1:]):
        assert a.t0_s + a.duration_s == pytest.approx(b.t0_s)
        if a.direction != b.direction:
            assert a.v_end_mps == 0.0 and b.v_start_mps == 0.0       # stop to change gear
    assert_within_limits(tr)
    assert tr.pieces[-1].v_cap_mps == TC.approach.v_max_mps


def test_samples_start_and_end_at_rest_on_the_path_ends():
    p = _docking_path(Pose2D(0, 0, 0.3), Pose2D(2.5, 1.0, 1.2))
    tr = time_path(p, TC)
    assert np.allclose(tr.poses[0], p.poses[0]) and np.allclose(tr.poses[-1], p.poses[-1])
    assert tr.v_mps[0] == 0.0 and tr.v_mps[-1] == 0.0
    dt = np.diff(tr.t_s)
    assert np.allclose(dt[:-1], 1.0 / TC.rate_hz) and 0 < dt[-1] <= 1.0 / TC.rate_hz + 1e-12
    assert tr.duration_s == pytest.approx(sum(pc.duration_s for pc in tr.pieces))


def test_arc_pieces_are_slowed_to_the_turn_rate_limit():
    p = _docking_path(Pose2D(0, 0, 0), Pose2D(1.5, 1.5, math.pi / 2))   # a quarter turn, then the approach
    tr = time_path(p, TC)
    first = tr.pieces[0]
    assert first.v_cap_mps == pytest.approx(TC.omega_max_radps * 0.5)   # omega_max * turning radius
    assert np.abs(tr.omega_radps).max() == pytest.approx(TC.omega_max_radps, rel=1e-3)
    assert_within_limits(tr)


def test_same_gear_into_the_approach_rolls_on_at_the_approach_speed():
    p = _docking_path(Pose2D(0, 0, 0), Pose2D(2.0, 0, 0))               # straight on, no cusp
    tr = time_path(p, TC)
    assert [pc.kind for pc in tr.pieces] == ["forward", "approach"]
    assert tr.pieces[0].v_end_mps == pytest.approx(TC.approach.v_max_mps)
    k = np.searchsorted(tr.t_s, tr.pieces[1].t0_s)
    assert tr.v_mps[k] == pytest.approx(TC.approach.v_max_mps, abs=1e-6)
    assert_within_limits(tr)


def test_a_short_run_in_falls_back_to_a_stop():
    p = _docking_path(Pose2D(0, 0, 0), Pose2D(0.01, 0, 0))               # 1 cm before the staging pose
    tr = time_path(p, TC)
    assert_within_limits(tr)
    assert np.all(np.diff(tr.x_m) >= -1e-12)                             # never rolls backwards


def test_current_speed_is_used_when_it_fits():
    p = _docking_path(Pose2D(0, 0, 0), Pose2D(3.0, 0, 0))
    tr = time_path(p, TC, v0_mps=0.3)
    assert tr.v_mps[0] == pytest.approx(0.3) and tr.pieces[0].v_start_mps == pytest.approx(0.3)
    tr2 = time_path(p, TC, v0_mps=-0.3)                                   # wrong way: starts from rest
    assert tr2.v_mps[0] == 0.0


def test_at_time_interpolates_and_clamps():
    p = _docking_path(Pose2D(0, 0, 0), Pose2D(2.0, 1.0, 0.5))
    tr = time_path(p, TC)
    k = len(tr.t_s) // 2
    s = tr.at_time(float(tr.t_s[k]))
    assert (s.x_m, s.y_m, s.v_mps) == pytest.approx((tr.x_m[k], tr.y_m[k], tr.v_mps[k]))
    mid = tr.at_time(0.5 * (tr.t_s[k] + tr.t_s[k + 1]))
    assert mid.x_m == pytest.approx(0.5 * (tr.x_m[k] + tr.x_m[k + 1]))
    assert tr.at_time(-5.0).pose == Pose2D(*tr.poses[0]) and tr.at_time(1e9).pose == Pose2D(*tr.poses[-1])
    with pytest.raises(ValueError):
        tr.at_time(float("nan"))
    assert tr.sample(1.0) == tr.at_time(1.0)


def test_trajectory_arrays_are_read_only():
    tr = time_path(_docking_path(Pose2D(0, 0, 0), Pose2D(1.0, 0, 0)), TC)
    with pytest.raises(ValueError):
        tr.x_m[0] = 1.0


@settings(max_examples=40, deadline=None)
@given(x=st.floats(-3, 3), y=st.floats(-3, 3), yaw=st.floats(-math.pi, math.pi), yaw0=st.floats(-math.pi, math.pi),
       rate=st.sampled_from([10.0, 50.0, 100.0]))
@example(x=0.0, y=1e-12, yaw=0.0, yaw0=0.0, rate=10.0)     # a sideways step of nothing: a piece with no samples
def test_random_paths_keep_every_limit(x, y, yaw, yaw0, rate):
    cfg = TimingConfig(rate_hz=rate)
    p = _docking_path(Pose2D(0, 0, yaw0), Pose2D(x, y, yaw))
    tr = time_path(p, cfg)
    assert_within_limits(tr, cfg)
    assert np.allclose(tr.poses[-1], p.poses[-1])
    # position along the path follows the speeds: the distance covered matches the path's length
    dist = np.sum(np.hypot(np.diff(tr.x_m), np.diff(tr.y_m)))
    assert dist <= p.length_m + 1e-6 and dist >= p.length_m * 0.98 - 0.02
