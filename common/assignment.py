"""Optimal one-to-one matching (the linear assignment problem) for small cost matrices.

Frame-to-frame matching of perceived locations needs the best matching as a whole, not the
greedy nearest-first one: when a row of places slides along a table edge between frames, each
place's nearest successor can be its neighbour's. The Hungarian algorithm (Kuhn 1955, with
Jonker-Volgenant style potentials) solves it exactly in O(n^2 m); the matrices here are at most
a few tens of locations across.
"""

from __future__ import annotations

import math

import numpy as np


def min_cost_matching(cost: np.ndarray) -> list[tuple[int, int]]:
    """(row, column) pairs of a matching that pairs as many rows with columns as the finite
    entries of `cost` allow and, among those, has the least total cost. An entry of +inf forbids
    its pair. Pairs come sorted by row."""
    c = np.asarray(cost, dtype=float)
    if c.ndim != 2:
        raise ValueError(f"cost must be a 2-D matrix, got shape {c.shape}")
    if c.size == 0:
        return []
    if np.isnan(c).any() or np.isneginf(c).any():
        raise ValueError("cost entries must be finite numbers or +inf (a forbidden pair)")
    finite = np.isfinite(c)
    if not finite.any():
        return []
    # A forbidden pair costs more than every allowed pair together, so the optimum uses one only
    # where no allowed pair is left; such pairs are dropped afterwards.
    lo = float(c[finite].min())
    big = (float(c[finite].max()) - lo + 1.0) * (min(c.shape) + 1)
    work = np.where(finite, c - lo, big)
    transposed = work.shape[0] > work.shape[1]
    if transposed:
        work = work.T
    pairs = [(i, j) for i, j in _hungarian(work) if work[i, j] < big]
    if transposed:
        pairs = [(j, i) for i, j in pairs]
    return sorted(pairs)


def _hungarian(a: np.ndarray) -> list[tuple[int, int]]:
    """Every row of `a` (n rows <= m columns) assigned to a distinct column at least total cost."""
    n, m = a.shape
    u, v = np.zeros(n + 1), np.zeros(m + 1)
    p = np.zeros(m + 1, dtype=int)        # p[j]: the row (1-based) holding column j; 0 is free
    way = np.zeros(m + 1, dtype=int)
    for i in range(1, n + 1):
        p[0], j0 = i, 0
        minv = np.full(m + 1, math.inf)
        used = np.zeros(m + 1, dtype=bool)
        while True:
            used[j0] = True
            i0, delta, j1 = p[j0], math.inf, 0
            for j in range(1, m + 1):
                if not used[j]:
                    cur = a[i0 - 1, j - 1] - u[i0] - v[j]
                    if cur < minv[j]:
                        minv[j], way[j] = cur, j0
                    if minv[j] < delta:
                        delta, j1 = minv[j], j
            for j in range(m + 1):
                if used[j]:
                    u[p[j]] += delta
                    v[j] -= delta
                else:
                    minv[j] -= delta
            j0 = j1
            if p[j0] == 0:
                break
        while j0:
            j1 = way[j0]
            p[j0] = p[j1]
            j0 = j1
    return [(int(p[j]) - 1, j - 1) for j in range(1, m + 1) if p[j] != 0]
