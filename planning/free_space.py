"""Ray evidence for the 2.5-D obstacle grid (planning/occupancy.py `with_rays`): which cells a ray
crosses, at what height, and the rule that turns one frame's rays and hits into each layer's counts.

Tracing. A ray from `origin` to `end` is clipped to the grid's rectangle and to the heights the
layers hold (floor clearance to head height), then sampled like a DDA line: one sample per cell
along the ray's major axis (x, y, or height in cell units, whichever it advances fastest in). Each
sample gives its cell and the ray's height there, so a ray counts in a layer only over the cells
where its height lies in that layer's band (2.5-D). Sampling the major axis visits the 8-connected
(Bresenham) cells of the line; a cell the line only clips at a corner may be skipped, which can only
leave a cell unknown, never touch one the ray does not cross. All of it is numpy over blocks of
(rays x samples); nothing loops per cell.

The rule for one frame in one layer is OctoMap's per-scan update (Hornung et al. 2013, "OctoMap: an
efficient probabilistic 3D mapping framework based on octrees", Autonomous Robots 34(3), sec. 3.2
and 5.1: every cell is updated at most once per scan, a cell both hit and crossed in the scan counts
as hit, and clamping bounds the evidence so that a change in the world is taken up in a bounded
number of scans), kept in counts of points rather than log-odds so that `min_points_per_cell` keeps
its meaning:

- a cell hit this frame gains its points, clamped at `max_points_per_cell`;
- a cell some ray passed *through what was seen in it* loses `miss_points_per_frame` (floored at 0),
  unless it or a cell within `hit_protects_cells` was hit this frame. "Through" is 2.5-D: the heights
  the ray spans over the cell meet those between the lowest and the highest hit recorded there. A ray
  over a table top or under a chair seat says nothing about them; a ray through where a standing
  person was, or crossing the height of a box's top where the box stood, clears it. The protection
  widens OctoMap's "hit wins" by one cell: a cell only partly covered by a leg or a seat is passed
  through by rays beside the part while its neighbours on the same solid are hit in the same frame,
  and a ray grazing a surface just before its own hit there passes a neighbour of that hit; a body
  that walked away is hit nowhere near its old cells;
- a cell crossed within the band by any ray, or hit, is seen (known) from then on.

A cell is occupied while its count is at least `min_points_per_cell`, so a saturated cell is free
after `frames_to_clear` frames of rays through it without a hit nearby.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from common.errors import InputError

# Rays per block: bounds the (rays x samples) arrays to a few MB (2048 rays x ~200 samples).
_BLOCK_RAYS = 2048


def as_rays(origins, ends, hit) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(origins (N,3), ends (N,3), hit (N,) bool) checked; an origin of shape (3,) is shared by all rays."""
    E = np.asarray(ends, dtype=float)
    if E.ndim != 2 or E.shape[1] != 3:
        raise InputError(f"ray ends must be an (N,3) array of x, y, z in metres, got shape {E.shape}")
    O = np.asarray(origins, dtype=float)
    if O.shape == (3,):
        O = np.broadcast_to(O, E.shape)
    if O.shape != E.shape:
        raise InputError(f"ray origins must be (3,) or {E.shape} like the ends, got shape {O.shape}")
    H = np.asarray(hit)
    if H.shape != (len(E),) or H.dtype != bool:
        raise InputError(f"ray hit flags must be a ({len(E)},) bool array, got {H.dtype} {H.shape}")
    if not (np.all(np.isfinite(O)) and np.all(np.isfinite(E))):
        raise InputError("rays have a NaN or infinite coordinate: drop the pixels without a return first")
    return O, E, H


def no_hits(shape) -> np.ndarray:
    """A layer's (lowest, highest) hit heights with no hit yet: (+inf, -inf), so no ray passes through them."""
    z = np.empty(tuple(shape) + (2,), np.float32)
    z[..., 0], z[..., 1] = np.inf, -np.inf
    return z


def as_points(points) -> np.ndarray:
    """A frame's points (N,3) checked."""
    P = np.asarray(points, dtype=float)
    if P.ndim != 2 or P.shape[1] != 3:
        raise InputError(f"point cloud must be an (N,3) array of x, y, z in metres, got shape {P.shape}")
    if not np.all(np.isfinite(P)):
        bad = int((~np.isfinite(P).all(1)).sum())
        raise InputError(f"point cloud has {bad} points with NaN or infinite coordinates; drop them first")
    return P


def _clip(O: np.ndarray, D: np.ndarray, box_lo, box_hi) -> tuple[np.ndarray, np.ndarray]:
    """Liang-Barsky: the parameter range [ta, tb] of each segment O + t D, t in [0, 1], inside the box."""
    ta, tb = np.zeros(len(O)), np.ones(len(O))
    for ax in range(3):
        o, d = O[:, ax], D[:, ax]
        inside = (o >= box_lo[ax]) & (o <= box_hi[ax])
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            t1, t2 = (box_lo[ax] - o) / d, (box_hi[ax] - o) / d
        moving = d != 0
        ta = np.maximum(ta, np.where(moving, np.minimum(t1, t2), np.where(inside, -np.inf, np.inf)))
        tb = np.minimum(tb, np.where(moving, np.maximum(t1, t2), np.where(inside, np.inf, -np.inf)))
    return ta, tb


def trace_rays(O: np.ndarray, E: np.ndarray, hit: np.ndarray, x0: float, y0: float, res: float, rows: int,
               cols: int, bands) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(cell, z, dz) of every sample of every ray inside the grid and inside one of `bands` ((lo, hi) per
    layer, contiguous and ascending): cell = layer * rows * cols + i * cols + j (int32), z the ray's height
    there and dz half the height it changes by from one sample to the next (float32), so that the ray spans
    about z - dz to z + dz over the sample's cell. A hit ray's own end cell is left out (in both layers):
    its end is the obstacle, not free space."""
    z_lo, z_hi = bands[0][0], bands[-1][1]
    splits = [np.float32(b[0]) for b in bands[1:]]
    D = E - O
    ta, tb = _clip(O, D, (x0, y0, z_lo), (x0 + cols * res, y0 + rows * res, z_hi))
    keep = tb > ta
    if not keep.any():
        return np.zeros(0, np.int32), np.zeros(0, np.float32), np.zeros(0, np.float32)
    O, D, E, hit, ta, tb = O[keep], D[keep], E[keep], hit[keep], ta[keep], tb[keep]
    inv, f4 = 1.0 / res, np.float32
    # Samples per ray: one per cell along its major axis (x, y or height, in cell units).
    n = np.ceil((tb - ta) * np.max(np.abs(D), axis=1) * inv).astype(np.int64) + 1
    je, ie = np.floor((E[:, 0] - x0) * inv), np.floor((E[:, 1] - y0) * inv)
    inside = (je >= 0) & (je < cols) & (ie >= 0) & (ie < rows)
    end_cell = np.where(hit & inside, ie * cols + je, -1).astype(np.int32)
    # Per ray, in cell units and float32 (a 480-cell grid keeps 1e-4 cell precision).
    ox, oy, oz = ((O[:, 0] - x0) * inv).astype(f4), ((O[:, 1] - y0) * inv).astype(f4), O[:, 2].astype(f4)
    dx, dy, dz = (D[:, 0] * inv).astype(f4), (D[:, 1] * inv).astype(f4), D[:, 2].astype(f4)
    t0, dt = ta.astype(f4), ((tb - ta) / np.maximum(n - 1, 1)).astype(f4)
    half = (0.5 * np.abs(D[:, 2]) * dt).astype(f4)
    order = np.argsort(n, kind="stable")       # similar lengths per block: little padding
    cells, heights, spans = [], [], []
    for s in range(0, len(order), _BLOCK_RAYS):
        r = order[s:s + _BLOCK_RAYS]
        k = np.arange(int(n[r].max()), dtype=f4)
        t = t0[r, None] + dt[r, None] * k
        j = np.minimum((ox[r, None] + dx[r, None] * t).astype(np.int32), cols - 1)  # >= 0 after clipping: floor
        c = np.minimum((oy[r, None] + dy[r, None] * t).astype(np.int32), rows - 1)
        c *= cols
        c += j
        z = oz[r, None] + dz[r, None] * t
        ok = (k < n[r, None]) & (c != end_cell[r, None]) & (z >= z_lo) & (z < z_hi)
        for sp in splits:
            c += (z >= sp).astype(np.int32) * (rows * cols)
        cells.append(c[ok])
        heights.append(z[ok])
        spans.append(np.broadcast_to(half[r, None], ok.shape)[ok])
    return np.concatenate(cells), np.concatenate(heights), np.concatenate(spans)


def layer_of_heights(z: np.ndarray, bands) -> np.ndarray:
    """Index into `bands` ((lo, hi) per layer, contiguous and ascending) of each height, -1 outside all."""
    out = np.full(z.shape, -1, np.int64)
    for k, (lo, hi) in enumerate(bands):
        out[(z >= lo) & (z < hi)] = k
    return out


def frame_hits(cell: np.ndarray, z: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """One frame's hits in one layer, per cell hit: (cells, hits, lowest height, highest height)."""
    order = np.argsort(cell, kind="stable")
    c, zz = cell[order], np.asarray(z, np.float32)[order]
    cells, first, count = np.unique(c, return_index=True, return_counts=True)
    if len(cells) == 0:
        return cells, count.astype(np.float32), zz[:0], zz[:0]
    return cells, count.astype(np.float32), np.minimum.reduceat(zz, first), np.maximum.reduceat(zz, first)


def passes_through(cell: np.ndarray, z: np.ndarray, dz: np.ndarray, held: np.ndarray, hit_z: np.ndarray) -> np.ndarray:
    """Cells (flat indices, unique) that some ray sample (cell, z +- dz) passes through within what was seen
    there: `held` (cells,) bool marks the cells holding evidence, `hit_z` (cells, 2) their lowest and highest
    hit. Through: the heights the ray spans over the cell meet those from the lowest hit to the highest. A
    ray crossing a surface seen at one height only (a box's top seen from above), in the cell where it
    crosses that height, is through it; one passing over it or under it is not."""
    cand = held[cell]                          # few cells hold evidence: test those samples only
    c, zc, dc = cell[cand], z[cand], dz[cand]
    through = (zc + dc >= hit_z[c, 0]) & (zc - dc <= hit_z[c, 1])
    return np.unique(c[through])


def hit_near(hit_cells: np.ndarray, shape, reach_cells: int) -> np.ndarray:
    """(cells,) bool, flat over a layer of `shape` (rows, cols): within `reach_cells` (Chebyshev) of a cell
    hit this frame."""
    h = np.zeros(int(shape[0]) * int(shape[1]), np.uint8)
    h[hit_cells] = 1
    if reach_cells > 0:
        h = cv2.dilate(h.reshape(shape), np.ones((2 * reach_cells + 1, 2 * reach_cells + 1), np.uint8)).ravel()
    return h.astype(bool)


def update_counts(counts: np.ndarray, hit_cells: np.ndarray, hits: np.ndarray, passed: np.ndarray,
                  protected: np.ndarray, miss: float, cap: float) -> tuple[np.ndarray, np.ndarray]:
    """One frame's rule for one layer (module docstring), on flat counts: cells `passed` through (flat
    indices) and not `protected` (hit this frame or next to a cell that was) lose `miss`, floored at 0;
    `hit_cells` gain their `hits`, clamped at `cap`. Returns (the new counts, the cells it emptied)."""
    out = counts.copy()
    dec = passed[~protected[passed]]
    out[dec] = np.maximum(out[dec] - np.float32(miss), 0)
    out[hit_cells] = np.minimum(out[hit_cells] + hits, np.float32(cap))
    return out, dec[out[dec] <= 0]


def frames_to_clear(cfg) -> int:
    """Frames of rays through a saturated cell, without a hit, until it is free (for docs and tests)."""
    return int(math.floor((cfg.max_points_per_cell - cfg.min_points_per_cell) / cfg.miss_points_per_frame)) + 1
