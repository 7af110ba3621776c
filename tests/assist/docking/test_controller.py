"""The tracking law (assist/docking/controller.py) on an exact unicycle: no simulator, no planner.

The chair model here is the ideal differential drive (x' = v cos th, y' = v sin th, th' = omega),
integrated exactly along arcs, so what is tested is the law itself: Kanayama's Lyapunov function
never grows without command limits, the chair converges onto moving references forward and in
reverse with the configured limits, clip_command keeps the curvature, and settle() never steers.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from assist.docking.controller import ControllerConfig, Reference, clip_command, kanayama, settle, tracking_errors
from common.config import load_stage
from common.geometry import Pose2D

CFG = load_stage(ControllerConfig, "controller")
# The same gains without the command limits: the law exactly as Kanayama et al. analyse it.
UNLIMITED = dataclasses.replace(CFG, max_speed_mps=1e6, max_turn_radps=1e6)
DT_S = 1.0 / CFG.rate_hz


def arc_step(p: Pose2D, v: float, w: float, dt: float) -> Pose2D:
    """Exact unicycle motion for `dt` at constant (v, omega)."""
    if abs(w) < 1e-12:
        return Pose2D(p.x_m + v * dt * math.cos(p.yaw_rad), p.y_m + v * dt * math.sin(p.yaw_rad), p.yaw_rad)
    th = p.yaw_rad + w * dt
    return Pose2D(p.x_m + v / w * (math.sin(th) - math.sin(p.yaw_rad)),
                  p.y_m - v / w * (math.cos(th) - math.cos(p.yaw_rad)), th)


def reference(t: float, v: float, w: float) -> Reference:
    """A reference moving at constant (v, omega) from the origin: a line or a circle, either gear."""
    p = arc_step(Pose2D(0.0, 0.0, 0.0), v, w, t)
    return Reference(p.x_m, p.y_m, p.yaw_rad, v, w)


def track(offset, v, w, cfg, T_s, dt=DT_S):
    """Errors (N,3) and commands (N,2) of the law driving a unicycle that starts at `offset`
    (along, left, heading) from the reference's start pose."""
    r0 = reference(0.0, v, w)
    p = Pose2D(r0.x_m, r0.y_m, r0.yaw_rad).compose(Pose2D(*offset))
    errs, cmds = [], []
    for k in range(int(round(T_s / dt))):
        r = reference(k * dt, v, w)
        errs.append(tracking_errors(p, r))
        u = kanayama(p, r, cfg)
        cmds.append(u)
        p = arc_step(p, *u, dt)
    return np.array(errs), np.array(cmds)


def lyapunov(E: np.ndarray, cfg: ControllerConfig) -> np.ndarray:
    """Kanayama's V = (ex^2 + ey^2) / 2 + (1 - cos eth) / K_y (for the forward law; the reverse law is
    the same law in the frame turned by pi, where the errors keep their magnitudes)."""
    return 0.5 * (E[:, 0] ** 2 + E[:, 1] ** 2) + (1.0 - np.cos(E[:, 2])) / cfg.k_y_per_m2


def test_tracking_errors_are_the_reference_in_the_chairs_frame():
    chair = Pose2D(1.0, 2.0, math.pi / 2)            # facing +y
    ref = Reference(1.0, 2.5, math.pi / 2 + 0.2, 0.3, 0.0)
    ex, ey, eth = tracking_errors(chair, ref)
    assert (ex, ey) == pytest.approx((0.5, 0.0), abs=1e-12) and eth == pytest.approx(0.2)
    ex, ey, _ = tracking_errors(chair, Reference(0.7, 2.0, 0.0, 0.0, 0.0))   # facing +y, -x is on the left
    assert (ex, ey) == pytest.approx((0.0, 0.3), abs=1e-12)
    assert tracking_errors(chair, Reference(1.0, 2.0, -math.pi / 2 + 1e-3, 0, 0))[2] == pytest.approx(-math.pi + 1e-3)


def test_on_the_reference_the_law_is_pure_feedforward():
    ref = Reference(0.3, -0.2, 0.4, 0.35, 0.25)
    assert kanayama(Pose2D(0.3, -0.2, 0.4), ref, CFG) == pytest.approx((0.35, 0.25))
    rev = Reference(0.3, -0.2, 0.4, -0.25, 0.2)
    assert kanayama(Pose2D(0.3, -0.2, 0.4), rev, CFG) == pytest.approx((-0.25, 0.2))


@pytest.mark.parametrize("v, w", [(0.3, 0.0), (0.4, 0.5), (-0.25, 0.0), (-0.2, -0.4)],
                         ids=["forward line", "forward circle", "reverse line", "reverse circle"])
@pytest.mark.parametrize("offset", [(0.0, 0.2, 0.0), (-0.15, -0.1, 0.5), (0.2, 0.25, -0.8)],
                         ids=["lateral", "behind right, turned left", "ahead left, turned right"])
def test_converges_onto_a_moving_reference_with_the_configured_limits(v, w, offset):
    E, U = track(offset, v, w, CFG, T_s=20.0)
    pos = np.hypot(E[:, 0], E[:, 1])
    assert pos[-1] < 0.005 and abs(E[-1, 2]) < math.radians(0.5)
    # The commands respect the limits and end as the reference's own (v, omega).
    assert np.all(np.abs(U[:, 0]) <= CFG.max_speed_mps + 1e-12) and np.all(np.abs(U[:, 1]) <= CFG.max_turn_radps + 1e-12)
    assert U[-1] == pytest.approx((v, w), abs=5e-3)
    # Reversing stays in reverse gear once converged (the law does not flip the chair round).
    assert np.all(np.sign(U[-50:, 0]) == np.sign(v))


def test_a_lateral_offset_on_a_line_decays_without_overshooting_much():
    E, _ = track((0.0, 0.2, 0.0), 0.3, 0.0, CFG, T_s=10.0)   # the chair 0.2 m left of the line
    ey = -E[:, 1]                                             # the chair's offset (the error is the reverse)
    assert ey[0] == pytest.approx(0.2)
    # K_y = K_theta^2 / 4 (config/controller.yaml): critically damped at the reference speed, so the
    # chair crosses the line by at most a small fraction of the offset.
    assert ey.min() > -0.1 * 0.2
    half = int(np.argmax(ey < 0.1))
    assert 0 < half * DT_S < 3.0 and abs(ey[-1]) < 1e-3


offsets = st.tuples(st.floats(-0.3, 0.3), st.floats(-0.3, 0.3), st.floats(-1.2, 1.2))
gears = st.sampled_from([1.0, -1.0])


@settings(max_examples=60, deadline=None)
@given(offset=offsets, gear=gears, speed=st.floats(0.1, 0.6), turn=st.floats(-1.0, 1.0))
def test_without_limits_the_lyapunov_function_never_grows(offset, gear, speed, turn):
    v = gear * speed
    w = turn * 0.8 * min(1.0, speed / 0.5)   # the planner's arcs: omega <= 0.8 rad/s, radius >= 0.5 m
    E, _ = track(offset, v, w, UNLIMITED, T_s=8.0, dt=0.01)
    V = lyapunov(E, UNLIMITED)
    assert np.all(np.isfinite(V))
    # dV/dt <= 0 holds in continuous time; holding each command for a 10 ms step adds O(dt^2) terms,
    # measured below 1e-6 of V(0) per step, so 1e-5 V(0) is the allowance for the sampling alone.
    assert np.all(np.diff(V) <= 1e-5 * V[0] + 1e-12)
    assert V[-1] <= 0.5 * V[0] + 1e-12


@settings(max_examples=60, deadline=None)
@given(offset=offsets, gear=gears, speed=st.floats(0.1, 0.6), turn=st.floats(-1.0, 1.0))
def test_with_limits_random_offsets_never_blow_up_and_the_error_falls(offset, gear, speed, turn):
    v = gear * speed
    w = turn * 0.8 * min(1.0, speed / 0.5)
    E, U = track(offset, v, w, CFG, T_s=25.0)
    V = lyapunov(E, CFG)
    pos = np.hypot(E[:, 0], E[:, 1])
    assert np.all(np.isfinite(E)) and np.all(np.isfinite(U))
    assert pos.max() < 1.0                        # saturation may slow it, never throws the chair away
    assert V[-1] < 1e-3 * V[0] + 1e-10             # and the error ends a thousand times smaller


@settings(max_examples=200, deadline=None)
@given(v=st.floats(-5.0, 5.0), w=st.floats(-5.0, 5.0), vmax=st.floats(0.1, 2.0), wmax=st.floats(0.1, 2.0))
def test_clip_command_fits_both_limits_and_keeps_the_curvature(v, w, vmax, wmax):
    cv, cw = clip_command(v, w, vmax, wmax)
    assert abs(cv) <= vmax * (1 + 1e-12) and abs(cw) <= wmax * (1 + 1e-12)
    # One common scale factor in (0, 1]: the same path (curvature w / v), only slower.
    assert math.copysign(1.0, cv) == math.copysign(1.0, v) or cv == 0.0
    assert cv * w == pytest.approx(cw * v, rel=1e-9, abs=1e-12)
    if abs(v) <= vmax and abs(w) <= wmax:
        assert (cv, cw) == (v, w)
    else:
        assert max(abs(cv) / vmax, abs(cw) / wmax) == pytest.approx(1.0)


@settings(max_examples=60, deadline=None)
@given(ex=st.floats(-0.1, 0.1), ey=st.floats(-0.05, 0.05), eth=st.floats(-0.1, 0.1))
def test_settle_creeps_straight_onto_the_goal_and_never_passes_it(ex, ey, eth):
    goal = Pose2D(2.0, 1.0, 0.7)
    chair = goal.compose(Pose2D(-ex, -ey, -eth))
    along = [tracking_errors(chair, Reference(*goal.as_tuple(), 0.0, 0.0))[0]]
    for _ in range(int(CFG.settle_timeout_s * CFG.rate_hz)):
        v, w = settle(chair, goal, CFG)
        assert w == 0.0 and abs(v) <= CFG.settle_speed_mps + 1e-12   # never steers, never fast
        chair = arc_step(chair, v, w, DT_S)
        along.append(tracking_errors(chair, Reference(*goal.as_tuple(), 0.0, 0.0))[0])
    along = np.array(along)
    # The along-track error shrinks monotonically and keeps its sign: the footrest never goes past the
    # goal (under the table) to come back.
    assert np.all(np.diff(np.abs(along)) <= 1e-12)
    assert np.all(along * np.sign(along[0]) >= -1e-12)
    assert abs(along[-1]) <= CFG.settle_position_m
    assert chair.yaw_rad == pytest.approx(goal.yaw_rad - eth)   # heading untouched
