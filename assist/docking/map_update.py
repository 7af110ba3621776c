"""A depth frame's points as obstacle evidence for the planner's map: levelled on the floor the
frame saw, and without the floor's own noise."""

from __future__ import annotations

import math

import numpy as np

from common.robot import CameraConfig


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
    near = np.isfinite(P[:, 2]) & (np.abs(P[:, 2]) < band_m)
    if int(near.sum()) < min_points:
        return P, False
    cx, cy = float(camera_xy[0]), float(camera_xy[1])
    A = np.c_[P[near, 0] - cx, P[near, 1] - cy, np.ones(int(near.sum()))]
    z = P[near, 2]
    med = float(np.median(z))
    keep = np.abs(z - med) < 3.0 * 1.4826 * float(np.median(np.abs(z - med))) + 1e-3
    for _ in range(3):
        if int(keep.sum()) < min_points:
            return P, False
        coef = np.linalg.lstsq(A[keep], z[keep], rcond=None)[0]
        r = z - A @ coef
        keep = np.abs(r) < 3.0 * 1.4826 * float(np.median(np.abs(r[keep]))) + 1e-3
    if math.hypot(coef[0], coef[1]) > math.tan(math.radians(max_tilt_deg)) or abs(coef[2]) > max_offset_m:
        return P, False
    out = P.copy()
    out[:, 2] -= coef[0] * (P[:, 0] - cx) + coef[1] * (P[:, 1] - cy) + coef[2]
    return out, True


def floor_noise_height_m(distance_m, cam: CameraConfig, sigmas: float):
    """Height below which a point `distance_m` from the camera may still be floor: `sigmas` times the
    Kinect's axial noise (noise_coeff * z^2) plus half a disparity step (z^2 step / (f b)), turned into
    height by the ray's slope to the floor (camera height / z). Using the distance for the optical
    depth z over-estimates both, so the band is conservative: 4.4 cm at 4 m, 2.2 cm at 2 m."""
    d = np.asarray(distance_m, dtype=float)
    per_m = sigmas * cam.noise_coeff_per_m + cam.disparity_step_px / (2.0 * cam.focal_ir_px * cam.baseline_m)
    return per_m * d * cam.mount_z_m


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
    P = P[np.all(np.isfinite(P), axis=1)]
    if cfg.map_level_on_floor:
        P, _ = level_on_floor(P, T_world_camera[:2, 3], cfg.floor_fit_band_m, cfg.floor_fit_min_points,
                              cfg.floor_fit_max_tilt_deg, cfg.floor_fit_max_offset_m)
    d = np.linalg.norm(P - np.asarray(T_world_camera[:3, 3], dtype=float), axis=1)
    return P[P[:, 2] >= floor_noise_height_m(d, cam, cfg.floor_noise_sigmas)]


def merge_percept(grid, percept):
    """The map after one look: exact obstacles from perfect perception, or the frame's points as
    evidence. Returns `grid` itself when the look brought nothing to merge."""
    if percept.obstacle_polygons:
        grid = grid.with_polygons(list(percept.obstacle_polygons))
    if percept.obstacle_points is not None:
        grid = grid.with_points(percept.obstacle_points)
    return grid

