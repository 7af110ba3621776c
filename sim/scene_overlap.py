"""The scene loader's overlap check in time linear in the solids: a broad phase on a grid, then the
exact test (`sim.solids.solids_intersect`) on the pairs whose bounding boxes meet.

Testing all pairs took 73 s for a scene of 500 chairs (3,000 solids, 4.5 M pairs). Here footprints'
bounding boxes are binned on a grid of square cells and only solids that share a cell are paired;
the pairs are then tested in the order of all pairs, so the first overlap found (and so the error a
user sees) is the one the all-pairs check found.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from sim.solids import Solid, solids_intersect

# A chair's seat (0.45 m) falls in one to four cells; a table top (up to 6 m) in up to 13 a side.
_CELL_M = 0.5
# A solid spanning more cells than this a side (a long wall, a scene kilometres wide) is not binned:
# it is paired with every solid its bounding box meets, by one vectorised test over all of them.
_MAX_CELLS_A_SIDE = 16
# solids.py draws a cylinder's footprint as a circumscribed 24-gon: its bounding box is that wide.
_CYL_SIDES = 24


def footprint_bounds(solids: list[Solid]) -> np.ndarray:
    """(n, 6): x0, y0, x1, y1, z0, z1 of each solid's footprint and height."""
    c = np.array([s.center for s in solids], float).reshape(-1, 3)
    size = np.array([s.size for s in solids], float).reshape(-1, 3)
    cyl = np.array([s.kind == "cylinder" for s in solids], bool)
    yaw = np.array([s.yaw_rad for s in solids], float)
    cs, sn = np.abs(np.cos(yaw)), np.abs(np.sin(yaw))
    r = size[:, 0] / 2 / math.cos(math.pi / _CYL_SIDES)
    hx = np.where(cyl, r, (cs * size[:, 0] + sn * size[:, 1]) / 2)
    hy = np.where(cyl, r, (sn * size[:, 0] + cs * size[:, 1]) / 2)
    return np.stack([c[:, 0] - hx, c[:, 1] - hy, c[:, 0] + hx, c[:, 1] + hy,
                     c[:, 2] - size[:, 2] / 2, c[:, 2] + size[:, 2] / 2], axis=1)


def candidate_pairs(b: np.ndarray) -> np.ndarray:
    """(m, 2) pairs i < j, sorted, of boxes that may meet: every pair whose boxes meet is among them."""
    lo, hi = np.floor(b[:, :2] / _CELL_M), np.floor(b[:, 2:4] / _CELL_M)
    with np.errstate(invalid="ignore"):
        span = hi - lo
        big = ~np.isfinite(span).all(axis=1) | (span.max(axis=1, initial=0) > _MAX_CELLS_A_SIDE)
    cells: dict[tuple[int, int], list[int]] = {}
    pairs: list[tuple[int, int]] = []
    for i in range(len(b)):
        if big[i]:
            meet = (b[:, 0] <= b[i, 2]) & (b[:, 2] >= b[i, 0]) & (b[:, 1] <= b[i, 3]) & (b[:, 3] >= b[i, 1])
            pairs.extend((min(i, j), max(i, j)) for j in np.flatnonzero(meet).tolist() if j != i)
            continue
        xs = range(int(lo[i, 0]), int(hi[i, 0]) + 1)
        ys = range(int(lo[i, 1]), int(hi[i, 1]) + 1)
        for key in itertools.product(xs, ys):
            cell = cells.setdefault(key, [])
            pairs.extend((j, i) for j in cell)
            cell.append(i)
    if not pairs:
        return np.zeros((0, 2), np.int64)
    return np.unique(np.array(pairs, np.int64), axis=0)     # sorted rows: the order of all pairs


def first_overlap(solids: list[Solid], tol_m: float = 1e-4) -> tuple[int, int] | None:
    """The first pair (i < j, in the order of all pairs) of solids of different owners that share
    volume by more than `tol_m`, or None."""
    if len(solids) < 2:
        return None
    b = footprint_bounds(solids)
    ij = candidate_pairs(b)
    owners = {o: k for k, o in enumerate(dict.fromkeys(s.owner for s in solids))}
    own = np.array([owners[s.owner] for s in solids])
    i, j = ij[:, 0], ij[:, 1]
    # Parts of one item may touch or interpenetrate; solids apart in height, or whose footprints'
    # boxes do not meet (they only share a cell), never overlap.
    keep = (own[i] != own[j]) & (b[i, 5] > b[j, 4] + tol_m) & (b[j, 5] > b[i, 4] + tol_m)
    keep &= (b[i, 0] <= b[j, 2]) & (b[j, 0] <= b[i, 2]) & (b[i, 1] <= b[j, 3]) & (b[j, 1] <= b[i, 3])
    for a, c in ij[keep].tolist():
        if solids_intersect(solids[a], solids[c], tol_m=tol_m):
            return a, c
    return None
