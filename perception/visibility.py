"""Ray reasoning on the depth data: was a point in space seen (a camera ray reached it) or not?

A point is observed when the pixel it projects to measured a surface at or beyond it: the ray
went through the point (seen empty) or stopped on it (seen occupied). A nearer measurement means
something hid it; no measurement (NaN, outside the image) means nothing is known. The depth image
is reduced by the minimum over small blocks, so one near return in a block counts as hiding it:
the conservative choice for evidence of free space.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from perception.gravity import GravityFrame, finite_rows
from perception.types import CameraIntrinsics

# Focal length of the virtual pinhole used when an unorganised cloud comes without intrinsics:
# the Kinect's (about 580 px at 640 x 480), so a Kinect-density cloud fills it without holes.
_VIRTUAL_FOCAL_PX = 580.0
_MAX_VIRTUAL_PX = 2048
# A pixel without a return says "nothing here" only for points clearly nearer than the farthest
# return of the frame; near the range limit it may just be too far to measure.
NO_RETURN_RANGE_FRACTION = 0.9


@dataclass(frozen=True, eq=False)
class DepthView:
    intrinsics: CameraIntrinsics
    zbuf: np.ndarray          # (h, w) nearest depth per block of `block` x `block` pixels; NaN = unknown
    block: int
    frame: GravityFrame
    source: str               # "organised", "projected" or "virtual"
    max_range_m: float        # farthest return in the frame
    zfull: np.ndarray | None = None  # (H, W) depth at full resolution (no block reduction)

    def measured(self, P_frame: np.ndarray, with_inside: bool = False, full: bool = False):
        """(sample depth z, measured depth at its pixel) for points in the gravity frame; NaN where unknown.
        With `with_inside`, also whether each point projects into the image. With `full`, the depth of
        the pixel itself rather than the nearest of its block (pixel-exact evidence, not conservative)."""
        Pc = self.frame.to_camera(np.asarray(P_frame, float).reshape(-1, 3))
        z = Pc[:, 2]
        k = self.intrinsics
        out = np.full(len(Pc), np.nan)
        front = z > 1e-3
        with np.errstate(divide="ignore", invalid="ignore"):
            u = np.round(k.fx * Pc[:, 0] / z + k.cx)
            v = np.round(k.fy * Pc[:, 1] / z + k.cy)
        ok = front & (u >= 0) & (v >= 0) & (u < k.width_px) & (v < k.height_px)
        img, b = (self.zfull, 1) if full and self.zfull is not None else (self.zbuf, self.block)
        bu = (u[ok] // b).astype(np.int64)
        bv = (v[ok] // b).astype(np.int64)
        inb = (bu < img.shape[1]) & (bv < img.shape[0])
        vals = np.full(int(ok.sum()), np.nan)
        vals[inb] = img[bv[inb], bu[inb]]
        out[ok] = vals
        return (z, out, ok) if with_inside else (z, out)

    def observed(self, P_frame: np.ndarray, tol_m: np.ndarray | float) -> np.ndarray:
        """True where a ray reached the point (measured depth at or beyond it, within `tol_m`)."""
        z, m = self.measured(P_frame)
        with np.errstate(invalid="ignore"):
            return np.isfinite(m) & (m >= z - tol_m)

    def faded(self, P_frame: np.ndarray, max_incidence_deg: float) -> np.ndarray:
        """Per point (gravity frame): its pixel has no return, and a horizontal surface at the point
        would be seen there at `max_incidence_deg` or more from its normal, where the sensor's returns
        fade (grazing incidence). Such a "no return" proves nothing about whether a top goes on;
        nor does anything else the camera measured. Points outside the image are out of view."""
        z, m, inside = self.measured(P_frame, with_inside=True)
        d = P_frame - self.frame.t
        rng_m = np.sqrt(np.einsum("ij,ij->i", d, d))
        cos_inc = np.abs(d[:, 2]) / np.maximum(rng_m, 1e-9)
        return inside & np.isnan(m) & (cos_inc <= math.cos(math.radians(max_incidence_deg)))


def _block_min(z: np.ndarray, b: int) -> np.ndarray:
    """Nearest depth in each b x b block (NaN only where the whole block is NaN)."""
    if b == 1:
        return z.copy()
    h, w = (z.shape[0] // b) * b, (z.shape[1] // b) * b
    out = z[0:h:b, 0:w:b].copy()
    for i in range(b):
        for j in range(b):
            if i or j:
                np.fmin(out, z[i:h:b, j:w:b], out=out)
    return out


def infer_intrinsics(points: np.ndarray, max_rms_px: float = 0.5) -> CameraIntrinsics | None:
    """Pinhole intrinsics of an organised (H, W, 3) cloud from its own pixels: u = fx x/z + cx per column."""
    H, W, _ = points.shape
    s = max(1, int(math.sqrt(H * W / 5000)))
    sub = points[::s, ::s]
    vv, uu = np.mgrid[0:H:s, 0:W:s]
    ok = finite_rows(sub) & (sub[..., 2] > 1e-3)
    if ok.sum() < 50:
        return None
    ax = sub[..., 0][ok] / sub[..., 2][ok]
    ay = sub[..., 1][ok] / sub[..., 2][ok]
    out = []
    for a, pix in ((ax, uu[ok]), (ay, vv[ok])):
        if np.ptp(a) < 1e-6:
            return None
        A = np.c_[a, np.ones(len(a))]
        (f, c), *_ = np.linalg.lstsq(A, pix.astype(float), rcond=None)
        rms = float(np.sqrt(np.mean((A @ [f, c] - pix) ** 2)))
        if f <= 0 or rms > max_rms_px:
            return None
        out.append((float(f), float(c)))
    return CameraIntrinsics(out[0][0], out[1][0], out[0][1], out[1][1], W, H)


def _zbuffer(Pc: np.ndarray, k: CameraIntrinsics) -> np.ndarray:
    z = Pc[:, 2]
    ok = z > 1e-3
    u = np.round(k.fx * Pc[ok, 0] / z[ok] + k.cx).astype(np.int64)
    v = np.round(k.fy * Pc[ok, 1] / z[ok] + k.cy).astype(np.int64)
    zz = z[ok]
    inside = (u >= 0) & (v >= 0) & (u < k.width_px) & (v < k.height_px)
    buf = np.full(int(k.height_px) * int(k.width_px), np.inf)
    np.minimum.at(buf, v[inside] * int(k.width_px) + u[inside], zz[inside])
    buf[np.isinf(buf)] = np.nan
    return buf.reshape(int(k.height_px), int(k.width_px))


def _virtual_intrinsics(Pc: np.ndarray) -> CameraIntrinsics | None:
    z = Pc[:, 2]
    ok = z > 1e-3
    if ok.sum() < 3:
        return None
    ax, ay = Pc[ok, 0] / z[ok], Pc[ok, 1] / z[ok]
    ax_lo, ax_hi = np.percentile(ax, [0.1, 99.9])
    ay_lo, ay_hi = np.percentile(ay, [0.1, 99.9])
    # No finer than the Kinect, and coarse enough that a sparse cloud still fills it (about two
    # points per pixel), so that holes between points do not read as unknown.
    area = max((ax_hi - ax_lo) * (ay_hi - ay_lo), 1e-6)
    f = min(_VIRTUAL_FOCAL_PX, math.sqrt(ok.sum() / (2.0 * area)))
    span = max(ax_hi - ax_lo, ay_hi - ay_lo) * f
    if span > _MAX_VIRTUAL_PX:
        f *= _MAX_VIRTUAL_PX / span
    W = int(math.ceil((ax_hi - ax_lo) * f)) + 2
    H = int(math.ceil((ay_hi - ay_lo) * f)) + 2
    return CameraIntrinsics(f, f, -ax_lo * f + 0.5, -ay_lo * f + 0.5, max(W, 1), max(H, 1))


def build_depth_view(points_cam: np.ndarray, frame: GravityFrame, block: int, max_range_m: float,
                     camera: CameraIntrinsics | None = None) -> DepthView | None:
    """The depth image behind ray reasoning: the cloud's own pixel grid when it is organised and a
    pinhole (intrinsics inferred from it, else the given ones), else the points re-projected."""
    far = float(max_range_m)
    if points_cam.ndim == 3:
        k = infer_intrinsics(points_cam)
        if k is None and camera is not None and (camera.width_px, camera.height_px) == points_cam.shape[1::-1]:
            k = camera
        if k is not None:
            z = points_cam[..., 2]  # NaN where there was no return
            return DepthView(k, _block_min(z, block), block, frame, "organised", far, z)
    flat = points_cam.reshape(-1, 3)
    flat = flat[finite_rows(flat)]
    if camera is not None:
        z = _zbuffer(flat, camera)
        return DepthView(camera, _block_min(z, block), block, frame, "projected", far, z)
    k = _virtual_intrinsics(flat)
    if k is None:
        return None
    z = _zbuffer(flat, k)
    return DepthView(k, _block_min(z, block), block, frame, "virtual", far, z)
