"""The chair's footprint per obstacle layer, and exact rectangle-to-cell geometry.

A body part (common.robot.BodyPart: a box in the base frame, x forward, y left) collides with a
layer when its z range overlaps the layer's height band: every part reaches into LOW, while only
the parts that rise above the knee height (backrest, torso) reach into HIGH, so the footrest,
shins, knees and seat pass under table tops.

A cell "touches" a rectangle when the closed cell square and the closed rectangle share a point;
that is the conservative rule the validity check implements exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from common.robot import BodyPart, WheelchairConfig


@dataclass(frozen=True)
class Rect:
    """An axis-aligned box in the base frame: x from x0 to x1, y from -half_width to +half_width."""

    name: str
    x0_m: float
    x1_m: float
    half_width_m: float

    @property
    def center_x_m(self) -> float:
        return 0.5 * (self.x0_m + self.x1_m)

    @property
    def half_length_m(self) -> float:
        return 0.5 * (self.x1_m - self.x0_m)

    def contains(self, x: float, y: float) -> bool:
        return self.x0_m <= x <= self.x1_m and -self.half_width_m <= y <= self.half_width_m

    def corners_world(self, x: float, y: float, yaw: float) -> np.ndarray:
        c, s = math.cos(yaw), math.sin(yaw)
        loc = np.array([[self.x1_m, self.half_width_m], [self.x0_m, self.half_width_m],
                        [self.x0_m, -self.half_width_m], [self.x1_m, -self.half_width_m]])
        return np.stack([x + c * loc[:, 0] - s * loc[:, 1], y + s * loc[:, 0] + c * loc[:, 1]], 1)


def part_rect(p: BodyPart) -> Rect:
    return Rect(p.name, p.x0_m, p.x1_m, p.half_width_m)


def parts_in_band(chair: WheelchairConfig, z_from_m: float, z_to_m: float) -> tuple[BodyPart, ...]:
    """Parts whose z range overlaps the open band (z_from, z_to)."""
    return tuple(p for p in chair.parts if p.z0_m < z_to_m and p.z1_m > z_from_m)


def _covered(r: Rect, others: list[Rect]) -> bool:
    """Is `r` inside the union of `others`? Exact: test one point inside every elementary cell of the
    arrangement of all rectangle sides within `r`."""
    xs = sorted({r.x0_m, r.x1_m} | {v for o in others for v in (o.x0_m, o.x1_m) if r.x0_m < v < r.x1_m})
    w = r.half_width_m
    ys = sorted({-w, w} | {v for o in others for v in (-o.half_width_m, o.half_width_m) if -w < v < w})
    for xa, xb in zip(xs, xs[1:]):
        for ya, yb in zip(ys, ys[1:]):
            mx, my = 0.5 * (xa + xb), 0.5 * (ya + yb)
            if not any(o.contains(mx, my) for o in others):
                return False
    return True


def union_cover(rects) -> tuple[Rect, ...]:
    """The same union with every rectangle that lies inside the others dropped (largest kept first)."""
    keep = sorted(rects, key=lambda r: -(r.x1_m - r.x0_m) * r.half_width_m)
    for r in sorted(keep, key=lambda r: (r.x1_m - r.x0_m) * r.half_width_m):
        others = [o for o in keep if o is not r]
        if others and _covered(r, others):
            keep = others
    return tuple(keep)


def max_reach_m(rects) -> float:
    """Farthest footprint point from the base origin."""
    return max(math.hypot(max(abs(r.x0_m), abs(r.x1_m)), r.half_width_m) for r in rects)


def touching_cells(occ: np.ndarray, x0: float, y0: float, res: float, rect: Rect,
                   x: float, y: float, yaw: float, margin_m: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """(rows, cols) of occupied cells whose closed square touches the part at pose (x, y, yaw), grown by
    `margin_m` on every side. Separating axes: the rectangle's two and the grid's two (exact for two boxes)."""
    c, s = math.cos(yaw), math.sin(yaw)
    hl, hw = rect.half_length_m + margin_m, rect.half_width_m + margin_m
    qx, qy = x + c * rect.center_x_m, y + s * rect.center_x_m
    h = res / 2.0
    ex, ey = abs(c) * hl + abs(s) * hw, abs(s) * hl + abs(c) * hw
    # one cell more each way: squares that only touch the box's bounding box count too
    j0, j1 = max(0, int(math.floor((qx - ex - x0) / res)) - 1), min(occ.shape[1] - 1, int(math.floor((qx + ex - x0) / res)) + 1)
    i0, i1 = max(0, int(math.floor((qy - ey - y0) / res)) - 1), min(occ.shape[0] - 1, int(math.floor((qy + ey - y0) / res)) + 1)
    if j1 < j0 or i1 < i0:
        return np.zeros(0, int), np.zeros(0, int)
    ii, jj = np.nonzero(occ[i0:i1 + 1, j0:j1 + 1])
    ii, jj = ii + i0, jj + j0
    dx = x0 + (jj + 0.5) * res - qx
    dy = y0 + (ii + 0.5) * res - qy
    r = h * (abs(c) + abs(s)) + 1e-9
    hit = (np.abs(dx) <= ex + h + 1e-9) & (np.abs(dy) <= ey + h + 1e-9) \
        & (np.abs(dx * c + dy * s) <= hl + r) & (np.abs(-dx * s + dy * c) <= hw + r)
    return ii[hit], jj[hit]


def rect_cell_distances(cx: np.ndarray, cy: np.ndarray, res: float, rect: Rect, x: float, y: float, yaw: float) -> np.ndarray:
    """Exact distance from the part at pose (x, y, yaw) to each cell square centred at (cx, cy) that it does
    not touch. For two disjoint convex polygons the gap is reached at a corner of one of them, so the
    minimum over the cells' corners against the rectangle and the rectangle's corners against the cells."""
    c, s = math.cos(yaw), math.sin(yaw)
    h = res / 2.0
    hl, hw, xc = rect.half_length_m, rect.half_width_m, rect.center_x_m
    qx, qy = x + c * xc, y + s * xc
    best = np.full(len(cx), np.inf)
    for ox, oy in ((-h, -h), (-h, h), (h, -h), (h, h)):
        dx, dy = cx + ox - qx, cy + oy - qy
        u, v = dx * c + dy * s, -dx * s + dy * c
        best = np.minimum(best, np.hypot(np.maximum(np.abs(u) - hl, 0.0), np.maximum(np.abs(v) - hw, 0.0)))
    for px, py in rect.corners_world(x, y, yaw):
        best = np.minimum(best, np.hypot(np.maximum(np.abs(px - cx) - h, 0.0), np.maximum(np.abs(py - cy) - h, 0.0)))
    return best
