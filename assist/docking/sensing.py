"""Perception in the loop: run the perception stage on a simulated frame in the chair's odometry
frame, or stand in the exact ground truth for it (perfect perception, for comparison).

Everything the chair knows is expressed in its odometry frame: the camera pose handed to
perception comes from the chair's own pose estimate, so a docking location re-perceived from
close by is correct relative to the chair even after odometry has drifted.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from common.geometry import Pose2D
from common.robot import CameraConfig, WheelchairConfig
from perception.pipeline import perceive
from perception.types import CameraIntrinsics
from sim.camera import camera_pose_world


@dataclass(frozen=True)
class Candidate:
    """A docking location as the episode sees it (odometry frame)."""

    key: str                 # stable label for reports: "<structure>.<k>"
    structure_id: str
    location: Pose2D
    dock_pose: Pose2D
    staging_pose: Pose2D
    status: str              # free / unobserved
    confidence: float
    method: str
    floor_clear: bool | None = None   # ADA clear floor space in front seen free (None: not checked)
    # The free stretches of its straight table edge in this frame, as segments ((x0, y0), (x1, y1))
    # of box-centre positions: every point on them is the centre of a box perception saw free
    # (assist/docking/location_memory.py). Empty for a round top and for the ground truth.
    free_stretch: tuple = ()
    # (lo, hi): how far its table's top reaches along the edge from the location, as perceived
    # (positive to the left of the approach): the straight edge's ends, or a round top's radius to
    # each side. Empty for the ground truth.
    edge_span_m: tuple = ()


def odom_to_world(odom: Pose2D, true: Pose2D) -> Pose2D:
    """The transform taking odometry-frame poses to the world at this instant."""
    return true.compose(odom.inverse())


def intrinsics_of(frame, cam: CameraConfig) -> CameraIntrinsics:
    H, W = frame.depth_m.shape
    fx, fy, cx, cy = frame.intrinsics
    return CameraIntrinsics(fx, fy, cx, cy, W, H)


def perceive_in_odometry(frame, odom: Pose2D, cam: CameraConfig, pcfg, chair: WheelchairConfig,
                         rng: np.random.Generator):
    """(PerceptionResult, candidates, world points (N,3)) with everything in the odometry frame.
    `observed_segments(result)` gives the table edges the frame confirmed."""
    T = camera_pose_world(odom, cam)
    result = perceive(frame.points, T, pcfg, camera=intrinsics_of(frame, cam), rng=rng, wheelchair=chair)
    stretches = {(s.id, e.index): free_segments(e) for s in result.structures for e in s.edges}
    edges = {(s.id, e.index): (s, e) for s in result.structures for e in s.edges}
    cands = tuple(Candidate(f"s{c.structure_id}.{i}", str(c.structure_id), c.location, c.dock_pose, c.staging_pose,
                            c.status, c.confidence, c.method, c.floor_clear,
                            stretches.get((c.structure_id, c.edge_index), ()),
                            edge_span(c.location, *edges[(c.structure_id, c.edge_index)])
                            if (c.structure_id, c.edge_index) in edges else ())
                  for i, c in enumerate(result.candidates))
    P = frame.camera_points()
    return result, cands, P @ T[:3, :3].T + T[:3, 3]


def observed_segments(result, step_m: float = 0.05) -> tuple:
    """The table edges this frame confirmed (`Edge.observed_intervals`), as straight segments
    ((x0, y0), (x1, y1)); arcs of a round top are split into chords of about `step_m`."""
    out = []
    for s in result.structures:
        for e in s.edges:
            for a, b in e.observed_intervals:
                if e.kind == "circle":
                    if s.center_xy is None or not s.radius_m:
                        continue
                    th = np.linspace(a, b, max(2, int(math.ceil((b - a) / step_m)) + 1)) / s.radius_m
                    pts = np.c_[s.center_xy[0] + s.radius_m * np.cos(th), s.center_xy[1] + s.radius_m * np.sin(th)]
                elif e.length_m > 0:
                    p0, p1 = np.asarray(e.start_xy, float), np.asarray(e.end_xy, float)
                    u = (p1 - p0) / e.length_m
                    pts = np.array([p0 + a * u, p0 + b * u])
                else:
                    continue
                out += [(tuple(map(float, q0)), tuple(map(float, q1))) for q0, q1 in zip(pts[:-1], pts[1:])]
    return tuple(out)


def edge_span(location: Pose2D, structure, edge) -> tuple:
    """(lo, hi) of the top along `location`'s edge: its straight edge's ends, or a round top's
    radius, as offsets to the left of the approach."""
    if edge.kind == "circle":
        r = float(structure.radius_m or 0.0)
        return (-r, r) if r > 0 else ()
    h = location.heading
    left = np.array([-h[1], h[0]])
    ends = [float((np.asarray(p, float) - location.xy) @ left) for p in (edge.start_xy, edge.end_xy)]
    return (min(ends), max(ends))


def free_segments(edge) -> tuple:
    """A straight edge's free box-centre stretches (arc length from its start) as segments."""
    if edge.kind != "line" or edge.length_m <= 0:
        return ()
    a, b = np.asarray(edge.start_xy, float), np.asarray(edge.end_xy, float)
    u = (b - a) / edge.length_m
    return tuple((tuple(map(float, a + s0 * u)), tuple(map(float, a + s1 * u))) for s0, s1 in edge.free_intervals)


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


def oracle_candidates(truth, odom: Pose2D, true: Pose2D) -> tuple[Candidate, ...]:
    """The ground-truth seats, expressed in the odometry frame."""
    w2o = odom_to_world(odom, true).inverse()
    return tuple(Candidate(s.id, s.structure_id, w2o.compose(s.location), w2o.compose(s.dock), w2o.compose(s.staging),
                           "free", 1.0, "oracle", s.floor_clear) for s in truth.seats if s.dock_free)


def nearest(items, target: Pose2D, max_dist_m: float, max_heading_rad: float, location_of=lambda c: c.location):
    """The item whose location is nearest to `target` within the distance and heading gates, or None.
    Matches a fresh detection to the chosen one, and a perceived location to its oracle seat."""
    best, best_d = None, max_dist_m
    for c in items:
        loc = location_of(c)
        d = math.hypot(loc.x_m - target.x_m, loc.y_m - target.y_m)
        dh = abs(math.remainder(loc.yaw_rad - target.yaw_rad, 2 * math.pi))
        if d <= best_d and dh <= max_heading_rad:
            best, best_d = c, d
    return best
