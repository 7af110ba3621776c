"""Is the chair's footprint at (x, y, yaw) free of every occupied cell? Exact at the grid's resolution.

The rule (see planning/footprint.py): a pose is invalid when some occupied cell's closed square
touches a body part that reaches into that cell's layer. `is_valid` decides this exactly, and fast,
by certified tests on each layer's Euclidean distance transform (EDT, distance from a cell centre to
the nearest occupied cell centre) and by splitting the part's rectangle where they cannot decide:

- a tile (a sub-rectangle of a part, centre q, half-diagonal r) is free when the nearest occupied
  centre is farther than r + res/sqrt(2) from q (a cell that touches the tile has its centre within
  that distance); the EDT at q's cell, minus q's offset from that cell's centre, bounds it from below;
- a tile is in collision when q's own cell is occupied, or when the EDT plus that offset, minus half a
  cell, is within the tile's inscribed half-width (some occupied square then reaches into the tile);
- otherwise the part of the tile inside the free disc round q (radius: that lower bound minus
  res/sqrt(2); no occupied square touches it) is set aside and the two ends left over along the
  tile's longer side are tested the same way (plain halving when the disc is narrower than the tile);
  tiles no larger than 1.5 cells are tested exactly against each occupied cell nearby (separating
  axes of two boxes).

So the answer equals a brute-force test of every occupied cell against every part (the tests check
this on random maps and poses); no extra clearance is added. A first lookup tests the disc round the
whole chair against both layers at once, so far from obstacles one lookup decides; near them the
cost grows with the length of footprint edge close to an obstacle.

Why not a cover of discs (deps.md's ~1 us checker): discs whose union holds a rectangle bulge past
it, e.g. three discs over the 0.95 x 0.60 m base reach 0.18 m beyond its ends and 3.9 cm beyond its
sides, and docking is exactly the case where the chair's front must get within centimetres of table
legs and under an edge. Measured by `dockassist bench --only planning` on this 2-core VM: 1.5-3 us
per check at uniformly random poses of the bench scenes, 11-31 us within 5 cm of an obstacle.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from common.errors import InputError
from common.geometry import Pose2D
from common.robot import WheelchairConfig
from planning.footprint import (Rect, max_reach_m, part_rect, parts_in_band, rect_cell_distances,
                                touching_cells, union_cover)
from planning.occupancy import LAYERS, OccupancyGrid
from planning.types import Contact

_EPS = 1e-6  # metres; covers float32 rounding of the EDT so that certificates stay sound


class _Layer:
    """One layer's lookups as flat Python sequences (scalar indexing of lists is several times faster than numpy)."""

    def __init__(self, name: str, occ: np.ndarray, res: float, rects: tuple[Rect, ...], all_parts: tuple[Rect, ...]):
        self.name, self.rects, self.all_parts = name, rects, all_parts
        self.occ_array = occ
        self.any = bool(occ.any())
        self.occ = occ.astype(np.uint8).ravel().tobytes()
        if self.any:
            edt = cv2.distanceTransform((~occ).astype(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
            self.edt_array = edt.astype(np.float64) * res
        else:
            self.edt_array = np.full(occ.shape, np.inf)
        self.edt = self.edt_array.ravel().tolist()


class StateValidity:
    """The planner's view of the world: `is_valid(x, y, yaw)` for the chair's base pose.

    `bounds` is the area the base origin may occupy: the grid shrunk by the footprint's reach (plus a
    cell), so the whole footprint always lies inside the mapped area. Outside it, poses are invalid.
    """

    def __init__(self, grid: OccupancyGrid, chair: WheelchairConfig | None = None):
        chair = chair or WheelchairConfig()
        self.grid, self.chair = grid, chair
        self.resolution_m = res = grid.resolution_m
        tallest = max(chair.parts, key=lambda p: p.z1_m)
        if tallest.z1_m > grid.config.head_height_m:
            raise InputError(f"the chair's {tallest.name} reaches {tallest.z1_m} m, above the obstacle grid's "
                             f"head_height_m {grid.config.head_height_m} m: raise grid.head_height_m in config/planner.yaml")
        self._layers: list[_Layer] = []
        all_rects = []
        for name in LAYERS:
            parts = tuple(part_rect(p) for p in parts_in_band(chair, *grid.band(name)))
            all_rects += parts
            if parts:
                self._layers.append(_Layer(name, grid.occupied(name), res, union_cover(parts), parts))
        self._active = [L for L in self._layers if L.any]
        self.reach_m = max_reach_m(all_rects)
        gx0, gy0, gx1, gy1 = grid.bounds
        m = self.reach_m + res
        self.bounds = (gx0 + m, gy0 + m, gx1 - m, gy1 - m)
        if self.bounds[2] <= self.bounds[0] or self.bounds[3] <= self.bounds[1]:
            raise InputError(f"the obstacle grid {gx1 - gx0:.2f} x {gy1 - gy0:.2f} m is too small to hold the chair "
                             f"(needs more than {2 * m:.2f} m each way)")
        self._x0, self._y0, self._cols = grid.origin_x_m, grid.origin_y_m, grid.cols
        self._inv = 1.0 / res
        self._h = res / 2.0
        self._hd = res / math.sqrt(2.0)
        self._leaf = 0.75 * res   # leaf tiles: at most 1.5 cells across (measured fastest of 0.5-1.5)
        self.checks = 0  # is_valid calls so far (for benchmarks)
        self._components = None
        self._tests = [(self._make_hits(L), r.center_x_m, r.half_length_m, r.half_width_m)
                       for L in self._active for r in L.rects]
        # One lookup for the whole chair first: the disc round every part against both layers' obstacles.
        rects = [r for L in self._active for r in L.rects] or [Rect("none", 0.0, 0.0, 0.0)]
        xa, xb = min(r.x0_m for r in rects), max(r.x1_m for r in rects)
        self._disc_x = 0.5 * (xa + xb)
        radius = max(math.hypot(max(abs(r.x0_m - self._disc_x), abs(r.x1_m - self._disc_x)), r.half_width_m) for r in rects)
        union = np.minimum.reduce([L.edt_array for L in self._active]) if self._active else np.full((grid.rows, grid.cols), np.inf)
        self._all_free = self._make_disc_test(union.ravel().tolist(), radius)

    # ------------------------------------------------------------------ the fast exact test
    def is_valid(self, x: float, y: float, yaw: float) -> bool:
        self.checks += 1
        b = self.bounds
        if not (b[0] <= x <= b[2] and b[1] <= y <= b[3]):
            return False
        c, s = math.cos(yaw), math.sin(yaw)
        if self._all_free(x + c * self._disc_x, y + s * self._disc_x):
            return True
        for hits, xc, hl, hw in self._tests:
            if hits(x + c * xc, y + s * xc, c, s, hl, hw):
                return False
        return True

    def _make_disc_test(self, edt, radius):
        x0, y0, cols, res, inv, need = self._x0, self._y0, self._cols, self.resolution_m, self._inv, radius + self._hd + _EPS
        hypot = math.hypot

        def free(qx, qy):
            fx, fy = (qx - x0) * inv, (qy - y0) * inv
            j, i = int(fx), int(fy)
            return edt[i * cols + j] - hypot(fx - j - 0.5, fy - i - 0.5) * res > need

        return free

    def _make_hits(self, L: _Layer):
        """The tile test of the module docstring for one layer, as a closure over plain locals (speed)."""
        occ, edt = L.occ, L.edt
        x0, y0, cols = self._x0, self._y0, self._cols
        res, inv, h, hd, leaf = self.resolution_m, self._inv, self._h, self._hd, self._leaf
        hypot, ceil, floor, sqrt = math.hypot, math.ceil, math.floor, math.sqrt

        def leaf_hits(qx, qy, c, s, hl, hw):
            ac, as_ = abs(c), abs(s)
            ex, ey = ac * hl + as_ * hw + h, as_ * hl + ac * hw + h
            r = h * (ac + as_) + 1e-12
            j0, j1 = ceil((qx - ex - x0) * inv - 0.5), floor((qx + ex - x0) * inv - 0.5)
            for i in range(ceil((qy - ey - y0) * inv - 0.5), floor((qy + ey - y0) * inv - 0.5) + 1):
                dy = y0 + (i + 0.5) * res - qy
                base = i * cols
                for j in range(j0, j1 + 1):
                    if occ[base + j]:
                        dx = x0 + (j + 0.5) * res - qx
                        if abs(dx * c + dy * s) <= hl + r and abs(dy * c - dx * s) <= hw + r:
                            return True
            return False

        def hits(qx, qy, c, s, hl, hw):
            fx, fy = (qx - x0) * inv, (qy - y0) * inv
            j, i = int(fx), int(fy)
            k = i * cols + j
            if occ[k]:
                return True
            dq = hypot(fx - j - 0.5, fy - i - 0.5) * res
            e = edt[k]
            free_r = e - dq - hd - _EPS       # no occupied square touches the disc of this radius round q
            if free_r > hypot(hl, hw):
                return False
            if e + dq - h + _EPS <= (hl if hl < hw else hw):
                return True
            if hl <= leaf and hw <= leaf:
                return leaf_hits(qx, qy, c, s, hl, hw)
            if hl >= hw:                      # carve the free middle out, test the two ends
                a = sqrt(free_r * free_r - hw * hw) if free_r > hw else 0.0
                hl = 0.5 * (hl - a)
                dx, dy = c * (a + hl), s * (a + hl)
            else:
                a = sqrt(free_r * free_r - hl * hl) if free_r > hl else 0.0
                hw = 0.5 * (hw - a)
                dx, dy = -s * (a + hw), c * (a + hw)
            return hits(qx + dx, qy + dy, c, s, hl, hw) or hits(qx - dx, qy - dy, c, s, hl, hw)

        return hits

    def is_valid_pose(self, p: Pose2D) -> bool:
        return self.is_valid(p.x_m, p.y_m, p.yaw_rad)

    def first_invalid(self, poses) -> int:
        """Index of the first invalid pose in (N,3), or -1 when all are valid."""
        ok = self.is_valid
        for k, (x, y, yaw) in enumerate(np.asarray(poses, dtype=float).tolist()):
            if not ok(x, y, yaw):
                return k
        return -1

    def first_invalid_motion(self, poses) -> int:
        """Like `first_invalid`, but also checks poses interpolated (linearly in x, y, yaw) between consecutive
        ones wherever some footprint point could move more than one cell between them, so no occupied
        cell can lie unseen between two checked footprints. Returns the index of the pose that starts the
        first bad stretch (or the bad pose), -1 when all is free."""
        P = np.asarray(poses, dtype=float)
        if len(P) == 0:
            return -1
        ok, res, reach = self.is_valid, self.resolution_m, self.reach_m
        L = P.tolist()
        if not ok(*L[0]):
            return 0
        for k in range(1, len(L)):
            x0, y0, a0 = L[k - 1]
            x1, y1, a1 = L[k]
            da = math.remainder(a1 - a0, 2 * math.pi)
            n = math.ceil((math.hypot(x1 - x0, y1 - y0) + reach * abs(da)) / res)
            for m in range(1, n):
                f = m / n
                if not ok(x0 + f * (x1 - x0), y0 + f * (y1 - y0), a0 + f * da):
                    return k - 1
            if not ok(x1, y1, a1):
                return k
        return -1

    def in_bounds(self, x: float, y: float) -> bool:
        b = self.bounds
        return b[0] <= x <= b[2] and b[1] <= y <= b[3]

    # ------------------------------------------------------------------ explanations and distances
    def contacts(self, x: float, y: float, yaw: float, max_contacts: int = 8) -> list[Contact]:
        """The occupied cells each body part touches (named parts, not the merged outline), nearest first."""
        out: list[Contact] = []
        g = self.grid
        for L in self._active:
            for r in L.all_parts:
                ii, jj = touching_cells(L.occ_array, g.origin_x_m, g.origin_y_m, self.resolution_m, r, x, y, yaw)
                seen = set()
                for i, j in zip(ii.tolist(), jj.tolist()):
                    lab = g.label_at(L.name, i, j)
                    if (lab or (i, j)) in seen:
                        continue
                    seen.add(lab or (i, j))
                    cx, cy = g.cell_center(i, j)
                    out.append(Contact(r.name, L.name, cx, cy, lab))
                    if not lab:
                        break   # one unlabelled cell per part is enough to say where
        out.sort(key=lambda ct: math.hypot(ct.x_m - x, ct.y_m - y))
        return out[:max_contacts]

    def without_footprint_at(self, pose: Pose2D) -> "StateValidity":
        """A validity on this map with every occupied cell the chair's parts touch at `pose` emptied (per
        layer). For a chair that physically stands at `pose` without a contact those cells hold nothing
        solid (depth noise, or a surface that only grazes a cell's corner), so leaving the pose may pass
        through them; every other cell still counts."""
        g = self.grid
        cells = {"low": ([], []), "high": ([], [])}
        for L in self._active:
            for r in L.all_parts:
                ii, jj = touching_cells(L.occ_array, g.origin_x_m, g.origin_y_m, self.resolution_m, r,
                                        pose.x_m, pose.y_m, pose.yaw_rad)
                cells[L.name][0].extend(ii.tolist())
                cells[L.name][1].extend(jj.tolist())
        as_idx = lambda c: (np.array(c[0], int), np.array(c[1], int))  # noqa: E731
        return StateValidity(g.cleared(as_idx(cells["low"]), as_idx(cells["high"])), self.chair)

    def clearance_m(self, x: float, y: float, yaw: float, cap_m: float = 1.0) -> float:
        """Distance from the footprint (each layer's parts) to the nearest occupied cell square of that layer,
        0 when touching, at most `cap_m` (cells farther away are not examined)."""
        if not self.in_bounds(x, y):
            return 0.0
        if not self.is_valid(x, y, yaw):
            return 0.0
        g, best = self.grid, cap_m
        for L in self._active:
            for r in L.rects:
                ii, jj = touching_cells(L.occ_array, g.origin_x_m, g.origin_y_m, self.resolution_m, r, x, y, yaw, margin_m=cap_m)
                if len(ii) == 0:
                    continue
                cx = g.origin_x_m + (jj + 0.5) * self.resolution_m
                cy = g.origin_y_m + (ii + 0.5) * self.resolution_m
                best = min(best, float(rect_cell_distances(cx, cy, self.resolution_m, r, x, y, yaw).min()))
        return best

    # ------------------------------------------------------------------ connectivity (for NoPathFound)
    def surely_disconnected(self, a: Pose2D, b: Pose2D) -> bool:
        """True only when no motion at all can take the chair from a to b: the disc inscribed in the largest
        LOW part (which every pose carries along) cannot get from one to the other. The region tested is a
        superset of where that disc fits, so False proves nothing."""
        low = next((L for L in self._layers if L.name == "low"), None)
        if low is None or not low.any:
            return False
        big = max(low.rects, key=lambda r: min(r.half_length_m, r.half_width_m))
        radius = min(big.half_length_m, big.half_width_m)
        if self._components is None:
            free = (low.edt_array > radius - self._hd - _EPS).astype(np.uint8)
            self._components = cv2.connectedComponents(free, connectivity=8)[1]
        lab = []
        for p in (a, b):
            qx = p.x_m + math.cos(p.yaw_rad) * big.center_x_m
            qy = p.y_m + math.sin(p.yaw_rad) * big.center_x_m
            i, j = int((qy - self._y0) * self._inv), int((qx - self._x0) * self._inv)
            if not (0 <= i < self.grid.rows and 0 <= j < self.grid.cols):
                return False
            lab.append(int(self._components[i, j]))
        return lab[0] == 0 or lab[1] == 0 or lab[0] != lab[1]
