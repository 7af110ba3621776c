"""Depth frames of known geometry, ray-cast in numpy: the ground truth for perception's tests and
benchmark (boxes turned about z, upright cylinders, the floor), seen through a pinhole camera with
occlusion, optional Kinect-like noise (sigma = k z^2) and a range limit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from perception.gravity import OPTICAL_TO_BODY
from perception.types import CameraIntrinsics


@dataclass(frozen=True)
class Box:
    """A box of size (lx, ly) centred at (x, y), turned by yaw about z, from z0 up to z1."""

    x: float
    y: float
    lx: float
    ly: float
    z0: float
    z1: float
    yaw: float = 0.0


@dataclass(frozen=True)
class Cylinder:
    x: float
    y: float
    radius: float
    z0: float
    z1: float


def kinect_intrinsics(width_px: int = 640, height_px: int = 480) -> CameraIntrinsics:
    fx = (width_px / 2) / math.tan(math.radians(57.0) / 2)
    fy = (height_px / 2) / math.tan(math.radians(43.0) / 2)
    return CameraIntrinsics(fx, fy, width_px / 2, height_px / 2, width_px, height_px)


def camera_pose(x: float, y: float, height: float, yaw: float, pitch_deg: float) -> np.ndarray:
    """T_world_camera (optical frame) for a camera at (x, y, height) heading `yaw`, pitched down by pitch_deg."""
    p = math.radians(pitch_deg)
    Ry = np.array([[math.cos(p), 0, math.sin(p)], [0, 1, 0], [-math.sin(p), 0, math.cos(p)]])
    c, s = math.cos(yaw), math.sin(yaw)
    Rz = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    T = np.eye(4)
    T[:3, :3] = Rz @ Ry @ OPTICAL_TO_BODY
    T[:3, 3] = (x, y, height)
    return T


def rect_table(x: float, y: float, length: float, width: float, height: float = 0.74, yaw: float = 0.0,
               thickness: float = 0.03, leg: float = 0.05, inset: float = 0.03) -> list:
    """Top plus four square legs (local x along `length`)."""
    parts = [Box(x, y, length, width, height - thickness, height, yaw)]
    if leg > 0:
        c, s = math.cos(yaw), math.sin(yaw)
        for sx in (-1, 1):
            for sy in (-1, 1):
                lx = sx * (length / 2 - inset - leg / 2)
                ly = sy * (width / 2 - inset - leg / 2)
                parts.append(Box(x + c * lx - s * ly, y + s * lx + c * ly, leg, leg, 0.0, height - thickness, yaw))
    return parts


def round_table(x: float, y: float, radius: float, height: float = 0.74, thickness: float = 0.03,
                pedestal: float = 0.06) -> list:
    return [Cylinder(x, y, radius, height - thickness, height), Cylinder(x, y, pedestal, 0.0, height - thickness)]


def _hit_box(o, d, b: Box):
    c, s = math.cos(-b.yaw), math.sin(-b.yaw)
    ox, oy = c * (o[0] - b.x) - s * (o[1] - b.y), s * (o[0] - b.x) + c * (o[1] - b.y)
    dx, dy = c * d[:, 0] - s * d[:, 1], s * d[:, 0] + c * d[:, 1]
    lo = np.array([-b.lx / 2, -b.ly / 2, b.z0])
    hi = np.array([b.lx / 2, b.ly / 2, b.z1])
    org = np.array([ox, oy, o[2]])
    D = np.stack([dx, dy, d[:, 2]], axis=1)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):  # rays parallel to a face: +-inf
        t1 = (lo - org) / D
        t2 = (hi - org) / D
    tmin = np.nanmax(np.minimum(t1, t2), axis=1)
    tmax = np.nanmin(np.maximum(t1, t2), axis=1)
    hit = (tmax >= tmin) & (tmax > 0)
    return np.where(hit, np.where(tmin > 0, tmin, np.inf), np.inf)


def _hit_cylinder(o, d, cy: Cylinder):
    ox, oy = o[0] - cy.x, o[1] - cy.y
    a = d[:, 0] ** 2 + d[:, 1] ** 2
    b = 2 * (ox * d[:, 0] + oy * d[:, 1])
    c = ox * ox + oy * oy - cy.radius ** 2
    disc = b * b - 4 * a * c
    t = np.full(len(d), np.inf)
    with np.errstate(divide="ignore", invalid="ignore"):
        sq = np.sqrt(np.maximum(disc, 0))
        t_side = (-b - sq) / (2 * a)
        z = o[2] + t_side * d[:, 2]
        side = (disc >= 0) & (t_side > 0) & (z >= cy.z0) & (z <= cy.z1)
        t = np.where(side, t_side, t)
        for zc in (cy.z0, cy.z1):
            tc = (zc - o[2]) / d[:, 2]
            px, py = ox + tc * d[:, 0], oy + tc * d[:, 1]
            cap = (tc > 0) & (px * px + py * py <= cy.radius ** 2)
            t = np.where(cap & (tc < t), tc, t)
    return t


def _normals(parts: list, P: np.ndarray, which: np.ndarray) -> np.ndarray:
    """Unit surface normals (N, 3) at world hit points P; which[i] = index of the hit part, -1 floor."""
    nrm = np.zeros_like(P)
    nrm[:, 2] = 1.0
    for k, part in enumerate(parts):
        sel = np.flatnonzero(which == k)
        if len(sel) == 0:
            continue
        q = P[sel]
        if isinstance(part, Box):
            c, s = math.cos(-part.yaw), math.sin(-part.yaw)
            lx = c * (q[:, 0] - part.x) - s * (q[:, 1] - part.y)
            ly = s * (q[:, 0] - part.x) + c * (q[:, 1] - part.y)
            gaps = np.stack([np.abs(lx - part.lx / 2), np.abs(lx + part.lx / 2), np.abs(ly - part.ly / 2),
                             np.abs(ly + part.ly / 2), np.abs(q[:, 2] - part.z1), np.abs(q[:, 2] - part.z0)], axis=1)
            face = gaps.argmin(axis=1)
            local = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], float)[face]
            cy, sy = math.cos(part.yaw), math.sin(part.yaw)
            nrm[sel] = np.c_[cy * local[:, 0] - sy * local[:, 1], sy * local[:, 0] + cy * local[:, 1], local[:, 2]]
        else:
            dx, dy = q[:, 0] - part.x, q[:, 1] - part.y
            rad = np.maximum(np.hypot(dx, dy), 1e-12)
            side = np.minimum(np.abs(q[:, 2] - part.z1), np.abs(q[:, 2] - part.z0)) > np.abs(rad - part.radius)
            cap = np.where(np.abs(q[:, 2] - part.z1) < np.abs(q[:, 2] - part.z0), 1.0, -1.0)
            nrm[sel] = np.where(side[:, None], np.c_[dx / rad, dy / rad, np.zeros(len(q))], np.c_[np.zeros((len(q), 2)), cap])
    return nrm


def render(parts: list, T_world_camera: np.ndarray, k: CameraIntrinsics, *, floor: bool = True,
           max_range_m: float = 4.5, noise_coeff_per_m: float = 0.0, rng: np.random.Generator | None = None,
           grazing_max_deg: float | None = None) -> np.ndarray:
    """Organised (H, W, 3) cloud in the camera optical frame, NaN where no surface lies within range.
    With `grazing_max_deg`, no return where the ray meets the surface further than that from its
    normal (a depth sensor loses surfaces at grazing incidence)."""
    H, W = int(k.height_px), int(k.width_px)
    v, u = np.mgrid[0:H, 0:W].astype(float)
    rays = np.stack([(u - k.cx) / k.fx, (v - k.cy) / k.fy, np.ones_like(u)], axis=-1).reshape(-1, 3)
    R, o = T_world_camera[:3, :3], T_world_camera[:3, 3]
    d = rays @ R.T
    t = np.full(len(d), np.inf)
    which = np.full(len(d), -1)
    if floor:
        with np.errstate(divide="ignore", invalid="ignore"):
            tf = -o[2] / d[:, 2]
        t = np.where((tf > 0) & np.isfinite(tf), tf, t)
    for i, p in enumerate(parts):
        tp = _hit_box(o, d, p) if isinstance(p, Box) else _hit_cylinder(o, d, p)
        which = np.where(tp < t, i, which)
        t = np.minimum(t, tp)
    with np.errstate(invalid="ignore"):
        pts = rays * t[:, None]  # optical frame: z = t because rays have z = 1
    if grazing_max_deg is not None:
        hit = np.isfinite(t)
        nrm = _normals(parts, o + d[hit] * t[hit, None], which[hit])
        cos_inc = np.abs(np.einsum("ij,ij->i", nrm, d[hit])) / np.linalg.norm(d[hit], axis=1)
        lost = np.flatnonzero(hit)[cos_inc < math.cos(math.radians(grazing_max_deg))]
        pts[lost] = np.nan
    if noise_coeff_per_m > 0:
        if rng is None:
            raise ValueError("render: noise needs an rng")
        z = pts[:, 2]
        zn = z + rng.normal(0.0, 1.0, len(z)) * noise_coeff_per_m * np.where(np.isfinite(z), z, 0) ** 2
        with np.errstate(invalid="ignore"):
            pts = rays * zn[:, None]
    pts[~(np.linalg.norm(pts, axis=1) <= max_range_m)] = np.nan
    return pts.reshape(H, W, 3)
