"""Reeds-Shepp (and forward-only Dubins) curves through OMPL, sampled into `Path`s.

OMPL 2.0.1's Python bindings give a curve's length and `interpolate` but not its segment words
(/work/shared/deps.md, section 1), so gears and cusps are read off the samples: a stretch is forward
when the heading and the motion agree. Stretches that hold a cusp are split until the cusp is a
sample of its own (see `sample_curve`), so every stretch between samples has one gear. The fraction
passed to `interpolate` is linear in arc length, so a sample's distance travelled is exact.

OMPL objects stay inside the functions that make them (deps.md: objects kept at module level next
to Python callbacks make nanobind report leaks at exit).
"""

from __future__ import annotations

import math

import numpy as np

from common.geometry import Pose2D
from planning.types import Path

_ompl_state: dict = {}


def ompl_modules(seed: int):
    """(ob, og, ou) with logging at warnings and the RNG seeded once per process (OMPL refuses a second seed)."""
    from ompl import base as ob, geometric as og, util as ou
    if not _ompl_state:
        ou.setLogLevel(ou.LOG_WARN)
        ou.RNG.setSeed(int(seed))
        _ompl_state["seed"] = int(seed)
    return ob, og, ou


def make_space(kind: str, turning_radius_m: float, bounds, seed: int = 7):
    """An OMPL Reeds-Shepp ("rs") or Dubins ("dubins") space over bounds (x_min, y_min, x_max, y_max)."""
    ob, _, _ = ompl_modules(seed)
    sp = ob.ReedsSheppStateSpace(turning_radius_m) if kind == "rs" else ob.DubinsStateSpace(turning_radius_m)
    b = ob.RealVectorBounds(2)
    b.setLow(0, bounds[0])
    b.setLow(1, bounds[1])
    b.setHigh(0, bounds[2])
    b.setHigh(1, bounds[3])
    sp.setBounds(b)
    return sp


def se2(sp, pose: Pose2D):
    s = sp.allocState()
    s.setXY(pose.x_m, pose.y_m)
    s.setYaw(pose.yaw_rad)
    return s


def sample_curve(sp, a: Pose2D, b: Pose2D, step_m: float, turning_radius_m: float) -> tuple[list, list]:
    """Poses along the space's optimal curve from a to b, at most `step_m` apart, with a sample within
    0.1 um of every cusp, and the distance travelled at each.

    A stretch between two samples holds a cusp exactly when its chord is shorter than the shortest chord
    of an arc of that length at the turning radius, 2 r sin(ds / 2r): such stretches are halved until
    they are cusp-free or under 0.1 um. Short Reeds-Shepp segments (a turn on the spot is a chain of
    tiny forward and reverse arcs) are found this way even when they are much shorter than the step."""
    s1, s2, tmp = se2(sp, a), se2(sp, b), sp.allocState()
    length = sp.distance(s1, s2)
    if length <= 1e-9:
        return [a.as_tuple()], [0.0]

    def at(f):
        sp.interpolate(s1, s2, f, tmp)
        return (tmp.getX(), tmp.getY(), tmp.getYaw())

    two_r = 2.0 * turning_radius_m
    tiny = 1e-7 / length

    def holds_cusp(f0, p0, f1, p1):
        ds = (f1 - f0) * length
        return math.hypot(p1[0] - p0[0], p1[1] - p0[1]) < two_r * math.sin(min(ds / two_r, math.pi / 2)) - 1e-10

    n = max(2, math.ceil(length / step_m) + 1)
    fr = [k / (n - 1) for k in range(n)]
    pts = [at(f) for f in fr]
    out_f, out_p = [fr[0]], [pts[0]]
    for k in range(1, n):
        stack = [(fr[k - 1], pts[k - 1], fr[k], pts[k])]
        while stack:                  # depth first, left half first: output stays ordered
            f0, p0, f1, p1 = stack.pop()
            if f1 - f0 > tiny and holds_cusp(f0, p0, f1, p1):
                fm = 0.5 * (f0 + f1)
                pm = at(fm)
                stack.append((fm, pm, f1, p1))
                stack.append((f0, p0, fm, pm))
            else:
                out_f.append(f1)
                out_p.append(p1)
    out_p[0], out_p[-1] = a.as_tuple(), b.as_tuple()
    return out_p, [f * length for f in out_f]


def assemble(segments, approach_segment: int | None, source: str) -> Path:
    """One `Path` from consecutive sampled curves [(poses, s), ...]; the final approach starts at the first
    sample of segment `approach_segment` (None: no approach)."""
    poses: list = []
    s_all: list = []
    approach_index = None
    waypoints = []
    offset = 0.0
    for n, (pts, s) in enumerate(segments):
        first = 0 if not poses else 1
        if n == approach_segment:
            approach_index = len(poses) - 1 if poses else 0
        waypoints.append(Pose2D(*pts[0]))
        poses.extend(pts[first:])
        s_all.extend(v + offset for v in s[first:])
        offset = s_all[-1]
    waypoints.append(Pose2D(*poses[-1]))
    P = np.array(poses, dtype=float)
    S = np.array(s_all, dtype=float)
    N = len(P)
    gears = np.ones(N, np.int8)
    curv = np.zeros(N)
    if N > 1:
        d = np.diff(P, axis=0)
        dyaw = (d[:, 2] + np.pi) % (2 * np.pi) - np.pi
        mid = P[:-1, 2] + 0.5 * dyaw
        g = np.where(np.cos(mid) * d[:, 0] + np.sin(mid) * d[:, 1] >= 0.0, 1, -1).astype(np.int8)
        ds = np.diff(S)
        still = ds <= 1e-12
        if still.any():             # a zero-length stretch keeps the gear before it
            idx = np.where(~still, np.arange(N - 1), 0)
            np.maximum.accumulate(idx, out=idx)
            g = g[idx]
        gears[:-1] = g
        gears[-1] = gears[-2]
        curv[:-1] = np.where(ds > 1e-12, dyaw / np.maximum(ds, 1e-12), 0.0)
        curv[-1] = curv[-2]
    changes = np.nonzero(gears[1:N - 1] != gears[:N - 2])[0] + 1 if N > 2 else np.zeros(0, int)
    cusp_idx = tuple(int(k) for k in changes)
    deduped = [waypoints[0]] + [w for prev, w in zip(waypoints, waypoints[1:]) if w != prev]
    return Path(P, S, gears, curv, cusp_idx, N - 1 if approach_index is None else approach_index, tuple(deduped), source)
