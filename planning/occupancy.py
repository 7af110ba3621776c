"""2.5-D obstacle grid with two height layers that knows free, occupied and unknown, built from
world-frame point clouds and rays, or from polygons.

LOW holds what can hit the chair anywhere: points from `floor_clearance_m` up to `knee_height_m`
(table legs, chair seats, walls, pedestals, panels). HIGH holds what the footrest and knees may pass
under but the seat back, the torso and the user may not: points from `knee_height_m` up to
`head_height_m` (table tops, things on them). Points outside both bands are ignored.

Cells are `resolution_m` squares; row i spans y in [y0 + i*res, y0 + (i+1)*res), column j likewise in x.

Per layer a cell holds evidence of being occupied (a count of points, with the lowest and highest
height they were seen at), whether any ray or point ever reached it (seen), and whether it is known
free without a ray (the exception mask: where the chair has stood, a knee space perception saw
empty). A cell is occupied once its count reaches `min_points_per_cell`; unknown while it was never
seen. `occupied(layer)`, what the planner's validity reads, is the evidence or, unless
`grid.unknown_is_free`, an unknown cell outside the exception mask: space no sensor has looked at is
not free (the mast camera cannot see behind or beside the chair).

Merging frames: `with_rays` applies one frame: its hits add points and its rays take points away
from the cells they pass through without a hit, so what moved away is cleared after a few frames
(the rule and its numbers: planning/free_space.py, config/planner.yaml). `with_points` adds points
alone (no clearing); `decayed(f)` scales every count by f. Grids built with `empty` or from polygons
(`from_polygons`, the exact map of a whole scene) are fully known: what no polygon covers is free;
`unseen` starts a map that knows nothing, as a chair's own map does.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from common.errors import InputError
from planning.config import GridConfig
from planning.free_space import (as_points, as_rays, frame_hits, hit_near, layer_of_heights, no_hits,
                                 passes_through, trace_rays, update_counts)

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
    (within `tol`) do not count, so a box aligned with the grid lines fills exactly the cells it covers;
    a negative `tol` counts them (closed squares, as the footprint validity does).
    """
    h = res / 2.0
    lo, hi = poly.min(0), poly.max(0)
    j0 = max(0, int(math.floor((lo[0] + tol - x0) / res)))
    j1 = min(cols - 1, int(math.floor((hi[0] - tol - x0) / res)))
    i0 = max(0, int(math.floor((lo[1] + tol - y0) / res)))
    i1 = min(rows - 1, int(math.floor((hi[1] - tol - y0) / res)))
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
    """A value: every `with_*` returns a new grid and leaves this one as it was (module docstring)."""

    origin_x_m: float
    origin_y_m: float
    resolution_m: float
    low_counts: np.ndarray       # (rows, cols) float32: points (or polygon evidence) per cell, net of ray passes
    high_counts: np.ndarray
    low_labels: np.ndarray       # (rows, cols) int32 index into `labels`, -1 when unknown
    high_labels: np.ndarray
    labels: tuple[str, ...]
    config: GridConfig
    points_used: int = 0         # points that fell into a layer and inside the grid, over all frames
    points_outside: int = 0      # points in a layer's band but outside the grid
    # Per layer; None when built without them: seen everywhere, nothing known free, no hit heights.
    low_seen: np.ndarray | None = None         # (rows, cols) bool: a ray crossed it or a point hit it in the band
    high_seen: np.ndarray | None = None
    low_known_free: np.ndarray | None = None   # (rows, cols) bool: free without a ray (with_known_free)
    high_known_free: np.ndarray | None = None
    low_hit_z_m: np.ndarray | None = None      # (rows, cols, 2) float32: lowest and highest hit (+inf, -inf: none)
    high_hit_z_m: np.ndarray | None = None

    def __post_init__(self):
        shape = self.low_counts.shape
        for layer in LAYERS:
            for name, fill in (("seen", True), ("known_free", False)):
                if getattr(self, f"{layer}_{name}") is None:
                    object.__setattr__(self, f"{layer}_{name}", np.full(shape, fill))
            if getattr(self, f"{layer}_hit_z_m") is None:
                object.__setattr__(self, f"{layer}_hit_z_m", no_hits(shape))
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if isinstance(v, np.ndarray):
                v.setflags(write=False)

    # ------------------------------------------------------------------ construction
    @classmethod
    def empty(cls, bounds, cfg: GridConfig | None = None, known: bool = True) -> "OccupancyGrid":
        """A grid with nothing in it covering bounds = (x_min, y_min, x_max, y_max): all free when
        `known` (the base of an exact map), all unknown otherwise (`unseen`)."""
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
        seen = np.full((rows, cols), bool(known))
        return cls(x_min, y_min, res, z, z.copy(), lab, lab.copy(), (), cfg, low_seen=seen, high_seen=seen.copy())

    @classmethod
    def unseen(cls, bounds, cfg: GridConfig | None = None) -> "OccupancyGrid":
        """A map that has seen nothing yet: every cell unknown (a chair's own map before its first look)."""
        return cls.empty(bounds, cfg, known=False)

    @classmethod
    def from_points(cls, points, bounds, cfg: GridConfig | None = None) -> "OccupancyGrid":
        return cls.empty(bounds, cfg).with_points(points)

    @classmethod
    def from_polygons(cls, obstacles, bounds, cfg: GridConfig | None = None) -> "OccupancyGrid":
        return cls.empty(bounds, cfg).with_polygons(obstacles)

    def _replace(self, **kw) -> "OccupancyGrid":
        return dataclasses.replace(self, **kw)

    def _cells_of(self, P: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(flat cell index, inside the grid) of each point's (x, y)."""
        res = self.resolution_m
        j = np.floor((P[:, 0] - self.origin_x_m) / res).astype(np.int64)
        i = np.floor((P[:, 1] - self.origin_y_m) / res).astype(np.int64)
        inside = (i >= 0) & (i < self.rows) & (j >= 0) & (j < self.cols)
        return np.where(inside, i * self.cols + j, 0), inside

    def _hits(self, points) -> tuple[dict, int, int]:
        """A frame's points per layer: {layer: (cells hit, hits, lowest, highest height)} (flat cell indices),
        with the points used and those in a band but outside the grid."""
        P = as_points(points)
        cell, inside = self._cells_of(P)
        layer = layer_of_heights(P[:, 2], [self.band(name) for name in LAYERS])
        out = {name: frame_hits(cell[(layer == k) & inside], P[(layer == k) & inside, 2]) for k, name in enumerate(LAYERS)}
        return out, int(((layer >= 0) & inside).sum()), int(((layer >= 0) & ~inside).sum())

    def with_points(self, points) -> "OccupancyGrid":
        """This grid plus one frame of world-frame points (N,3), z up, floor at z = 0: hits alone, nothing cleared."""
        return self._observe(points, None)

    def with_rays(self, origins, ends, hit, points=None) -> "OccupancyGrid":
        """This grid after one frame of rays, world frame: `origins` (N,3) (or one (3,) for all), `ends` (N,3),
        `hit` (N,) bool. Each ray passes through the cells it crosses in every layer whose band holds its
        height over that cell (2.5-D); where `hit`, its end marks its cell in the layer holding the end's
        height, and otherwise (a return from the floor, a range sensor's no-echo at its range) it passes
        through its end cell too. The frame's hits are the hit rays' ends, or, when given, `points`: every
        return of a frame whose rays are a subsample of its pixels (a hit ray's end is one of them and is
        not counted twice). The update rule: planning/free_space.py."""
        O, E, H = as_rays(origins, ends, hit)
        return self._observe(E[H] if points is None else points, (O, E, H))

    def _observe(self, points, rays) -> "OccupancyGrid":
        cfg, n, shape = self.config, self.rows * self.cols, (self.rows, self.cols)
        hits, used, outside = self._hits(points)
        # Both layers side by side (flat): a ray sample's cell index already names its layer.
        seen = np.concatenate([getattr(self, f"{name}_seen").ravel() for name in LAYERS])
        hz = np.concatenate([getattr(self, f"{name}_hit_z_m").reshape(n, 2) for name in LAYERS])
        passed = np.zeros(0, np.int64)
        if rays is not None:
            cell, z, dz = trace_rays(*rays, self.origin_x_m, self.origin_y_m, self.resolution_m, self.rows, self.cols,
                                     [self.band(name) for name in LAYERS])
            seen[cell] = True
            held = np.concatenate([getattr(self, f"{name}_counts").ravel() > 0 for name in LAYERS])
            passed = passes_through(cell, z, dz, held, hz)
        out = {}
        for k, name in enumerate(LAYERS):
            cells, count, zmin, zmax = hits[name]
            mine = passed[(passed >= k * n) & (passed < (k + 1) * n)] - k * n
            protected = hit_near(cells, shape, cfg.hit_protects_cells)
            counts, gone = update_counts(getattr(self, f"{name}_counts").ravel(), cells, count, mine, protected,
                                         cfg.miss_points_per_frame, cfg.max_points_per_cell)
            z2 = hz[k * n:(k + 1) * n]          # a copy already (concatenate)
            z2[cells, 0] = np.minimum(z2[cells, 0], zmin)
            z2[cells, 1] = np.maximum(z2[cells, 1], zmax)
            z2[gone] = (np.inf, -np.inf)
            labels = getattr(self, f"{name}_labels").ravel().copy()
            labels[gone] = -1
            s = seen[k * n:(k + 1) * n]
            s[cells] = True
            out.update({f"{name}_counts": counts.reshape(shape), f"{name}_hit_z_m": z2.reshape(shape + (2,)),
                        f"{name}_seen": s.reshape(shape), f"{name}_labels": labels.reshape(shape)})
        return self._replace(**out, points_used=self.points_used + used, points_outside=self.points_outside + outside)

    def with_polygons(self, obstacles) -> "OccupancyGrid":
        """This grid plus exact obstacles: every cell sharing area with a polygon is occupied (and seen) in each
        layer whose height band the prism's z range overlaps."""
        cfg = self.config
        st = {name: [getattr(self, f"{name}_{a}").copy() for a in ("counts", "labels", "seen", "hit_z_m")]
              for name in LAYERS}
        labels = list(self.labels)
        full = np.float32(cfg.min_points_per_cell)
        for ob in obstacles:
            if not isinstance(ob, ObstaclePolygon):
                raise InputError(f"with_polygons expects ObstaclePolygon items, got {type(ob).__name__}")
            layers = [name for name in LAYERS if ob.z_min_m < self.band(name)[1] and ob.z_max_m > self.band(name)[0]]
            if not layers:
                continue
            ii, jj = cells_overlapping_polygon(ob.polygon, self.origin_x_m, self.origin_y_m, self.resolution_m,
                                               self.rows, self.cols)
            if ob.label not in labels:
                labels.append(ob.label)
            li = labels.index(ob.label)
            for name in layers:
                counts, lab, seen, hz = st[name]
                lo, hi = self.band(name)
                counts[ii, jj] = np.maximum(counts[ii, jj], full)
                lab[ii, jj], seen[ii, jj] = li, True
                hz[ii, jj, 0] = np.minimum(hz[ii, jj, 0], max(ob.z_min_m, lo))
                hz[ii, jj, 1] = np.maximum(hz[ii, jj, 1], min(ob.z_max_m, hi))
        out = {f"{name}_{a}": v for name in LAYERS for a, v in zip(("counts", "labels", "seen", "hit_z_m"), st[name])}
        return self._replace(**out, labels=tuple(labels))

    def with_known_free(self, polygons, layers=LAYERS) -> "OccupancyGrid":
        """This grid with the cells that touch any of the convex `polygons` ((N,2) each) known free in `layers`:
        space known empty without a ray (the chair's own footprint where it has stood, a knee space whose box
        perception saw empty). Closed squares, as the validity counts contact. Only unknown cells change
        meaning: evidence of an obstacle still makes a cell occupied."""
        bad = [name for name in layers if name not in LAYERS]
        if bad:
            raise InputError(f"with_known_free: layers must be among {LAYERS}, got {bad}")
        masks = {name: getattr(self, f"{name}_known_free").copy() for name in layers}
        for p in polygons:
            poly = ObstaclePolygon(np.asarray(p, dtype=float), 0.0, 1.0, "known free").polygon
            ii, jj = cells_overlapping_polygon(poly, self.origin_x_m, self.origin_y_m, self.resolution_m,
                                               self.rows, self.cols, tol=-1e-9)
            for m in masks.values():
                m[ii, jj] = True
        return self._replace(**{f"{name}_known_free": m for name, m in masks.items()})

    def seen_everywhere(self) -> "OccupancyGrid":
        """This grid with every cell known (perfect perception: what no evidence occupies is free)."""
        full = np.ones((self.rows, self.cols), bool)
        return self._replace(low_seen=full, high_seen=full.copy())

    def cleared(self, low_cells, high_cells) -> "OccupancyGrid":
        """This grid with the given cells ((rows, cols) index arrays per layer) emptied and known free, e.g. the
        cells under the chair's own footprint where it stands without touching anything (planning.validity)."""
        out = {}
        for name, cells in (("low", low_cells), ("high", high_cells)):
            counts, hz = getattr(self, f"{name}_counts").copy(), getattr(self, f"{name}_hit_z_m").copy()
            free = getattr(self, f"{name}_known_free").copy()
            counts[cells[0], cells[1]] = 0.0
            hz[cells[0], cells[1]] = (np.inf, -np.inf)
            free[cells[0], cells[1]] = True
            out.update({f"{name}_counts": counts, f"{name}_hit_z_m": hz, f"{name}_known_free": free})
        return self._replace(**out)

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

    def evidence(self, layer: str) -> np.ndarray:
        """Cells whose points (or polygons) make them occupied, whatever is known about the rest."""
        _check_layer(layer)
        return getattr(self, f"{layer}_counts") >= self.config.min_points_per_cell - 1e-6

    def unknown(self, layer: str) -> np.ndarray:
        """Cells no ray has crossed and no point has hit in the layer (the exception mask aside)."""
        _check_layer(layer)
        return ~getattr(self, f"{layer}_seen")

    def known_free(self, layer: str) -> np.ndarray:
        _check_layer(layer)
        return getattr(self, f"{layer}_known_free")

    def _blocked(self, layer: str) -> np.ndarray:
        a = self.evidence(layer)
        if not self.config.unknown_is_free:
            a = a | (self.unknown(layer) & ~self.known_free(layer))
        a.setflags(write=False)
        return a

    @cached_property
    def occupied_low(self) -> np.ndarray:
        return self._blocked("low")

    @cached_property
    def occupied_high(self) -> np.ndarray:
        return self._blocked("high")

    def occupied(self, layer: str) -> np.ndarray:
        """What the planner may not touch: the evidence, and unknown cells outside the exception mask unless
        grid.unknown_is_free."""
        _check_layer(layer)
        return self.occupied_low if layer == "low" else self.occupied_high

    def band(self, layer: str) -> tuple[float, float]:
        """The (z_from, z_to) heights a layer holds."""
        c = self.config
        return (c.floor_clearance_m, c.knee_height_m) if layer == "low" else (c.knee_height_m, c.head_height_m)

    def cell_center(self, i: int, j: int) -> tuple[float, float]:
        return (self.origin_x_m + (j + 0.5) * self.resolution_m, self.origin_y_m + (i + 0.5) * self.resolution_m)

    def label_at(self, layer: str, i: int, j: int) -> str:
        """What a cell holds, when the map knows: a polygon's label, "unknown" for a cell blocked only because
        nothing has seen it, else ""."""
        k = int((self.low_labels if layer == "low" else self.high_labels)[i, j])
        if k >= 0:
            return self.labels[k]
        return "unknown" if self.occupied(layer)[i, j] and not self.evidence(layer)[i, j] else ""


def _check_layer(layer: str) -> None:
    if layer not in LAYERS:
        raise ValueError(f"layer must be one of {LAYERS}, got {layer!r}")
