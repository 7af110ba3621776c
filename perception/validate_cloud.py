"""The limits every cloud is held to: the memory a file may claim before it is read, the range beyond
which no depth camera of ours returns, and whether an organised file's rows really are image rows.

Files are checked against these before their data is read (`check_budget`), so a small file whose
header claims millions of points is refused in microseconds; arrays are cut to the sensor range at
perception's entry (`drop_far_points`), so one stray return cannot decide a voxel size or a grid.
"""

from __future__ import annotations

import math

import numpy as np

from common.errors import CloudFileError

# --- Memory -------------------------------------------------------------------------------------
# The process must stay under 2 GB. Measured on this machine with 10 M points (a floor and a table,
# unorganised, binary PCD, read and perceived with and without a pose): Python with numpy, cv2 and
# open3d loaded holds 0.13 GB, after read_cloud 0.48 GB, at perceive's peak 1.02 GB (93 B a point
# beyond the interpreter: the float64 cloud, its finite copy, the depth view's projections and
# z-buffer); organised, 0.48 GB. 10 M is also above any depth frame we know of (a 4K stereo depth
# image, 3840 x 2160, is 8.3 M points; a Kinect v1 frame 0.3 M).
MAX_POINTS = 10_000_000
# What the reader may hold at once: its own buffers (the raw payload, or the parsed ascii values)
# plus x, y, z as float64 (24 B a point). 1.2 GB + the interpreter stays under 2 GB, and lets a
# MAX_POINTS binary file of up to 96 bytes a point through.
READ_BUDGET_BYTES = 1_200_000_000
# x, y, z as float64: what every reader produces, per point.
XYZ_BYTES_PER_POINT = 24


def check_budget(source: str, field: str, n_points: int, bytes_needed: int, what: str = "points") -> None:
    """CloudFileError before anything is read when a header claims more than a depth frame may hold."""
    if n_points > MAX_POINTS:
        raise CloudFileError(source, field, f"claims {n_points:,} {what}; at most {MAX_POINTS:,} are read "
                                            f"(a 4K depth image holds 8.3 M), so the file is refused unread")
    need = int(bytes_needed) + XYZ_BYTES_PER_POINT * int(n_points)
    if need > READ_BUDGET_BYTES:
        raise CloudFileError(source, field, f"reading {n_points:,} {what} would take {need / 1e9:.2f} GB of memory; "
                                            f"at most {READ_BUDGET_BYTES / 1e9:.1f} GB is allowed for one frame")


# --- Range --------------------------------------------------------------------------------------
# No return of the Kinect v1 lies farther than this from the lens. config/camera.yaml: the sensor's
# depth (z) is clipped at far_clip_m = 10 m (the datasheet's reliable range ends at 4.0 m; OpenNI
# reports depth up to 10,000 mm); the corner ray of its 57 x 43 deg field is
# sqrt(1 + tan^2(28.5) + tan^2(21.5)) = 1.204 times longer than its depth: 12.04 m; plus 3 sigma of
# the axial noise at 10 m (3 x 1.4e-3 x 10^2 = 0.42 m) = 12.46, rounded up. The real PCL clouds in
# shared/data/real reach 10.53 m at most (five_people.pcd); simulated frames 4.8 m.
SENSOR_MAX_RANGE_M = 12.5


def drop_far_points(points: np.ndarray, max_range_m: float = SENSOR_MAX_RANGE_M) -> tuple[np.ndarray, int]:
    """(points with those farther than `max_range_m` from the camera set to NaN, how many). The
    layout is kept (an organised cloud stays an image); the input is copied only when some are far.
    Expects finite-or-NaN float points, as `cloud_io.checked_points` returns them."""
    flat = points.reshape(-1, 3)
    if flat.size == 0:
        return points, 0
    # Fast path (0.4 ms on a float32 640 x 480 frame, against 3 ms for the norms): no coordinate
    # beyond max_range_m / sqrt(3) means no point beyond max_range_m. fmax/fmin skip NaN.
    bound = max_range_m / math.sqrt(3.0)
    if np.fmax.reduce(flat, axis=None) <= bound and np.fmin.reduce(flat, axis=None) >= -bound:
        return points, 0
    with np.errstate(over="ignore", invalid="ignore"):
        sq = np.einsum("ij,ij->i", flat, flat)       # overflows to inf for huge values: those are far too
        far = sq > max_range_m * max_range_m        # NaN rows compare False: they stay as they are
    n_far = int(np.count_nonzero(far))
    if n_far == 0:
        return points, 0
    out = flat.copy()
    out[far] = np.nan
    return out.reshape(points.shape), n_far


# --- Image layout -------------------------------------------------------------------------------
# Neighbours sampled per test: the median of 20,000 distances moves by well under 1 % between samples.
_LAYOUT_SAMPLES = 20_000
# Fewer valid neighbour pairs than this and the layout is not tested (a nearly empty image).
_LAYOUT_MIN_PAIRS = 100
# In a camera image a pixel's neighbour below is about as far as its neighbour to the right; on a
# surface seen obliquely the vertical step stretches by 1 / cos(incidence), at most 1 / cos(80 deg)
# = 5.8 where the sensor still returns (config/camera.yaml grazing_max_deg). Measured on the real
# PCL clouds: 0.95-1.56; with WIDTH and HEIGHT swapped: 157-289; with a wrong width of 600: 20-67.
_MAX_STEP_RATIO = 8.0
# A width k times too large (k rows laid side by side) keeps that ratio near k; it shows instead in
# the points W/k apart in the file being nearer than those W apart. Tested for k up to 8.
_MAX_ROWS_SIDE_BY_SIDE = 8


def _median_step(flat: np.ndarray, offset: int) -> tuple[float, int]:
    """Median distance between points `offset` apart in the file, over a sample; and the pairs used."""
    n = len(flat) - offset
    if n <= 0:
        return math.nan, 0
    idx = np.arange(0, n, max(1, n // _LAYOUT_SAMPLES))
    d = flat[idx + offset] - flat[idx]
    dist = np.sqrt(np.einsum("ij,ij->i", d, d))
    dist = dist[np.isfinite(dist)]
    return (float(np.median(dist)) if len(dist) else math.nan), len(dist)


def check_image_layout(points: np.ndarray, source: str) -> None:
    """CloudFileError when an organised (H, W, 3) cloud's WIDTH and HEIGHT do not describe its data:
    the points a row apart must be neighbours, as the points next to each other in a row are."""
    H, W, _ = points.shape
    if H < 2 or W < 2:
        return
    flat = points.reshape(-1, 3)
    step, n1 = _median_step(flat, 1)
    row, nw = _median_step(flat, W)
    if min(n1, nw) < _LAYOUT_MIN_PAIRS or not (step > 0 and row > 0):
        return
    claim = f"WIDTH {W} x HEIGHT {H}"
    if row > _MAX_STEP_RATIO * step or step > _MAX_STEP_RATIO * row:
        raise CloudFileError(source, "WIDTH", f"the points do not form a {claim} image: points a row apart are "
                                              f"{row / step:.1f} times as far apart as neighbours in a row "
                                              f"(a camera image: about 1); WIDTH and HEIGHT may be swapped")
    for k in range(2, _MAX_ROWS_SIDE_BY_SIDE + 1):
        # Only offsets longer than the largest row step of a true image (above) tell the two apart.
        if W % k or W // k <= _MAX_STEP_RATIO:
            continue
        part, nk = _median_step(flat, W // k)
        if nk >= _LAYOUT_MIN_PAIRS and part < row:
            raise CloudFileError(source, "WIDTH", f"the points do not form a {claim} image: points {W // k} apart "
                                                  f"are nearer ({part:.4f} m) than points a row ({W}) apart "
                                                  f"({row:.4f} m); the rows look {W // k} points wide")
