"""Perception in the loop: the perception stage run on a depth frame in the chair's odometry frame,
behind the one interface the loop uses for any sensor (`perceive(odom, full) -> Percept`)."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from assist.docking.candidate import Candidate
from assist.docking.map_update import CameraRays, frame_evidence
from common.errors import InputError
from common.geometry import Pose2D
from common.robot import CameraConfig, WheelchairConfig
from perception.pipeline import perceive
from perception.types import CameraIntrinsics
from common.camera_mount import camera_pose_world


@dataclass(frozen=True)
class Percept:
    """What one look gave the loop, in the odometry frame: the docking locations, obstacle evidence
    for the map (points, or exact polygons from perfect perception), the table edges the frame
    confirmed (None: perfect perception, which confirms everything) and the time perception took.
    For the map's free space: the frame's rays (assist/docking/map_update.py CameraRays: what they
    pass through is free; None for a sensor without rays), or `sees_everything` (perfect perception:
    what no polygon covers is free)."""

    candidates: tuple
    obstacle_points: np.ndarray | None = None
    obstacle_polygons: tuple = ()
    observed_edges: tuple | None = None
    perception_ms: float | None = None
    rays: CameraRays | None = None
    sees_everything: bool = False


class SensorFault(Exception):
    """The sensor gave nothing usable (empty, all NaN, too sparse or stale): the loop brakes first."""


def frame_fault(frame, now_s: float, cfg) -> str | None:
    """Why a depth frame cannot be used, or None. Too sparse: fewer valid pixels than
    config/episode.yaml `frame_min_valid_fraction`; stale: older than `frame_max_age_s`."""
    n = frame.depth_m.size
    valid = int(np.count_nonzero(np.isfinite(frame.depth_m))) if n else 0
    if n == 0 or valid == 0:
        return "empty frame: no valid depth"
    if valid < cfg.frame_min_valid_fraction * n:
        return f"sparse frame: {valid} of {n} pixels valid (< {cfg.frame_min_valid_fraction:.0%})"
    if now_s - frame.stamp_s > cfg.frame_max_age_s + 1e-9:
        return f"stale frame: {now_s - frame.stamp_s:.2f} s old (> {cfg.frame_max_age_s:g} s)"
    return None


class CameraSensor:
    """The chair's depth camera and the perception pipeline: a full frame, or a reduced one while
    driving (config/episode.yaml monitor_width_px x monitor_height_px)."""

    def __init__(self, world, stack, rng: np.random.Generator):
        self.world, self.stack, self.rng = world, stack, rng

    def perceive(self, odom: Pose2D, full: bool = True) -> Percept:
        cfg, cam = self.stack.episode, self.world.camera_config
        t0 = time.perf_counter()
        frame = self.world.render(self.rng) if full else \
            self.world.render(self.rng, width_px=cfg.monitor_width_px, height_px=cfg.monitor_height_px)
        fault = frame_fault(frame, self.world.sim_time_s, cfg)
        if fault is not None:
            raise SensorFault(fault)
        try:
            result, cands, pts = perceive_in_odometry(frame, odom, cam, self.stack.perception, self.stack.chair, self.rng)
        except InputError as e:
            # A frame perception cannot use is a fault of the sensor in the loop, not bad input.
            raise SensorFault(f"perception refused the frame: {e}") from None
        ms = (time.perf_counter() - t0) * 1e3
        points, rays = frame_evidence(pts, np.isfinite(frame.depth_m), camera_pose_world(odom, cam), cam, cfg,
                                      self.stack.planner.grid)
        return Percept(cands, points, (), observed_segments(result), ms, rays=rays)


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


