"""`perceive`: a depth frame in, docking structures and safe docking locations out (paper, Sec. III).

Stages (each timed in `timings_ms`): validate (checks, working set by stride or subsample) ->
frame (gravity-aligned) -> surfaces (III-A) -> visibility (depth image for ray reasoning) ->
shape (III-B) -> edges (III-C, III-D, edge confirmation) -> objects (III-E.2) -> locations
(III-E box sweep, observation, confidence, clear floor space).

Point-count thresholds are the paper's counts at the Kinect's 640 x 480 and scale with the data:
    eta_eff = eta * (pixels / 307200) * (working points / pixels)
where `pixels` is H * W of an organised cloud (or the number of rows of an unorganised one) and
the last factor is the striding or subsampling applied before reasoning. The same rule scales
every other count (box, floor space, objects, floor plane).
"""

from __future__ import annotations

import math
import time

import numpy as np

from common.errors import InputError
from common.robot import WheelchairConfig
from perception.cloud_io import checked_points
from perception.config import KINECT_PIXELS, PerceptionConfig
from perception.docking import Scales, dock_structure, floor_top_m
from perception.gravity import (GravityFrame, estimate_floor, finite_rows, frame_from_height_pitch, frame_from_pose,
                                row_norms)
from perception.surfaces import find_surfaces
from perception.types import CameraIntrinsics, FrameInfo, PerceptionResult, Refusal
from perception.validate_cloud import SENSOR_MAX_RANGE_M, drop_far_points
from perception.visibility import build_depth_view


# A floor found in the cloud and a camera height given by the user that disagree by more than this
# (a table top is at least tau = 0.71 m above the floor; a floor fit errs by centimetres).
_FLOOR_MISMATCH_M = 0.2


class _Clock:
    def __init__(self):
        self.t0 = self.last = time.perf_counter()
        self.ms: dict[str, float] = {}

    def lap(self, name: str):
        now = time.perf_counter()
        self.ms[name] = self.ms.get(name, 0.0) + 1000.0 * (now - self.last)
        self.last = now

    def done(self) -> dict[str, float]:
        self.ms["total"] = 1000.0 * (time.perf_counter() - self.t0)
        return self.ms


def working_set(pts: np.ndarray, cfg: PerceptionConfig, rng: np.random.Generator):
    """(points (M, 3) finite, pixels each stands for, sensor pixels, grid) after striding/subsampling.
    `grid` is (strided (h, w, 3) cloud with NaN, flat indices of the kept points, stride) for an
    organised cloud, None otherwise."""
    if pts.ndim == 3:
        H, W, _ = pts.shape
        s = max(1, int(round(math.sqrt(H * W / cfg.working_points))))
        g = pts[::s, ::s]
        flat = g.reshape(-1, 3)
        keep = np.flatnonzero(finite_rows(flat))
        return flat[keep].astype(np.float64), float(s * s), H * W, (g, keep, s)
    n_rows = len(pts)
    valid = pts[finite_rows(pts)]
    if len(valid) > cfg.working_points:
        keep = np.sort(rng.choice(len(valid), cfg.working_points, replace=False))
        return valid[keep].astype(np.float64), len(valid) / cfg.working_points, n_rows, None
    return valid.astype(np.float64), 1.0, n_rows, None


def level_mask(P: np.ndarray, grid, cfg: PerceptionConfig) -> np.ndarray | None:
    """Per working point of an organised cloud: is the surface through it level? Its normal comes
    from the points a few image rows and columns away (any of the four pairings that has both),
    and must lie within `max_slope_deg` of the vertical. A wall seen at any angle has both
    neighbours in its own plane, hence a horizontal normal. Only points at table height are
    tested (the others are never candidates); None for unorganised clouds."""
    if grid is None:
        return None
    g, keep, s = grid
    h, w, _ = g.shape
    k = max(1, int(round(cfg.slope_probe_px * (h * s / 480.0) / s)))
    if h <= k or w <= k:
        return None
    test = np.flatnonzero(P[:, 2] >= cfg.min_height_m - cfg.height_tol_m - 0.1)
    slot = np.full(h * w, -1, np.int64)       # grid cell -> working point (-1: no return)
    slot[keep] = np.arange(len(keep))
    at = keep[test]
    row, col = at // w, at % w
    base = P[test]

    def neighbour(dr: int, dc: int):
        r2, c2 = row + dr, col + dc
        inside = (r2 >= 0) & (r2 < h) & (c2 >= 0) & (c2 < w)
        j = slot[np.where(inside, r2 * w + c2, 0)]
        return inside & (j >= 0), P[j] - base

    cos_max = math.cos(math.radians(cfg.max_slope_deg))
    out = np.zeros(len(P), bool)
    rows = [neighbour(-k, 0), neighbour(k, 0)]
    cols = [neighbour(0, -k), neighbour(0, k)]
    for ok_r, dr in rows:
        for ok_c, dc in cols:
            n = np.cross(dr, dc)
            norm = np.sqrt(np.einsum("ij,ij->i", n, n))
            with np.errstate(invalid="ignore", divide="ignore"):
                level = ok_r & ok_c & (np.abs(n[:, 2]) >= cos_max * norm) & (norm > 0)
            out[test] |= level
    return out


def _frame_info(frame: GravityFrame | None) -> FrameInfo:
    if frame is None:
        return FrameInfo("unverified", "camera optical frame (x right, y down, z forward): no gravity frame known",
                         tuple(tuple(r) for r in np.eye(4).tolist()))
    return FrameInfo(frame.source, frame.description, tuple(tuple(r) for r in frame.matrix.tolist()),
                     frame.camera_height_m, frame.camera_pitch_deg)


def _scales(weight: float, n_pixels: int, cfg: PerceptionConfig) -> Scales:
    k = n_pixels / KINECT_PIXELS / weight
    return Scales(weight, cfg.min_points * k, cfg.box_max_points * k, cfg.floor_clear_max_points * k,
                  cfg.object_min_points * k)


def perceive(points: np.ndarray, T_world_camera: np.ndarray | None, config: PerceptionConfig, *,
             camera: CameraIntrinsics | None = None, camera_height_m: float | None = None,
             camera_pitch_deg: float | None = None, rng: np.random.Generator,
             wheelchair: WheelchairConfig | None = None) -> PerceptionResult:
    """Docking structures and safe docking locations in one depth frame.

    points: (H, W, 3) organised or (N, 3), camera optical frame (x right, y down, z forward), NaN = no return.
    T_world_camera: 4x4 optical -> world (z up, floor z = 0) when known. Without it the floor is found
    in the cloud; failing that `camera_height_m` and `camera_pitch_deg` (positive looks down) set the
    frame; failing that the result is a refusal `heights_unverified`. Bad input raises InputError."""
    if not isinstance(rng, np.random.Generator):
        raise TypeError("perceive: rng must be a numpy.random.Generator (seed it for repeatable results)")
    cfg = config
    chair = wheelchair or WheelchairConfig()
    clock = _Clock()
    pts, n_in = checked_points(points, "point cloud", cfg.min_valid_points)
    if (camera_height_m is None) != (camera_pitch_deg is None):
        raise InputError("give both the camera height and the camera pitch, or neither")
    pts, notes = _within_sensor_range(pts, n_in, cfg)
    Pc, weight, n_pixels, grid = working_set(pts, cfg, rng)
    scales = _scales(weight, n_pixels, cfg)
    clock.lap("validate")

    frame = None
    if T_world_camera is not None:
        frame = frame_from_pose(T_world_camera)
    else:
        frame = estimate_floor(Pc, weight, n_pixels, cfg, rng)
        if camera_height_m is not None:
            given = frame_from_height_pitch(float(camera_height_m), float(camera_pitch_deg))
            if frame is None:
                frame = given
            elif abs(frame.camera_height_m - given.camera_height_m) > _FLOOR_MISMATCH_M:
                # The lowest plane in view is not where the user says the floor is: it is a top seen
                # without the floor. The user's numbers win, and the frame says so.
                frame = GravityFrame(given.R, given.t, given.source, given.description + (
                    f"; the plane found {frame.camera_height_m:.2f} m below the camera is not the floor"))
    clock.lap("frame")

    def result(structures=(), candidates=(), refusals=()):
        return PerceptionResult(tuple(structures), tuple(candidates), tuple(refusals) + notes, _frame_info(frame),
                                clock.done(), n_in, len(Pc), scales.min_points)

    if frame is None:
        return result(refusals=[Refusal(
            "heights_unverified",
            "cannot verify surface heights: no camera pose was given and no floor is visible in the cloud; "
            "give the camera height and pitch (--camera-height, --camera-pitch-deg) to perceive tables")])

    P = frame.to_frame(Pc)
    ranges = row_norms(P - frame.t)
    clock.lap("frame")
    patches = find_surfaces(P, ranges, weight, scales.min_points, cfg, rng, level_mask(P, grid, cfg))
    clock.lap("surfaces")
    if not patches:
        return result(refusals=[Refusal(
            "no_table_surface",
            f"no horizontal surface at table height: nothing flat between {cfg.min_height_m:.3f} and "
            f"{cfg.max_height_m:.2f} m above the floor with more than {cfg.min_points} points "
            f"(at 640 x 480; {scales.min_points * weight:.0f} for this cloud)")])

    view = build_depth_view(pts, frame, cfg.depth_block_px, float(ranges.max()), camera)
    clock.lap("visibility")
    structures, candidates, refusals = [], [], []
    for sid, patch in enumerate(patches):
        st, cands, _ = dock_structure(sid, patch, P, ranges, view, scales, cfg, chair, rng, clock.lap)
        structures.append(st)
        candidates.extend(cands)
    blocked = [c for c in candidates if c.floor_clear is False]
    # The chair could not stand in front of these. "keep_free" reports those whose knee space was
    # seen free (with floor_clear false), and those not seen free of which more was seen empty than
    # lies hidden behind something standing beneath the top. The rest have concrete evidence against
    # docking there, little or none for it, and cannot be approached to look: dropped.
    dropped = {"drop": blocked, "keep_free": [c for c in blocked if not _seen_for(c)], "keep": []}[cfg.floor_blocked]
    if dropped:
        candidates = [c for c in candidates if not any(c is d for d in dropped)]
        what = ("free knee space" if cfg.floor_blocked == "drop" else
                "knee space not seen free (and no more of it seen empty than lies hidden behind something "
                "standing beneath the top)")
        refusals.append(Refusal(
            "floor_space_blocked",
            f"{len(dropped)} location(s) with {what} dropped: something stands in the clear floor space "
            f"in front of the edge, below {floor_top_m(chair, cfg):.2f} m, where the chair and its user would be: "
            f"{_where(dropped)} (floor_blocked: keep in the perception config reports them with floor_clear false)",
            tuple(c.location for c in dropped)))
    if view is None:
        refusals.append(Refusal("no_ray_information",
                                "no camera rays could be reconstructed from this cloud: every location is unobserved"))
    if not candidates and not blocked:
        refusals.append(Refusal(
            "no_free_location",
            f"{len(structures)} surface(s) at table height, but no seen edge has a free stretch as wide as "
            f"the box ({cfg.box_width_m:.3f} m) with nothing under it"))
    return result(structures, candidates, refusals)


def _within_sensor_range(pts: np.ndarray, n_valid: int, cfg: PerceptionConfig) -> tuple[np.ndarray, tuple]:
    """Points beyond the sensor's range (validate_cloud.SENSOR_MAX_RANGE_M) are no return of a depth
    camera: they become NaN (no return) and are counted in a `points_out_of_range` refusal, so one
    stray value cannot stretch a voxel grid, a cluster grid or the depth view. InputError when too
    few points are left."""
    pts, n_far = drop_far_points(pts)
    if not n_far:
        return pts, ()
    if n_valid - n_far < cfg.min_valid_points:
        raise InputError(f"point cloud: only {n_valid - n_far} valid points within {SENSOR_MAX_RANGE_M} m of the "
                         f"camera ({n_far} farther dropped); at least {cfg.min_valid_points} are needed")
    return pts, (Refusal("points_out_of_range",
                         f"{n_far} of {n_valid} points lie farther than {SENSOR_MAX_RANGE_M} m from the camera, "
                         "beyond any return of the sensor, and were dropped"),)


def _where(candidates) -> str:
    return "; ".join(f"({c.location.x_m:.2f}, {c.location.y_m:.2f}) heading "
                     f"{math.degrees(c.location.yaw_rad):.0f} deg" for c in candidates)


def _seen_for(c) -> bool:
    """What the camera saw of the box speaks for it: seen free, or more of it seen empty than
    hidden behind something standing beneath the top (whose far side is unseen)."""
    return c.status == "free" or c.hidden_fraction < c.observed_fraction
