"""A depth frame as evidence for the planner's map: its points levelled on the floor the frame saw
and without the floor's own noise (the hits), its rays from the camera (what they pass through is
free), the exceptions known free without a ray (known_free_polygons), and one look merged into the
map (merge_percept)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from common.geometry import Pose2D
from common.robot import CameraConfig, WheelchairConfig


def floor_plane(points: np.ndarray, camera_xy, band_m: float, min_points: int, max_tilt_deg: float,
                max_offset_m: float) -> np.ndarray | None:
    """(a, b, c) of the floor z = a (x - cx) + b (y - cy) + c fitted to `points` near z = 0 round the camera
    at `camera_xy`, or None when it cannot be trusted (level_on_floor says how and why)."""
    P = np.asarray(points, dtype=float)
    near = np.isfinite(P[:, 2]) & (np.abs(P[:, 2]) < band_m)
    if int(near.sum()) < min_points:
        return None
    cx, cy = float(camera_xy[0]), float(camera_xy[1])
    A = np.c_[P[near, 0] - cx, P[near, 1] - cy, np.ones(int(near.sum()))]
    z = P[near, 2]
    med = float(np.median(z))
    keep = np.abs(z - med) < 3.0 * 1.4826 * float(np.median(np.abs(z - med))) + 1e-3
    for _ in range(3):
        if int(keep.sum()) < min_points:
            return None
        coef = np.linalg.lstsq(A[keep], z[keep], rcond=None)[0]
        r = z - A @ coef
        keep = np.abs(r) < 3.0 * 1.4826 * float(np.median(np.abs(r[keep]))) + 1e-3
    if math.hypot(coef[0], coef[1]) > math.tan(math.radians(max_tilt_deg)) or abs(coef[2]) > max_offset_m:
        return None
    return coef


def level_on_floor(points: np.ndarray, camera_xy, band_m: float, min_points: int,
                   max_tilt_deg: float, max_offset_m: float) -> tuple[np.ndarray, bool]:
    """`points` (N,3, world) with the floor seen in the frame moved onto z = 0, and whether it was levelled.

    The camera pose comes from the chair's 2-D odometry with the nominal mast mount, but the body
    pitches on its casters when it speeds up, brakes or turns (0.1-0.3 deg measured in the
    simulator); at 3.5 m that lifts the floor by 1-2 cm, enough to push its noise tail over the
    planner's floor clearance and leave phantom obstacles in the merged map. A plane z = a x + b y + c
    is fitted to the points within `band_m` of the floor (first trimmed round their median height,
    then least squares trimmed twice at 3 robust sigma) and subtracted from every point's height: a
    first-order correction of pitch, roll and height.

    The frame is left as it is when fewer than `min_points` floor points remain, or when the plane
    tilts more than `max_tilt_deg` or sits more than `max_offset_m` off z = 0: close to a table the
    camera sees little floor, and the foot of a pedestal or panel inside the band can then tilt the fit
    far beyond anything the chair's body does (17 deg was seen at a desk, which moved the desk top
    30 cm down into the knee layer)."""
    P = np.asarray(points, dtype=float)
    coef = floor_plane(P, camera_xy, band_m, min_points, max_tilt_deg, max_offset_m)
    if coef is None:
        return P, False
    return _levelled(P, coef, camera_xy), True


def _levelled(P: np.ndarray, coef: np.ndarray, camera_xy) -> np.ndarray:
    out = P.copy()
    out[:, 2] -= coef[0] * (P[:, 0] - camera_xy[0]) + coef[1] * (P[:, 1] - camera_xy[1]) + coef[2]
    return out


def floor_noise_height_m(distance_m, cam: CameraConfig, sigmas: float):
    """Height below which a point `distance_m` from the camera may still be floor: `sigmas` times the
    Kinect's axial noise (noise_coeff * z^2) plus half a disparity step (z^2 step / (f b)), turned into
    height by the ray's slope to the floor (camera height / z). Using the distance for the optical
    depth z over-estimates both, so the band is conservative: 4.4 cm at 4 m, 2.2 cm at 2 m."""
    d = np.asarray(distance_m, dtype=float)
    per_m = sigmas * cam.noise_coeff_per_m + cam.disparity_step_px / (2.0 * cam.focal_ir_px * cam.baseline_m)
    return per_m * d * cam.mount_z_m


def _obstacle_points(P: np.ndarray, T_world_camera: np.ndarray, cam: CameraConfig, cfg) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """(the finite points levelled, which of them are obstacles rather than floor noise, the floor plane or None)."""
    coef = None
    if cfg.map_level_on_floor:
        coef = floor_plane(P, T_world_camera[:2, 3], cfg.floor_fit_band_m, cfg.floor_fit_min_points,
                           cfg.floor_fit_max_tilt_deg, cfg.floor_fit_max_offset_m)
        if coef is not None:
            P = _levelled(P, coef, T_world_camera[:2, 3])
    d = np.linalg.norm(P - np.asarray(T_world_camera[:3, 3], dtype=float), axis=1)
    return P, P[:, 2] >= floor_noise_height_m(d, cam, cfg.floor_noise_sigmas), coef


def map_points(points: np.ndarray, T_world_camera: np.ndarray, cam: CameraConfig, cfg) -> np.ndarray:
    """The frame's points as obstacle evidence for the planner's map: levelled on the floor seen in the
    frame, and without the points low enough to be the floor's own noise at their range.

    Measured on the floor of a shipped scene, 6 frames per state at 320 x 240: levelled, no floor point
    at 1.5-4.5 m exceeded this band (at rest, cruising, braking, turning; the tallest reached 3.6 cm
    at 3.5-4 m, where the band is 4.4 cm), while without levelling 1000+ points per 6 frames exceeded
    the planner's 3 cm floor clearance beyond 3.5 m when braking. An obstacle lower than the band at
    long range enters the map once the chair is near enough (the band meets the 3 cm floor clearance
    at 2.7 m)."""
    P = np.asarray(points, dtype=float)
    P, keep, _ = _obstacle_points(P[np.all(np.isfinite(P), axis=1)], T_world_camera, cam, cfg)
    return P[keep]


@dataclass(frozen=True, eq=False)
class CameraRays:
    """One depth frame's rays for the map, in the odometry frame and levelled like its points: from the
    camera (or a point farther along it, where rays crowd: lattice_start_m) to a subsample of the pixels
    with a return, `hit` where that return is an obstacle point (map_points keeps it) rather than the
    floor. Pixels without a return give no ray: the Kinect returns nothing closer than its minimum range,
    past its maximum, at grazing incidence and off dark or shiny surfaces alike, so such a pixel says
    nothing about what lies along it, even within range."""

    camera_m: np.ndarray     # (3,): the camera, levelled like the points
    origin_m: np.ndarray     # (N,3): where each ray begins (the camera, or farther out along it: lattice_start_m)
    ends_m: np.ndarray       # (N,3)
    hit: np.ndarray          # (N,) bool

    def __post_init__(self):
        for a in (self.camera_m, self.origin_m, self.ends_m, self.hit):
            a.setflags(write=False)


def ray_stride(shape_hw, cam: CameraConfig, grid_cfg) -> tuple[int, int]:
    """(every k-th row, every k-th column) of a frame of `shape_hw` to trace, the nearest whole strides that
    put the rays `grid_cfg.ray_row_spacing_m` apart up and down and `ray_spacing_m` across at the camera's
    maximum range (pixels of the mean angular size, field of view / pixels). The same rays at any frame
    size: every 8th row and 4th column of a 640 x 480 frame, every 4th and 2nd of 320 x 240."""
    H, W = shape_hw
    per_col = math.radians(cam.hfov_deg) / W * cam.max_range_m
    per_row = math.radians(cam.vfov_deg) / H * cam.max_range_m
    return max(1, round(grid_cfg.ray_row_spacing_m / per_row)), max(1, round(grid_cfg.ray_spacing_m / per_col))


def frame_evidence(world_points: np.ndarray, valid: np.ndarray, T_world_camera: np.ndarray, cam: CameraConfig,
                   cfg, grid_cfg) -> tuple[np.ndarray, CameraRays]:
    """A frame's obstacle points (as map_points gives them) and its rays. `world_points` (N,3) are the
    frame's pixels with a return in row-major order, `valid` (H,W) says which pixels those are, and rays go
    to every (k_row, k_col)-th pixel among them (ray_stride) and to those of the last row and column; a
    ray that ends before its lattice start (lattice_start_m) is left out (its point is a hit all the same).
    The camera is levelled with the frame (its height moved by the floor plane's offset under it)."""
    P = np.asarray(world_points, dtype=float)
    idx = np.flatnonzero(valid)
    if len(idx) != len(P):
        raise ValueError(f"frame_evidence: {len(P)} points for {len(idx)} pixels with a return")
    ok = np.all(np.isfinite(P), axis=1)
    k_row, k_col = ray_stride(valid.shape, cam, grid_cfg)
    rows, cols = np.divmod(idx[ok], valid.shape[1])
    # The lattice, and the image's last row and column: the bottom row sees the floor nearest the chair.
    H, W = valid.shape
    traced = ((rows % k_row == 0) | (rows == H - 1)) & ((cols % k_col == 0) | (cols == W - 1))
    P, keep, coef = _obstacle_points(P[ok], T_world_camera, cam, cfg)
    origin = np.array(T_world_camera[:3, 3], dtype=float)
    if coef is not None:
        origin[2] -= coef[2]
    ends = P[traced]
    dist = np.linalg.norm(ends - origin, axis=1)
    start = lattice_start_m(np.where(rows[traced] == H - 1, 0, rows[traced] // k_row),
                            np.where(cols[traced] == W - 1, 0, cols[traced] // k_col), cam.max_range_m)
    far = dist > start
    f = (start / np.maximum(dist, 1e-9))[far, None]
    starts = origin + f * (ends[far] - origin)
    return P[keep], CameraRays(origin, starts, ends[far], keep[traced][far])


def lattice_start_m(i: np.ndarray, j: np.ndarray, max_range_m: float, levels: int = 4) -> np.ndarray:
    """How far from the camera the ray of lattice point (i, j) (its index among the traced rows and columns)
    must begin. Near the camera the rays crowd together (a cell at 1 m is crossed by ~40 of them), so a ray
    on every 2^l-th row and column only, and no coarser lattice, starts where that coarser lattice (2^(l+1))
    grows sparser than the traced spacing, max_range / 2^(l+1); rays on every 2^levels-th start at the
    camera. Every cell the full set crosses is still crossed by rays no farther apart than the traced
    spacing: on the shipped frames 99 % of the cells are seen for 30 % of the samples."""
    def level(k):
        k = np.asarray(k, dtype=np.int64)
        low = k & -k                                   # lowest set bit; 0 for k = 0
        return np.where(k == 0, levels, np.minimum(np.log2(np.maximum(low, 1)).astype(np.int64), levels))
    lv = np.minimum(level(i), level(j))
    return np.where(lv >= levels, 0.0, max_range_m / 2.0 ** (lv + 1))


def merge_percept(grid, percept):
    """The map after one look: exact obstacles from perfect perception (which sees everything), or the
    frame's rays and points (what the rays pass through is cleared, the points are hits; a sensor without
    rays adds its points alone). Returns `grid` itself when the look brought nothing to merge."""
    if percept.obstacle_polygons:
        grid = grid.with_polygons(list(percept.obstacle_polygons))
    if percept.sees_everything and (grid.unknown("low").any() or grid.unknown("high").any()):
        grid = grid.seen_everywhere()
    rays = percept.rays
    if rays is not None:
        pts = percept.obstacle_points if percept.obstacle_points is not None else np.zeros((0, 3))
        grid = grid.with_rays(rays.origin_m, rays.ends_m, rays.hit, points=pts)
    elif percept.obstacle_points is not None:
        grid = grid.with_points(percept.obstacle_points)
    return grid


def _poses_every(poses, reach_m: float, step_m: float) -> list[Pose2D]:
    """`poses` with poses put in between wherever a footprint point within `reach_m` of the base could move
    more than `step_m` from one to the next (linear in x, y and yaw)."""
    P = [p.as_tuple() if isinstance(p, Pose2D) else tuple(map(float, p)) for p in poses]
    out = [Pose2D(*P[0])] if P else []
    for (x0, y0, a0), (x1, y1, a1) in zip(P, P[1:]):
        da = math.remainder(a1 - a0, 2 * math.pi)
        n = max(1, math.ceil((math.hypot(x1 - x0, y1 - y0) + reach_m * abs(da)) / step_m))
        out += [Pose2D(x0 + f * (x1 - x0), y0 + f * (y1 - y0), a0 + f * da) for f in np.arange(1, n + 1) / n]
    return out


def footprint_corners(pose: Pose2D, chair: WheelchairConfig) -> np.ndarray:
    """(4,2) corners of the chair's footprint outline (front_m, rear_m, half_width_m) at `pose`."""
    c, s = math.cos(pose.yaw_rad), math.sin(pose.yaw_rad)
    loc = np.array([[chair.front_m, chair.half_width_m], [-chair.rear_m, chair.half_width_m],
                    [-chair.rear_m, -chair.half_width_m], [chair.front_m, -chair.half_width_m]])
    return np.c_[pose.x_m + c * loc[:, 0] - s * loc[:, 1], pose.y_m + s * loc[:, 0] + c * loc[:, 1]]


def knee_box_corners(location: Pose2D, perception_cfg) -> np.ndarray:
    """(4,2) corners of the knee-space box perception checks at a docking location: `box_width_m` along the
    edge, `box_depth_m` under the table from the edge point, facing the location's yaw."""
    n = location.heading
    t = np.array([-n[1], n[0]])
    p, w, d = location.xy, 0.5 * perception_cfg.box_width_m, perception_cfg.box_depth_m
    return np.array([p + w * t, p - w * t, p - w * t + d * n, p + w * t + d * n])


def floor_space_corners(location: Pose2D, perception_cfg) -> np.ndarray:
    """(4,2) corners of the ADA clear floor space perception checks in front of a docking location:
    `floor_space_width_m` along the edge, `floor_space_length_m` out from the edge point."""
    n = location.heading
    t = np.array([-n[1], n[0]])
    p, w, d = location.xy, 0.5 * perception_cfg.floor_space_width_m, perception_cfg.floor_space_length_m
    return np.array([p + w * t, p - w * t, p - w * t - d * n, p + w * t - d * n])


def known_free_polygons(footprint_poses, chair: WheelchairConfig, candidates, perception_cfg,
                        step_m: float = 0.025) -> tuple:
    """The space known free without a ray, as ((4,2) polygon, layers) pairs for `OccupancyGrid.with_known_free`
    (apply them with `mark_known_free`):

    - the chair's footprint outline at every pose in `footprint_poses` (odometry frame: Pose2D or (x, y, yaw),
      in the order driven), with poses put in between so no footprint point moves more than `step_m` from
      one to the next: the chair and its user have been there, so nothing stands there, in either layer;
    - the knee-space box of every candidate perception saw free (`status == "free"`), LOW only: the camera
      cannot see the floor under a top, and perception's check of that box (floor margin to the 26 in box
      height, the LOW band) is the evidence; the top above it stays in HIGH as seen;
    - the ADA clear floor space in front of every such candidate whose `floor_clear` perception found true,
      both layers: perception checked it from just above the floor to the seated user's head and saw it
      free, and the chair's footprint at the dock pose lies inside it."""
    reach = math.hypot(max(chair.front_m, chair.rear_m), chair.half_width_m)
    out = [(footprint_corners(p, chair), ("low", "high")) for p in _poses_every(list(footprint_poses), reach, step_m)]
    free = [c for c in candidates if c.status == "free"]
    out += [(knee_box_corners(c.location, perception_cfg), ("low",)) for c in free]
    out += [(floor_space_corners(c.location, perception_cfg), ("low", "high")) for c in free if c.floor_clear is True]
    return tuple(out)


def mark_known_free(grid, areas):
    """`grid` with the (polygon, layers) pairs of `known_free_polygons` known free; `grid` itself when none."""
    by_layers: dict = {}
    for poly, layers in areas:
        by_layers.setdefault(tuple(layers), []).append(poly)
    for layers, polys in by_layers.items():
        grid = grid.with_known_free(polys, layers)
    return grid
