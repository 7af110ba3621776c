"""Time a path with Ruckig: one jerk-limited move along arc length per piece.

The path is cut at every cusp (the chair stops to change gear) and where the straight final approach
begins. Each piece is a 1-DOF Ruckig problem s(t) from its start to its end with the limits of its
kind (forward, reverse, or the gentler final approach). Ruckig knows nothing of the path's shape, so
each piece's speed cap is lowered to omega_max / (its largest curvature): the turn rate then stays
within omega_max everywhere on the piece. Pieces meet at rest except at the staging pose when the gear
does not change: there the chair rolls on at the approach speed (checked: no piece may run backwards
or overshoot its end; if one would, that boundary falls back to rest).

Ruckig's intermediate waypoints need its cloud service (deps.md section 2), so pieces are chained by
hand. Each phase of a Ruckig profile has constant jerk, so the samples are evaluated in closed form
from the profile (exact positions, speeds, accelerations and jerks at every sample).
"""

from __future__ import annotations

import math

import numpy as np
from ruckig import InputParameter, Result, Ruckig, Trajectory as RuckigTrajectory

from common.errors import DockassistError
from planning.config import MotionLimits, TimingConfig
from planning.types import Path, Piece, Trajectory


class TimingFailed(DockassistError):
    """Ruckig could not time a piece (a bug or a nonsensical limit, never a user's input)."""


def _pieces(path: Path):
    N = len(path.poses)
    cuts = sorted({0, N - 1, path.approach_index, *path.cusp_indices})
    out = []
    for a, b in zip(cuts, cuts[1:]):
        if path.s_m[b] - path.s_m[a] > 1e-9:
            out.append((a, b))
    return out


def _limits(cfg: TimingConfig, kind: str) -> MotionLimits:
    return {"forward": cfg.forward, "reverse": cfg.reverse, "approach": cfg.approach}[kind]


def _solve(length, v_cap, lim: MotionLimits, v_start, v_end):
    otg, inp, tr = Ruckig(1), InputParameter(1), RuckigTrajectory(1)
    inp.current_position, inp.current_velocity, inp.current_acceleration = [0.0], [v_start], [0.0]
    inp.target_position, inp.target_velocity, inp.target_acceleration = [length], [v_end], [0.0]
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = [v_cap], [lim.a_max_mps2], [lim.j_max_mps3]
    res = otg.calculate(inp, tr)
    if res != Result.Working:
        raise TimingFailed(f"Ruckig returned {res} for a {length:.3f} m piece (v {v_start:.3f} -> {v_end:.3f}, cap {v_cap:.3f})")
    pr = tr.profiles[0][0]
    if pr.brake.duration > 0:
        raise TimingFailed("Ruckig needed a brake phase: the piece's start speed exceeds its cap")
    return tr.duration, pr


def _evaluate(pr, tau: np.ndarray):
    """Closed-form s, v, a, j of a Ruckig profile at local times tau (constant jerk per phase)."""
    t = np.asarray(pr.t, float)
    cum = np.concatenate([[0.0], np.cumsum(t)])
    k = np.clip(np.searchsorted(cum, tau, side="right") - 1, 0, len(t) - 1)
    d = tau - cum[k]
    j = np.asarray(pr.j, float)[k]
    a0, v0, p0 = (np.asarray(x, float)[:len(t)][k] for x in (pr.a, pr.v, pr.p))
    return p0 + v0 * d + a0 * d * d / 2 + j * d ** 3 / 6, v0 + a0 * d + j * d * d / 2, a0 + j * d, j


def _piece_ok(pr, duration, length) -> bool:
    """Does the move never run backwards? The speed's extremes lie at phase ends or where the
    acceleration crosses zero inside a phase; speed >= 0 throughout also keeps s within [0, length]."""
    t = np.asarray(pr.t, float)
    cum = np.concatenate([[0.0], np.cumsum(t)])
    a0, j = np.asarray(pr.a, float)[:len(t)], np.asarray(pr.j, float)
    with np.errstate(divide="ignore", invalid="ignore"):
        t_star = np.where(j != 0.0, -a0 / j, -1.0)
    inner = cum[:-1][(t_star > 0) & (t_star < t)] + t_star[(t_star > 0) & (t_star < t)]
    _, v, _, _ = _evaluate(pr, np.clip(np.concatenate([cum, inner]), 0.0, duration))
    return bool(v.min() >= -1e-9)


def time_path(path: Path, cfg: TimingConfig | None = None, v0_mps: float = 0.0) -> Trajectory:
    """The path as a time-stamped trajectory at `cfg.rate_hz`. `v0_mps` (signed) is the chair's speed now;
    it is used when it points along the first piece's gear and the first piece can absorb it."""
    cfg = cfg or TimingConfig()
    spans = _pieces(path)
    if not spans:   # start == goal: a single resting sample
        p = path.poses[-1]
        return Trajectory([0.0], [p[0]], [p[1]], [p[2]], [0.0], [0.0], [0.0], [0.0], [int(path.directions[-1])], ())
    kinds, dirs, caps, lims, lengths = [], [], [], [], []
    for a, b in spans:
        d = int(path.directions[a])
        kind = "approach" if a >= path.approach_index and path.approach_index < len(path.poses) - 1 else (
            "forward" if d > 0 else "reverse")
        lim = _limits(cfg, kind)
        kmax = float(np.abs(path.curvature_1pm[a:b]).max()) if b > a else 0.0
        cap = lim.v_max_mps if kmax <= 1e-9 else min(lim.v_max_mps, cfg.omega_max_radps / kmax)
        kinds.append(kind), dirs.append(d), caps.append(cap), lims.append(lim)
        lengths.append(float(path.s_m[b] - path.s_m[a]))
    n = len(spans)
    vb = [0.0] * (n + 1)
    if v0_mps * dirs[0] > 0:
        vb[0] = min(abs(v0_mps), caps[0])
    for i in range(1, n):
        if dirs[i] == dirs[i - 1] and spans[i][0] not in path.cusp_indices:
            vb[i] = min(caps[i - 1], caps[i])
    solved = [None] * n
    i = 0
    while i < n:
        dur, pr = _solve(lengths[i], caps[i], lims[i], vb[i], vb[i + 1])
        if not _piece_ok(pr, dur, lengths[i]):
            if vb[i + 1] > 0 and i + 1 < n:
                vb[i + 1] = 0.0      # cannot roll on into the next piece: stop at the boundary
                continue
            if vb[i] > 0:
                if i == 0:
                    vb[0] = 0.0      # the chair's current speed cannot be absorbed: plan from rest
                    continue
                vb[i] = 0.0          # restart the previous piece with a stop here
                i -= 1
                continue
            raise TimingFailed(f"Ruckig's move for piece {i} ({lengths[i]:.3f} m) runs backwards")
        solved[i] = (dur, pr)
        i += 1
    dt = 1.0 / cfg.rate_hz
    t0s = np.concatenate([[0.0], np.cumsum([d for d, _ in solved])])
    total = float(t0s[-1])
    times = np.arange(0.0, total, dt)
    if total - times[-1] < 1e-6 and len(times) > 1:
        times = times[:-1]
    times = np.append(times, total)
    S = path.s_m
    keep = np.concatenate([[True], np.diff(S) > 1e-12])
    yaw_u = np.unwrap(path.poses[:, 2])
    cols = {k: np.empty(len(times)) for k in ("x", "y", "yaw", "v", "w", "a", "j")}
    direction = np.empty(len(times), np.int8)
    pieces = []
    for i, ((a, b), (dur, pr)) in enumerate(zip(spans, solved)):
        lo = np.searchsorted(times, t0s[i], side="left")
        hi = len(times) if i == n - 1 else np.searchsorted(times, t0s[i + 1], side="left")
        tau = np.clip(times[lo:hi] - t0s[i], 0.0, dur)
        s_loc, v_loc, a_loc, j_loc = _evaluate(pr, tau)
        s_glob = S[a] + np.clip(s_loc, 0.0, lengths[i])
        if i == n - 1:
            s_glob[-1] = S[b]
        cols["x"][lo:hi] = np.interp(s_glob, S[keep], path.poses[keep, 0])
        cols["y"][lo:hi] = np.interp(s_glob, S[keep], path.poses[keep, 1])
        cols["yaw"][lo:hi] = np.interp(s_glob, S[keep], yaw_u[keep])
        chord = np.clip(np.searchsorted(S, s_glob, side="right") - 1, a, b - 1)
        d = dirs[i]
        cols["v"][lo:hi] = d * v_loc
        cols["w"][lo:hi] = path.curvature_1pm[chord] * v_loc
        cols["a"][lo:hi] = d * a_loc
        cols["j"][lo:hi] = d * j_loc
        direction[lo:hi] = d
        pieces.append(Piece(kinds[i], d, float(t0s[i]), float(dur), lengths[i], caps[i], lims[i].a_max_mps2,
                            lims[i].j_max_mps3, vb[i], vb[i + 1]))
    last = path.poses[-1]
    cols["x"][-1], cols["y"][-1], cols["yaw"][-1] = last[0], last[1], yaw_u[-1]
    cols["v"][-1] = cols["a"][-1] = cols["w"][-1] = 0.0
    yaw = (cols["yaw"] + math.pi) % (2 * math.pi) - math.pi
    return Trajectory(times, cols["x"], cols["y"], yaw, cols["v"], cols["w"], cols["a"], cols["j"], direction,
                      tuple(pieces))
