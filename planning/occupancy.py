"""2.5-D obstacle grid with two height layers, built from world-frame point clouds or from polygons.

LOW holds what can hit the chair anywhere: points from `floor_clearance_m` up to `knee_height_m`
(table legs, chair seats, walls, pedestals, panels). HIGH holds what the footrest and knees may pass
under but the seat back, the torso and the user may not: points from `knee_height_m` up to
`head_height_m` (table tops, things on them). Points outside both bands are ignored.

Cells are `resolution_m` squares; row i spans y in [y0 + i*res, y0 + (i+1)*res), column j likewise in x.
A cell is occupied in a layer once it has gathered `min_points_per_cell` points (summed over frames).

Merging frames: `with_points` adds a frame's points to the counts, so a static world fills in as the
chair moves and sees more of it. There is no ray clearing: a cell once occupied stays occupied, and
space never seen counts as free (the planner replans when new frames show something in the way).
`decayed(f)` scales every count by f, so evidence from old frames fades if a caller wants that.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from common.errors import InputError
from planning.config import GridConfig

LAYERS = ("low", "high")


@dataclass(frozen=True, eq=False)
class ObstaclePolygon:
    """A convex prism: a polygon seen from above (N,2, either winding) standing from z_min_m to z_max_m."""

    polygon: np.ndarray
    z_min_m: float
    z_max_m: float
    label: str = ""

    def __post_init__(self):
        p = np.asarray(self.polygon, dtype=float)
        where = f"obstacle {self.label!r}" if self.label else "obstacle polygon"
        if p.ndim != 2 or p.shape[1] != 2 or len(p) < 3:
            raise InputError(f"{where}: polygon must be an (N,2) array with N >= 3 corners, got shape {p.shape}")
        if not np.all(np.isfinite(p)):
            raise InputError(f"{where}: polygon has a NaN or infinite coordinate")
        if not (math.isfinite(self.z_min_m) and math.isfinite(self.z_max_m)) or self.z_max_m <= self.z_min_m:
            raise InputError(f"{where}: z_max_m ({self.z_max_m}) must be finite and above z_min_m ({self.z_min_m})")
        e = np.roll(p, -1, axis=0) - p
        cross = e[:, 0] * np.roll(e[:, 1], -1) - e[:, 1] * np.roll(e[:, 0], -1)
        scale = float(np.abs(e).max()) ** 2
        if abs(cross.sum()) <= 1e-12 * max(scale, 1e-12):
            raise InputError(f"{where}: polygon has no area")
        if not (np.all(cross >= -1e-9 * scale) or np.all(cross <= 1e-9 * scale)):
            raise InputError(f"{where}: polygon must be convex (split a concave outline into convex pieces)")
        p.setflags(write=False)
        object.__setattr__(self, "polygon", p)


def bounds_around(xy, margin_m: float) -> tuple[float, float, float, float]:
    """(x_min, y_min, x_max, y_max) of the points (N,2) grown by `margin_m` on every side."""
    a = np.asarray(xy, dtype=float).reshape(-1, 2)
    if len(a) == 0 or not np.all(np.isfinite(a)):
        raise InputError("bounds_around: need at least one finite (x, y) point")
    lo, hi = a.min(0) - margin_m, a.max(0) + margin_m
    return (float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1]))


def cells_overlapping_polygon(poly: np.ndarray, x0: float, y0: float, res: float, rows: int, cols: int,
                              tol: float = 1e-9) -> tuple[np.ndarray, np.ndarray]:
    """(rows, cols) indices of the cells whose square shares area with the convex polygon.

    Separating-axis test against every cell in the polygon's bounding box: the axes are x, y and the
    polygon's edge normals, which is exact for a convex polygon and a square. Faces that only touch
    (within `tol`) do not count, so a box aligned with the grid lines fills exactly the cells it covers.
    """
    h = res / 2.0
    lo, hi = poly.min(0), poly.max(0)
    j0 = max(0, int(math.floor((lo[0] - x0) / res)))
    j1 = min(cols - 1, int(math.floor((hi[0] - x0) / res)))
    i0 = max(0, int(math.floor((lo[1] - y0) / res)))
    i1 = min(rows - 1, int(math.floor((hi[1] - y0) / res)))
    if j1 < j0 or i1 < i0:
        return np.zeros(0, int), np.zeros(0, int)
    jj, ii = np.meshgrid(np.arange(j0, j1 + 1), np.arange(i0, i1 + 1))
    cx = x0 + (jj.ravel() + 0.5) * res
    cy = y0 + (ii.ravel() + 0.5) * res
    keep = (cx + h > lo[0] + tol) & (cx - h < hi[0] - tol) & (cy + h > lo[1] + tol) & (cy - h < hi[1] - tol)
    e = np.roll(poly, -1, axis=0) - poly
    for k in range(len(poly)):
        n = np.array([-e[k, 1], e[k, 0]])
        norm = math.hypot(*n)
        if norm == 0:
            continue
        n /= norm
        proj = poly @ n
        c = cx * n[0] + cy * n[1]
        r = h * (abs(n[0]) + abs(n[1]))
        keep &= (c + r > proj.min() + tol) & (c - r < proj.max() - tol)
    return ii.ravel()[keep], jj.ravel()[keep]


@dataclass(frozen=True, eq=False)
class OccupancyGrid:
    origin_x_m: float
    origin_y_m: float
    resolution_m: float
    low_counts: np.ndarray       # (rows, cols) float32: points (or polygon evidence) per cell
    high_counts: np.ndarray
    low_labels: np.ndarray       # (rows, cols) int32 index into `labels`, -1 when unknown
    high_labels: np.ndarray
    labels: tuple[str, ...]
    config: GridConfig
    points_used: int = 0         # points that fell into a layer and inside the grid, over all frames
    points_outside: int = 0      # points in a layer's band but outside the grid

    def __post_init__(self):
        for name in ("low_counts", "high_counts", "low_labels", "high_labels"):
            getattr(self, name).setflags(write=False)

    # ------------------------------------------------------------------ construction
    @classmethod
    def empty(cls, bounds, cfg: GridConfig | None = None) -> "OccupancyGrid":
        """A grid with nothing in it covering bounds = (x_min, y_min, x_max, y_max)."""
        cfg = cfg or GridConfig()
        try:
            x_min, y_min, x_max, y_max = (float(v) for v in bounds)
        except (TypeError, ValueError):
            raise InputError(f"grid bounds must be four numbers (x_min, y_min, x_max, y_max), got {bounds!r}") from None
        if not all(math.isfinite(v) for v in (x_min, y_min, x_max, y_max)) or x_max <= x_min or y_max <= y_min:
            raise InputError(f"grid bounds must be finite with x_max > x_min and y_max > y_min, got {bounds!r}")
        res = cfg.resolution_m
        cols, rows = int(math.ceil((x_max - x_min) / res - 1e-9)), int(math.ceil((y_max - y_min) / res - 1e-9))
        if rows * cols > cfg.max_cells:
            raise InputError(f"a {x_max - x_min:.1f} x {y_max - y_min:.1f} m grid at {res} m has {rows * cols} cells, "
                             f"more than grid.max_cells = {cfg.max_cells}; use smaller bounds or a coarser resolution")
        z = np.zeros((rows, cols), np.float32)
        lab = np.full((rows, cols), -1, np.int32)
        return cls(x_min, y_min, res, z, z.copy(), lab, lab.copy(), (), cfg)

    @classmethod
    def from_points(cls, points, bounds, cfg: GridConfig | None = None) -> "OccupancyGrid":
        return cls.empty(bounds, cfg).with_points(points)

    @classmethod
    def from_polygons(cls, obstacles, bounds, cfg: GridConfig | None = None) -> "OccupancyGrid":
        return cls.empty(bounds, cfg).with_polygons(obstacles)

    def _replace(self, **kw) -> "OccupancyGrid":
        d = {k: getattr(self, k) for k in ("origin_x_m", "origin_y_m", "resolution_m", "low_counts", "high_counts",
                                           "low_labels", "high_labels", "labels", "config", "points_used",
                                           "points_outside")}
        d.update(kw)
        return OccupancyGrid(**d)

    def with_points(self, points) -> "OccupancyGrid":
        """This grid plus one frame of world-frame points (N,3), z up, floor at z = 0."""
        P = np.asarray(points, dtype=float)
        if P.ndim != 2 or P.shape[1] != 3:
            raise InputError(f"point cloud must be an (N,3) array of x, y, z in metres, got shape {P.shape}")
        if not np.all(np.isfinite(P)):
            bad = int((~np.isfinite(P).all(1)).sum())
            raise InputError(f"point cloud has {bad} points with NaN or infinite coordinates; drop them first")
        cfg, res = self.config, self.resolution_m
        z = P[:, 2]
        j = np.floor((P[:, 0] - self.origin_x_m) / res).astype(np.int64)
        i = np.floor((P[:, 1] - self.origin_y_m) / res).astype(np.int64)
        inside = (i >= 0) & (i < self.rows) & (j >= 0) & (j < self.cols)
        used, outside = self.points_used, self.points_outside
        out = {}
        for name, lo, hi in (("low", cfg.floor_clearance_m, cfg.knee_height_m), ("high", cfg.knee_height_m, cfg.head_height_m)):
            band = (z >= lo) & (z < hi)
            sel = band & inside
            used += int(sel.sum())
            outside += int((band & ~inside).sum())
            add = np.bincount(i[sel] * self.cols + j[sel], minlength=self.rows * self.cols).reshape(self.rows, self.cols)
            out[f"{name}_counts"] = getattr(self, f"{name}_counts") + add.astype(np.float32)
        return self._replace(**out, points_used=used, points_outside=outside)

    def with_polygons(self, obstacles) -> "OccupancyGrid":
        """This grid plus exact obstacles: every cell sharing area with a polygon is occupied in each layer
        whose height band the prism's z range overlaps."""
        cfg = self.config
        low, high = self.low_counts.copy(), self.high_counts.copy()
        low_lab, high_lab = self.low_labels.copy(), self.high_labels.copy()
        labels = list(self.labels)
        full = np.float32(cfg.min_points_per_cell)
        for ob in obstacles:
            if not isinstance(ob, ObstaclePolygon):
                raise InputError(f"with_polygons expects ObstaclePolygon items, got {type(ob).__name__}")
            in_low = ob.z_min_m < cfg.knee_height_m and ob.z_max_m > cfg.floor_clearance_m
            in_high = ob.z_min_m < cfg.head_height_m and ob.z_max_m > cfg.knee_height_m
            if not (in_low or in_high):
                continue
            ii, jj = cells_overlapping_polygon(ob.polygon, self.origin_x_m, self.origin_y_m, self.resolution_m,
                                               self.rows, self.cols)
            if ob.label not in labels:
                labels.append(ob.label)
            li = labels.index(ob.label)
            if in_low:
                low[ii, jj] = np.maximum(low[ii, jj], full)
                low_lab[ii, jj] = li
            if in_high:
                high[ii, jj] = np.maximum(high[ii, jj], full)
                high_lab[ii, jj] = li
        return self._replace(low_counts=low, high_counts=high, low_labels=low_lab, high_labels=high_lab,
                             labels=tuple(labels))

    def cleared(self, low_cells, high_cells) -> "OccupancyGrid":
        """This grid with the given cells ((rows, cols) index arrays per layer) emptied, e.g. the cells under
        the chair's own footprint where it stands without touching anything (planning.validity)."""
        low, high = self.low_counts.copy(), self.high_counts.copy()
        low[low_cells[0], low_cells[1]] = 0.0
        high[high_cells[0], high_cells[1]] = 0.0
        return self._replace(low_counts=low, high_counts=high)

    def decayed(self, factor: float) -> "OccupancyGrid":
        """Every count scaled by `factor` in (0, 1]: old evidence fades unless new frames confirm it."""
        if not (0.0 < factor <= 1.0):
            raise InputError(f"decay factor must be in (0, 1], got {factor!r}")
        return self._replace(low_counts=self.low_counts * np.float32(factor),
                             high_counts=self.high_counts * np.float32(factor))

    # ------------------------------------------------------------------ queries
    @property
    def rows(self) -> int:
        return self.low_counts.shape[0]

    @property
    def cols(self) -> int:
        return self.low_counts.shape[1]

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        return (self.origin_x_m, self.origin_y_m, self.origin_x_m + self.cols * self.resolution_m,
                self.origin_y_m + self.rows * self.resolution_m)

    @cached_property
    def occupied_low(self) -> np.ndarray:
        a = self.low_counts >= self.config.min_points_per_cell - 1e-6
        a.setflags(write=False)
        return a

    @cached_property
    def occupied_high(self) -> np.ndarray:
        a = self.high_counts >= self.config.min_points_per_cell - 1e-6
        a.setflags(write=False)
        return a

    def occupied(self, layer: str) -> np.ndarray:
        if layer not in LAYERS:
            raise ValueError(f"layer must be one of {LAYERS}, got {layer!r}")
        return self.occupied_low if layer == "low" else self.occupied_high

    def band(self, layer: str) -> tuple[float, float]:
        """The (z_from, z_to) heights a layer holds."""
        c = self.config
        return (c.floor_clearance_m, c.knee_height_m) if layer == "low" else (c.knee_height_m, c.head_height_m)

    def cell_center(self, i: int, j: int) -> tuple[float, float]:
        return (self.origin_x_m + (j + 0.5) * self.resolution_m, self.origin_y_m + (i + 0.5) * self.resolution_m)

    def label_at(self, layer: str, i: int, j: int) -> str:
        k = int((self.low_labels if layer == "low" else self.high_labels)[i, j])
        return self.labels[k] if k >= 0 else ""
