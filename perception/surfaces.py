"""III-A: candidate docking structures, horizontal tops at table height, split into separate structures.

Two ways to find the horizontal layers, chosen by `surface_method`:
- "vertical_histogram" (default): in the gravity-aligned frame a horizontal surface is a sharp peak
  in the histogram of point heights. No random sampling, so none of the odd plane selections the
  paper blames most of its errors on.
- "ransac": the paper's baseline, open3d `segment_plane` run repeatedly, keeping the planes
  perpendicular to the vertical.
Both then keep only points that are the top of their column (a slice of a wall or a person at
table height has more of the same object above it), cluster them (Euclidean clustering on a
2-D grid, which is what DBSCAN does at a fraction of its cost on dense clouds), and refit each
cluster's plane under the tilt limit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from perception.config import PerceptionConfig

# How far above a candidate layer another point in the same column must be to say the layer
# is a slice of something taller: more than the objects that stand on tables (15 cm) and small
# enough to stay under a shelf or lamp hanging above.
_COLUMN_CHECK_M = 0.6
# Share of a cluster's points that must pass the local slope test for it to be a top. Measured on
# simulated Kinect frames: tops seen from 1.5 to 3.2 m have 50 to 95 % level points, slices of
# walls at table height below 10 %.
_MIN_LEVEL_FRACTION = 0.25


@dataclass(frozen=True, eq=False)
class SurfacePatch:
    """One horizontal top: indices into the working points, its plane z = a x + b y + c."""

    index: np.ndarray
    plane: tuple[float, float, float]
    height_m: float
    rms_m: float
    tilt_deg: float

    def height_at(self, xy: np.ndarray) -> np.ndarray:
        a, b, c = self.plane
        return a * xy[..., 0] + b * xy[..., 1] + c


def grid_labels(xy: np.ndarray, cell_m: float, gap_m: float):
    """Euclidean clustering on a grid: cells closer than `gap_m` join. Returns per-point labels (0 = none)."""
    lab, n, _ = grid_clusters(xy, cell_m, gap_m)
    return lab, n


def grid_clusters(xy: np.ndarray, cell_m: float, gap_m: float):
    """`grid_labels` plus a look-up giving other points the label of the cluster region they fall in."""
    lo = xy.min(axis=0) - 2 * gap_m
    ij = np.floor((xy - lo) / cell_m).astype(np.int64)
    shape = (int(ij[:, 1].max()) + 1 + int(math.ceil(2 * gap_m / cell_m)), int(ij[:, 0].max()) + 1 + int(math.ceil(2 * gap_m / cell_m)))
    if shape[0] * shape[1] > 25_000_000:
        raise ValueError("cluster grid too large")
    occ = np.zeros(shape, np.uint8)
    occ[ij[:, 1], ij[:, 0]] = 255
    k = 2 * int(math.ceil(gap_m / cell_m / 2)) + 1
    joined = cv2.dilate(occ, cv2.getStructuringElement(cv2.MORPH_RECT, (k, k))) if k > 1 else occ
    n, lab = cv2.connectedComponents(joined, connectivity=8)

    def lookup(other: np.ndarray) -> np.ndarray:
        oij = np.floor((other - lo) / cell_m).astype(np.int64)
        ok = (oij >= 0).all(axis=1) & (oij[:, 0] < shape[1]) & (oij[:, 1] < shape[0])
        out = np.zeros(len(other), np.int64)
        out[ok] = lab[oij[ok, 1], oij[ok, 0]]
        return out

    return lab[ij[:, 1], ij[:, 0]], n, lookup


def _column_tops(P: np.ndarray, layer: np.ndarray, z0: float, tol: np.ndarray, cfg: PerceptionConfig) -> np.ndarray:
    """Layer points whose grid column (and its neighbours) holds no point clearly above the layer."""
    cell = cfg.cluster_cell_m
    above = (P[:, 2] > z0 + tol) & (P[:, 2] < z0 + _COLUMN_CHECK_M)
    if not above.any():
        return layer
    idx = np.flatnonzero(layer)
    lxy = P[idx, :2]
    lo = lxy.min(axis=0) - cell
    hi = lxy.max(axis=0) + cell
    axy = P[above, :2]
    axy = axy[(axy[:, 0] >= lo[0]) & (axy[:, 0] <= hi[0]) & (axy[:, 1] >= lo[1]) & (axy[:, 1] <= hi[1])]
    if len(axy) == 0:
        return layer
    dims = np.floor((hi - lo) / cell).astype(np.int64) + 1
    covered = np.zeros((dims[1], dims[0]), bool)
    aij = np.floor((axy - lo) / cell).astype(np.int64)
    covered[aij[:, 1], aij[:, 0]] = True
    # Range noise scatters a wall's points by a few centimetres across it, so "the same column"
    # means the neighbouring cells too.
    covered = cv2.dilate(covered.view(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)
    lij = np.floor((lxy - lo) / cell).astype(np.int64)
    keep = ~covered[lij[:, 1], lij[:, 0]]
    out = np.zeros_like(layer)
    out[idx[keep]] = True
    return out


def _refit(P: np.ndarray, idx: np.ndarray, tol: np.ndarray, cfg: PerceptionConfig) -> SurfacePatch | None:
    """Least-squares plane z = a x + b y + c, trimmed to the inliers, within the tilt limit."""
    for it in range(3):
        if len(idx) < 3:
            return None
        Q = P[idx]
        mxy = Q[:, :2].mean(axis=0)
        A = np.c_[Q[:, :2] - mxy, np.ones(len(Q))]
        coef, *_ = np.linalg.lstsq(A, Q[:, 2], rcond=None)
        res = Q[:, 2] - A @ coef
        keep = np.abs(res) <= tol[idx]
        if keep.all() or it == 2:
            break
        idx = idx[keep]
    a, b, c0 = (float(v) for v in coef)
    tilt = math.degrees(math.atan(math.hypot(a, b)))
    # A tilt only counts when it is resolved: the fitted plane must rise by more than the noise
    # band across the patch. Range noise moves points along inclined rays, so a thin strip seen
    # at 2-3 m fits a steep slope that says nothing about the surface.
    extent = float(np.ptp(A[:, :2] @ (np.array([a, b]) / max(math.hypot(a, b), 1e-12))))
    if tilt > cfg.max_tilt_deg and math.hypot(a, b) * extent > 2.0 * float(np.median(tol[idx])):
        return None
    rms = float(np.sqrt(np.mean(res ** 2)))
    height = float(np.median(Q[:, 2]))
    if tilt > cfg.max_tilt_deg:  # unresolved: treat the top as level at its median height
        a = b = 0.0
        c0 = height
    return SurfacePatch(idx, (a, b, c0 - a * float(mxy[0]) - b * float(mxy[1])), height, rms, tilt)


def _histogram_layers(z: np.ndarray, cand: np.ndarray, cfg: PerceptionConfig, min_count: float) -> list[float]:
    """Heights of the histogram peaks inside the table-height range, strongest first."""
    lo = cfg.min_height_m - 0.1
    hi = cfg.max_height_m + 0.1
    bins = np.arange(lo, hi + cfg.histogram_bin_m, cfg.histogram_bin_m)
    h, _ = np.histogram(z[cand], bins=bins)
    hs = np.convolve(h, [1, 2, 3, 2, 1], mode="same") / 9.0
    peaks = [i for i in range(len(hs)) if hs[i] > 0 and hs[i] >= hs[max(i - 1, 0)] and hs[i] > hs[min(i + 1, len(hs) - 1)]]
    peaks = [i for i in peaks if h[max(i - 2, 0):i + 3].sum() >= min_count]
    peaks.sort(key=lambda i: -hs[i])
    return [float(bins[i] + cfg.histogram_bin_m / 2) for i in peaks]


def _ransac_layers(P: np.ndarray, cfg: PerceptionConfig, rng: np.random.Generator) -> list[float]:
    """The paper's baseline: repeated RANSAC planes, keeping those perpendicular to the vertical."""
    import open3d as o3d
    o3d.utility.set_verbosity_level(o3d.utility.VerbosityLevel.Error)
    o3d.utility.random.seed(int(rng.integers(0, 2 ** 31 - 1)))
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(P)).voxel_down_sample(cfg.ransac_voxel_m)
    heights = []
    for _ in range(cfg.ransac_max_planes):
        if len(pcd.points) < 50:
            break
        model, inl = pcd.segment_plane(distance_threshold=cfg.ransac_distance_m, ransac_n=3,
                                       num_iterations=cfg.ransac_iterations)
        pcd = pcd.select_by_index(inl, invert=True)
        n = np.asarray(model[:3], float)
        n /= np.linalg.norm(n)
        tilt = math.degrees(math.acos(min(1.0, abs(float(n[2])))))
        if tilt > cfg.max_tilt_deg:
            continue
        z = -float(model[3]) / float(model[2]) if abs(model[2]) > 1e-9 else -1.0
        if cfg.min_height_m - cfg.height_tol_m <= z <= cfg.max_height_m:
            heights.append(z)
    return heights


def find_surfaces(P: np.ndarray, ranges: np.ndarray, weight: float, min_points_eff: float,
                  cfg: PerceptionConfig, rng: np.random.Generator, level: np.ndarray | None = None) -> list[SurfacePatch]:
    """Horizontal tops at table height with more than eta points each (points in the working set;
    `weight` is how many sensor pixels each stands for; `min_points_eff` is eta scaled to it;
    `level`: optional per-point flag that the surface through the point is locally level)."""
    if len(P) == 0:
        return []
    # Only points from just below the lowest table height up to the column check above the highest
    # matter here: work on them alone (a fifth of a typical frame), then map back.
    keep = np.flatnonzero((P[:, 2] >= cfg.min_height_m - 0.3) & (P[:, 2] <= cfg.max_height_m + _COLUMN_CHECK_M + 0.3))
    patches = _find_in(P[keep], ranges[keep], min_points_eff, cfg, rng, None if level is None else level[keep])
    return [SurfacePatch(keep[s.index], s.plane, s.height_m, s.rms_m, s.tilt_deg) for s in patches]


def _find_in(P: np.ndarray, ranges: np.ndarray, min_points_eff: float, cfg: PerceptionConfig,
             rng: np.random.Generator, level: np.ndarray | None) -> list[SurfacePatch]:
    if len(P) == 0:
        return []
    z = P[:, 2]
    tol = cfg.height_tol(ranges)
    cand = (z >= cfg.min_height_m - tol) & (z <= cfg.max_height_m + tol) & (ranges <= cfg.max_surface_range_m)
    if cand.sum() < min_points_eff:
        return []
    if cfg.surface_method == "ransac":
        layers = _ransac_layers(P[cand], cfg, rng)
    else:
        layers = _histogram_layers(z, cand, cfg, 0.25 * min_points_eff)
    used = np.zeros(len(P), bool)
    patches: list[SurfacePatch] = []
    for z0 in layers:
        layer = cand & ~used & (np.abs(z - z0) <= tol)
        if layer.sum() < min_points_eff:
            continue
        used |= layer
        layer = _column_tops(P, layer, z0, tol, cfg)
        idx = np.flatnonzero(layer)
        if len(idx) < min_points_eff:
            continue
        if level is not None:
            # Clusters grow from locally level points only, so a wall's slice next to a top cannot
            # join it; the other points of the layer still count toward eta where they fall.
            flat, steep = idx[level[idx]], idx[~level[idx]]
            if len(flat) == 0:
                continue
            lab, n, lookup = grid_clusters(P[flat, :2], cfg.cluster_cell_m, cfg.cluster_gap_m)
            counts = np.bincount(lab, minlength=n) + np.bincount(lookup(P[steep, :2]), minlength=n)
        else:
            flat = idx
            lab, n = grid_labels(P[idx, :2], cfg.cluster_cell_m, cfg.cluster_gap_m)
            counts = np.bincount(lab, minlength=n)
        for k in np.flatnonzero(counts >= min_points_eff):
            if k == 0:
                continue
            members = flat[lab == k]
            # A top is mostly locally level points; the slice of a wall at table height is not.
            if len(members) < _MIN_LEVEL_FRACTION * counts[k]:
                continue
            patch = _refit(P, members, tol, cfg)
            if patch is None or len(patch.index) < _MIN_LEVEL_FRACTION * min_points_eff:
                continue
            if patch.height_m < cfg.min_height_m - cfg.height_tol_m or patch.height_m > cfg.max_height_m:
                continue
            patches.append(patch)
    patches.sort(key=lambda s: -len(s.index))
    return patches
