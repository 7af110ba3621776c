"""The recorded track of an episode as arrays for pictures: true and odometry poses, plans moved
into the world, signed speed, footprint spacing along the path, phase runs."""

from __future__ import annotations

import numpy as np

from common.geometry import Pose2D, transform_points_2d

FOOTPRINT_SPACING_M = 0.5   # a chair outline every half metre along the driven path


def true_poses(result) -> np.ndarray:
    """(N,3) true poses of the track (empty (0,3) when nothing was recorded)."""
    t = result.track
    return np.array(t.true, float).reshape(-1, 3) if t is not None else np.zeros((0, 3))


def odom_poses(result) -> np.ndarray:
    t = result.track
    return np.array(t.odom, float).reshape(-1, 3) if t is not None else np.zeros((0, 3))


def planned_world(result) -> list[tuple[float, np.ndarray]]:
    """Every plan of the episode as (time planned, (N,3) world poses)."""
    t = result.track
    if t is None:
        return []
    at = list(getattr(t, "planned_at", []))
    out = []
    for i, (_, poses) in enumerate(t.planned):
        P = np.asarray(poses, float).reshape(-1, 3)
        if i < len(at):
            t_s, o2w = at[i]
        else:  # older tracks without the transform: the odometry frame stands in for the world
            t_s, o2w = float("nan"), Pose2D(0.0, 0.0, 0.0)
        xy = transform_points_2d(P[:, :2], *o2w.as_tuple())
        out.append((float(t_s), np.column_stack([xy, P[:, 2] + o2w.yaw_rad])))
    return out


def signed_speeds(result) -> np.ndarray:
    """Forward speed of the true track (m/s, negative when reversing), one per sample."""
    t = result.track
    P = true_poses(result)
    if len(P) < 2:
        return np.zeros(len(P))
    ts = np.asarray(t.t_s, float)
    d = np.diff(P[:, :2], axis=0)
    fwd = np.cos(P[:-1, 2]) * d[:, 0] + np.sin(P[:-1, 2]) * d[:, 1]
    v = fwd / np.maximum(np.diff(ts), 1e-9)
    return np.concatenate([[v[0]], v])


def footprint_indices(P: np.ndarray, spacing_m: float = FOOTPRINT_SPACING_M) -> list[int]:
    """Indices of poses about `spacing_m` apart along the path (the first included)."""
    if len(P) == 0:
        return []
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(P[:, :2], axis=0).T))])
    out, next_s = [], 0.0
    for i, si in enumerate(s):
        if si >= next_s:
            out.append(i)
            next_s = si + spacing_m
    return out


def phase_runs(result) -> list[tuple[str, float, float]]:
    """Contiguous runs of the driver's phase as (phase, t0, t1)."""
    t = result.track
    if t is None or not t.t_s:
        return []
    dt = float(np.median(np.diff(t.t_s))) if len(t.t_s) > 1 else 0.1
    runs, start = [], 0
    for i in range(1, len(t.phase) + 1):
        if i == len(t.phase) or t.phase[i] != t.phase[start]:
            runs.append((t.phase[start], t.t_s[start] - dt, t.t_s[i - 1]))
            start = i
    return runs


def split_by_gear(P: np.ndarray) -> list[tuple[bool, np.ndarray]]:
    """The path cut into runs driven forward (True) or in reverse (False)."""
    if len(P) < 2:
        return [(True, P)]
    d = np.diff(P[:, :2], axis=0)
    fwd = np.cos(P[:-1, 2]) * d[:, 0] + np.sin(P[:-1, 2]) * d[:, 1] >= -1e-4
    runs, start = [], 0
    for i in range(1, len(fwd) + 1):
        if i == len(fwd) or fwd[i] != fwd[start]:
            runs.append((bool(fwd[start]), P[start:i + 1]))
            start = i
    return runs


def start_pose(result) -> np.ndarray | None:
    plans = planned_world(result)
    if plans:
        return plans[0][1][0]
    P = true_poses(result)
    return P[0] if len(P) else None
