"""The way round the furniture, as a user who sees the room takes it.

A steering user (assist/users/scripted.py) aims along a docking location's final approach. Furniture may
stand between the chair and that approach: the other table, a chair, the target table itself
when the location is on its far side. A user who can see the room drives round it rather than
into it, and pushing into a passage the chair cannot take is no evidence of where they want to
go. `RouteMap` is the room as such a user sees it: the footprints of everything standing on the
floor, grown by half the ADA's minimum clear width of an accessible route (36 in, 2010 ADA
Standards 403.5.1), so the centre of the chair may go wherever a wheelchair user would drive.
`route_aim` follows the shortest way through that space (8-connected Dijkstra on a grid) to a
goal point, and aims at the farthest point of it in line of sight.

The map is exact (the user sees the room), drawn in the frame the user is given poses in.
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass, field

import cv2
import numpy as np

from common.geometry import Pose2D

# 36 in (0.914 m): the least clear width of an accessible route (2010 ADA Standards 403.5.1).
ADA_ROUTE_WIDTH_M = 0.914
# Cells within the chair's own half width of furniture are closed; between that and the route's
# half width they are open at this many times their length, so a chair that starts or is pushed
# close to something finds its way out, but no route is planned through a passage narrower than
# the ADA's width.
TIGHT_COST = 100.0
# A field is reused for a goal this close to the one it was made for (the design's matching gate
# for a re-perceived location is 0.30 m).
GOAL_REUSE_M = 0.25
_STEPS = [(di, dj, math.hypot(di, dj)) for di in (-1, 0, 1) for dj in (-1, 0, 1) if di or dj]


@dataclass(frozen=True, eq=False)
class RouteMap:
    """Free space of a room on a grid: `cost[i, j]` per metre through cell (row i = y, column j = x),
    inf where the chair cannot be; `clear_m[i, j]`: the distance from the cell to the furniture."""

    origin_xy: tuple[float, float]
    resolution_m: float
    cost: np.ndarray
    clear_m: np.ndarray
    route_width_m: float = ADA_ROUTE_WIDTH_M
    _fields: dict = field(default_factory=dict, repr=False)

    @staticmethod
    def of_footprints(footprints, chair_half_width_m: float, bounds_xy, resolution_m: float = 0.05,
                      route_width_m: float = ADA_ROUTE_WIDTH_M) -> "RouteMap":
        """The map of polygons `footprints` ((N, 2) arrays) inside `bounds_xy` (x0, y0, x1, y1)."""
        x0, y0, x1, y1 = (float(v) for v in bounds_xy)
        w, h = int(math.ceil((x1 - x0) / resolution_m)) + 1, int(math.ceil((y1 - y0) / resolution_m)) + 1
        occupied = np.zeros((h, w), np.uint8)
        for fp in footprints:
            px = np.round((np.asarray(fp, float) - (x0, y0)) / resolution_m).astype(np.int32)
            cv2.fillPoly(occupied, [px.reshape(-1, 1, 2)], 1)
        # Distance (m) from each free cell to the nearest occupied one.
        clear = cv2.distanceTransform((1 - occupied).astype(np.uint8), cv2.DIST_L2, 5) * resolution_m
        cost = np.where(clear > 0.5 * route_width_m, 1.0, TIGHT_COST)
        cost = np.where(clear > chair_half_width_m, cost, np.inf)
        return RouteMap((x0, y0), resolution_m, cost, clear, route_width_m)

    def cell(self, xy) -> tuple[int, int]:
        j = int(round((float(xy[0]) - self.origin_xy[0]) / self.resolution_m))
        i = int(round((float(xy[1]) - self.origin_xy[1]) / self.resolution_m))
        h, w = self.cost.shape
        return min(max(i, 0), h - 1), min(max(j, 0), w - 1)

    def cells(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """`cell` of each row of `xy` (N, 2), as index arrays (rows, columns)."""
        h, w = self.cost.shape
        j = np.clip(np.round((xy[:, 0] - self.origin_xy[0]) / self.resolution_m).astype(int), 0, w - 1)
        i = np.clip(np.round((xy[:, 1] - self.origin_xy[1]) / self.resolution_m).astype(int), 0, h - 1)
        return i, j

    def point(self, cell) -> np.ndarray:
        return np.array([self.origin_xy[0] + cell[1] * self.resolution_m, self.origin_xy[1] + cell[0] * self.resolution_m])

    def field_to(self, goal_xy) -> tuple[np.ndarray, np.ndarray]:
        """(distance to `goal_xy` through the map (m, cost-weighted), next cell index toward it)
        for every cell. A goal inside furniture is moved to the nearest open cell. The last field
        serves for any goal within `GOAL_REUSE_M` of its own: perception moves a location by a few
        centimetres between frames, and the way round the furniture stays the same."""
        for (gx, gy), f in self._fields.items():
            if math.hypot(float(goal_xy[0]) - gx, float(goal_xy[1]) - gy) <= GOAL_REUSE_M:
                return f
        g = self.open_near(self.cell(goal_xy))
        h, w = self.cost.shape
        dist = np.full((h, w), np.inf)
        nxt = np.full((h, w), -1, dtype=np.int64)
        dist[g] = 0.0
        heap = [(0.0, g[0], g[1])]
        cost = self.cost
        while heap:
            d, i, j = heapq.heappop(heap)
            if d > dist[i, j]:
                continue
            for di, dj, step in _STEPS:
                a, b = i + di, j + dj
                if 0 <= a < h and 0 <= b < w and cost[a, b] < np.inf:
                    nd = d + step * self.resolution_m * 0.5 * (cost[a, b] + cost[i, j])
                    if nd < dist[a, b]:
                        dist[a, b], nxt[a, b] = nd, i * w + j
                        heapq.heappush(heap, (nd, a, b))
        self._fields.clear()                      # one goal at a time: a user wants one place
        self._fields[(float(goal_xy[0]), float(goal_xy[1]))] = (dist, nxt)
        return dist, nxt

    def open_near(self, c) -> tuple[int, int]:
        """Cell `c`, or the nearest cell the chair can be in when it cannot be in `c`."""
        if self.cost[c] < np.inf:
            return c
        ii, jj = np.nonzero(np.isfinite(self.cost))
        if ii.size == 0:
            return c
        k = int(np.argmin((ii - c[0]) ** 2 + (jj - c[1]) ** 2))
        return int(ii[k]), int(jj[k])

    def clear_line(self, a, b) -> bool:
        """Can the chair go straight from a to b: does the segment keep half the route width from
        the furniture, or, where an end is closer than that (a chair already close to something
        or docked under a top, a goal beside a chair), never come closer than the nearer end?"""
        a, b = np.asarray(a, float), np.asarray(b, float)
        n = max(2, int(math.ceil(float(np.hypot(*(b - a))) / (0.5 * self.resolution_m))) + 1)
        c = self.clear_m[self.cells(a + np.linspace(0.0, 1.0, n)[:, None] * (b - a))]
        need = max(min(0.5 * self.route_width_m, c[0], c[-1]) - 0.5 * self.resolution_m, 0.5 * self.resolution_m)
        return bool(np.all(c >= need))


def route_aim(room: RouteMap, pose: Pose2D, goal_xy, lookahead_m: float) -> tuple[float, np.ndarray] | None:
    """(distance to go through the room, point to aim at) from `pose` toward `goal_xy`: the
    farthest point of the shortest route within `lookahead_m` that the chair sees in a straight
    line. None when the room holds no route."""
    dist, nxt = room.field_to(goal_xy)
    c = room.open_near(room.cell(pose.xy))
    d0 = float(dist[c])
    if not math.isfinite(d0):
        return None
    w = room.cost.shape[1]
    aim, here, travelled = None, c, 0.0
    while nxt[here] >= 0 and travelled < lookahead_m:
        step = divmod(int(nxt[here]), w)
        travelled += room.resolution_m * math.hypot(step[0] - here[0], step[1] - here[1])
        here = step
        p = room.point(here)
        if room.clear_line(pose.xy, p):
            aim = p
    # Nothing of it in a clear line (the chair squeezed against something): the point ahead on it.
    return d0, aim if aim is not None else room.point(here)


def room_of(solids, chair_half_width_m: float, to_frame: Pose2D, around_xy, below_m: float,
            margin_m: float = 2.5) -> RouteMap:
    """The route map of a scene's `solids` (anything with `footprint()` and `z_min`), moved by
    `to_frame` (world -> the user's frame), covering them and `around_xy` (the chair's start)
    with `margin_m` to spare. Solids whose bottom is above `below_m` (the top of the chair and its
    seated user) are passed under."""
    fps = []
    for sd in solids:
        if sd.z_min < below_m:
            fps.append(np.array([to_frame.compose(Pose2D(float(x), float(y), 0.0)).xy for x, y in sd.footprint()]))
    pts = np.vstack(fps + [np.asarray(around_xy, float).reshape(1, 2)])
    lo, hi = pts.min(axis=0) - margin_m, pts.max(axis=0) + margin_m
    return RouteMap.of_footprints(fps, chair_half_width_m, (lo[0], lo[1], hi[0], hi[1]))
