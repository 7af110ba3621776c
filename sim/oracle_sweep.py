"""Sliding a box along a straight edge or round a circle and finding where it fits.

The oracle's free intervals come from here. A placement is tested against the scene's exact
solids (`sim.solids.solids_intersect`, the same test as the scene's overlap check). Positions
are swept at a fixed step and every free/blocked transition is bisected to a tolerance; the
end reported is always the free side of the last bracket, so every reported interval is free
at both ends and lies within `tol` of the exact end.

The sweep can only miss a free interval shorter than the step (a gap between two obstacles
within one step of the box width); a blocked stretch is never missed, because every obstacle
blocks at least one box width of centre positions.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from common.geometry import Pose2D
from sim.solids import Solid, box_solid, solids_intersect

# Faces that touch within this distance do not count as a collision (matches sim.scene's check
# in spirit, tighter: the oracle should not call a placement blocked by a rounding error).
TOUCH_TOL_M = 1e-6

Blockers = tuple[str, ...]  # "owner:part" names of the solids a placement hits; empty = free


def box_at(location: Pose2D, width_m: float, depth_m: float, height_m: float, z0_m: float = 0.0,
           owner: str = "box", part: str = "box") -> Solid:
    """The box whose outer face is centred on `location`, `width_m` across, extending `depth_m`
    along the location's heading, from height `z0_m` to `z0_m + height_m`."""
    c = location.advanced(depth_m / 2.0)
    return box_solid(owner, part, (c.x_m, c.y_m, z0_m + height_m / 2.0), (depth_m, width_m, height_m),
                     location.yaw_rad)


class Obstacles:
    """The solids a moving box may hit, with a bounding-circle prefilter so each test is cheap."""

    def __init__(self, solids: list[Solid], below_m: float, region: Solid | None = None):
        """Keep solids that start below `below_m` (the box's top) and, if given, meet `region`
        (the union of all placements)."""
        keep = [s for s in solids if s.z_min < below_m - TOUCH_TOL_M
                and (region is None or solids_intersect(region, s, TOUCH_TOL_M))]
        self.solids = keep
        if keep:
            self._centres = np.array([s.center[:2] for s in keep], float)
            self._radii = np.array([_bounding_radius(s) for s in keep])
        else:
            self._centres, self._radii = np.zeros((0, 2)), np.zeros(0)

    def hits(self, box: Solid) -> Blockers:
        if not self.solids:
            return ()
        d = np.hypot(*(self._centres - np.array(box.center[:2])).T)
        near = np.flatnonzero(d < self._radii + _bounding_radius(box) + TOUCH_TOL_M)
        return tuple(sorted({f"{self.solids[i].owner}:{self.solids[i].part}" for i in near
                             if solids_intersect(box, self.solids[i], TOUCH_TOL_M)}))


def _bounding_radius(s: Solid) -> float:
    return s.radius_m if s.kind == "cylinder" else math.hypot(s.size[0], s.size[1]) / 2.0


@dataclass(frozen=True)
class Sweep:
    """Result of one sweep: free runs [(a, b)], blocked runs [(a, b, blockers)] in position units."""

    free: tuple[tuple[float, float], ...]
    blocked: tuple[tuple[float, float, Blockers], ...]
    full: bool = False  # circular sweeps only: free all the way round


def _bisect(test: Callable[[float], Blockers], bad: float, good: float, tol: float) -> float:
    """Shrink the bracket (bad = blocked, good = free) to `tol`; return the free side."""
    while abs(good - bad) > tol:
        mid = 0.5 * (bad + good)
        if test(mid):
            bad = mid
        else:
            good = mid
    return good


def sweep_line(test: Callable[[float], Blockers], lo: float, hi: float, step: float, tol: float) -> Sweep:
    """Free and blocked runs of positions in [lo, hi]. Empty when hi < lo (nothing fits)."""
    if hi < lo:
        return Sweep((), ())
    n = max(1, math.ceil((hi - lo) / step))
    xs = np.linspace(lo, hi, n + 1)
    hit = [test(float(x)) for x in xs]
    free, i = [], 0
    while i <= n:
        if hit[i]:
            i += 1
            continue
        j = i
        while j < n and not hit[j + 1]:
            j += 1
        a = float(xs[0]) if i == 0 else _bisect(test, float(xs[i - 1]), float(xs[i]), tol)
        b = float(xs[n]) if j == n else _bisect(test, float(xs[j + 1]), float(xs[j]), tol)
        free.append((a, b))
        i = j + 1
    return Sweep(tuple(free), _complement(free, lo, hi, xs, hit))


def _complement(free, lo, hi, xs, hit) -> tuple:
    """Blocked runs between the free runs, each with the union of blockers at its samples."""
    bounds = [lo] + [v for run in free for v in run] + [hi]
    out = []
    for a, b in zip(bounds[0::2], bounds[1::2]):
        if b > a:
            names = sorted({nm for x, h in zip(xs, hit) if a <= x <= b for nm in h})
            out.append((float(a), float(b), tuple(names)))
    return tuple(out)


def _wrap(a: float) -> float:
    return float((a + math.pi) % (2.0 * math.pi) - math.pi)


def sweep_circle(test: Callable[[float], Blockers], start: float, n: int, tol: float) -> Sweep:
    """Free and blocked arcs of angles, sampled at `n` angles from `start` round the full circle.

    Arcs are reported as (a, b) with a in [-pi, pi) and b > a (b may pass pi)."""
    ths = start + 2.0 * math.pi * np.arange(n) / n
    hit = [test(float(t)) for t in ths]
    if not any(hit):
        return Sweep(((-math.pi, math.pi),), (), full=True)
    if all(hit):
        return Sweep((), ((-math.pi, math.pi, tuple(sorted({nm for h in hit for nm in h}))),))
    k0 = next(k for k in range(n) if hit[k])           # walk from a blocked sample, once round
    ang = [float(ths[k0]) + 2.0 * math.pi * i / n for i in range(n + 1)]
    h = [hit[(k0 + i) % n] for i in range(n + 1)]
    runs, i = [], 1
    while i < n:
        if h[i]:
            i += 1
            continue
        j = i
        while not h[j + 1]:
            j += 1
        runs.append((_bisect(test, ang[i - 1], ang[i], tol), _bisect(test, ang[j + 1], ang[j], tol)))
        i = j + 1
    free = tuple((_wrap(a), _wrap(a) + (b - a)) for a, b in runs)
    blocked = []
    for m, (a, b) in enumerate(runs):              # the gap after each free run, up to the next one
        ga, gb = b, (runs[m + 1][0] if m + 1 < len(runs) else runs[0][0] + 2.0 * math.pi)
        names = sorted({nm for t, hh in zip(ang[:n], h[:n]) for nm in hh
                        if ga <= t <= gb or ga <= t + 2.0 * math.pi <= gb})
        blocked.append((_wrap(ga), _wrap(ga) + (gb - ga), tuple(names)))
    return Sweep(free, tuple(blocked))
