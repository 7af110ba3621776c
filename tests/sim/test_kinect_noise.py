"""The Kinect error model: statistics against the model, quantisation, range, incidence, seeding."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from common.errors import InputError
from sim.kinect_noise import incidence_deg, kinect_noise, quantise_depth
from sim.world import World

finite = dict(allow_nan=False, allow_infinity=False)


def _cam(cam, **kw):
    return dataclasses.replace(cam, **kw)


def _noisy_and_clean(scene, cam, seed=0):
    with World(scene, camera=cam) as w:
        clean = w.render(None, noise=False)
        noisy = w.render(np.random.default_rng(seed))
    both = clean.valid & noisy.valid
    return clean.depth_m.astype(np.float64), noisy.depth_m.astype(np.float64), both


def _lattice_k(z, cam):
    return cam.focal_ir_px * cam.baseline_m / (z * cam.disparity_step_px)


# ----------------------------------------------------------------------------- statistics on a wall
@pytest.mark.parametrize("distance_m", [1.0, 2.0, 3.0])
def test_axial_noise_std_is_k_z_squared(level_cam, wall_ahead, distance_m):
    """Without quantisation the depth error on a fronto-parallel wall has std noise_coeff * z^2 and no bias."""
    cam = _cam(level_cam, disparity_step_px=0.0)
    clean, noisy, both = _noisy_and_clean(wall_ahead(distance_m, cam), cam)
    e = (noisy - clean)[both]
    sigma = cam.noise_coeff_per_m * distance_m ** 2
    assert both.sum() > 0.9 * both.size
    assert abs(e.std() / sigma - 1.0) < 0.02
    assert abs(e.mean()) < 5 * sigma / math.sqrt(e.size)


@pytest.mark.parametrize("distance_m", [1.0, 2.0, 3.0])
def test_full_model_std_adds_quantisation_to_axial_noise(level_cam, wall_ahead, distance_m):
    """With the disparity steps too, the error std is close to sqrt(sigma^2 + step_z^2 / 12)."""
    clean, noisy, both = _noisy_and_clean(wall_ahead(distance_m, level_cam), level_cam)
    e = (noisy - clean)[both]
    step_z = distance_m ** 2 * level_cam.disparity_step_px / (level_cam.focal_ir_px * level_cam.baseline_m)
    expect = math.hypot(level_cam.noise_coeff_per_m * distance_m ** 2, step_z / math.sqrt(12))
    assert abs(e.std() / expect - 1.0) < 0.10
    assert np.allclose(_lattice_k(noisy[both], level_cam), np.round(_lattice_k(noisy[both], level_cam)), atol=1e-3)


def test_quantisation_steps_are_visible_on_the_floor(cam_cfg, empty_scene):
    """Noise off, quantisation on: every depth on the sloping floor is f b / (k step) for whole k, and
    the floor's depths fill a run of consecutive k with steps that widen as z^2."""
    cam = _cam(cam_cfg, noise_coeff_per_m=0.0)
    clean, noisy, both = _noisy_and_clean(empty_scene, cam)
    z = np.unique(noisy[both])
    k = _lattice_k(z, cam)
    assert np.allclose(k, np.round(k), atol=1e-3)
    ks = np.round(k).astype(int)
    assert len(ks) > 20 and set(ks) == set(range(ks.min(), ks.max() + 1))
    gaps = np.diff(z)
    assert gaps[-1] > 4 * gaps[0]  # far steps are much coarser than near ones
    assert np.all(np.abs(noisy[both] - clean[both]) <= np.square(noisy[both]) * cam.disparity_step_px
                  / (cam.focal_ir_px * cam.baseline_m) / 2 * 1.01 + 1e-6)


@settings(max_examples=40, deadline=None)
@given(z=st.floats(0.3, 8.0, **finite))
def test_quantise_depth_snaps_to_the_nearest_disparity(cam_cfg, z):
    q = float(quantise_depth(np.array([[z]]), cam_cfg)[0, 0])
    fb, step = cam_cfg.focal_ir_px * cam_cfg.baseline_m, cam_cfg.disparity_step_px
    assert abs(fb / q - fb / z) <= step / 2 + 1e-9
    assert math.isclose(fb / q / step, round(fb / q / step), abs_tol=1e-6)


# ----------------------------------------------------------------------------- range and incidence
@pytest.mark.parametrize("noise", [False, True])
def test_no_returns_outside_the_range(level_cam, wall_ahead, noise):
    near = wall_ahead(0.5 * level_cam.min_range_m, level_cam)
    far = wall_ahead(level_cam.max_range_m + 1.0, level_cam)
    rng = np.random.default_rng(3)
    with World(near, camera=level_cam) as w:
        assert not w.render(rng, noise=noise).valid.any()  # the wall fills the view and is too close
    with World(far, camera=level_cam) as w:
        f = w.render(rng, noise=noise)
    z = f.depth_m[f.valid]
    assert len(z) > 0  # the floor in front of the wall
    assert z.min() >= level_cam.min_range_m and z.max() <= level_cam.max_range_m
    assert f.world_points()[:, 2].max() < 0.1  # nothing from the wall


def test_grazing_floor_is_dropped_beyond_the_limit(cam_cfg, empty_scene):
    cam = _cam(cam_cfg, grazing_max_deg=70.0)
    with World(empty_scene, camera=cam) as w:
        f = w.render(None, noise=False)
    T, (fx, fy, cx, cy) = f.T_world_camera, f.intrinsics
    # Where each pixel's ray meets the floor, from geometry alone (rows sit at v = row + 1).
    cols, rows = np.meshgrid(np.arange(cam.width_px), np.arange(cam.height_px))
    ray = np.stack([(cols - cx) / fx, (rows + 1 - cy) / fy, np.ones(cols.shape)], -1) @ T[:3, :3].T
    with np.errstate(divide="ignore", invalid="ignore"):
        depth = np.where(ray[..., 2] < 0, -T[2, 3] / ray[..., 2], np.inf)
    true_inc = np.degrees(np.arccos(-ray[..., 2] / np.linalg.norm(ray, axis=-1)))  # ray vs the normal (0, 0, 1)
    in_range = (depth >= cam.min_range_m) & (depth <= cam.max_range_m)
    assert np.all(in_range[f.valid]) and np.all(true_inc[f.valid] <= 70.0 + 0.5)
    assert not f.valid[in_range & (true_inc > 70.5)].any()
    assert f.valid[in_range & (true_inc < 69.5)].all()
    assert (in_range & (true_inc > 70.5)).sum() > 1000  # the limit really cut something


@settings(max_examples=30, deadline=None)
@given(tilt=st.floats(0.0, 85.0, **finite), dist=st.floats(1.0, 3.0, **finite), az=st.floats(-math.pi, math.pi, **finite))
def test_incidence_from_a_depth_image_of_a_plane(cam_cfg, tilt, dist, az):
    """A plane through (0, 0, dist) with normal tilted `tilt` degrees from the optical axis: at the
    image centre the estimated incidence equals the tilt."""
    cam = cam_cfg.at_resolution(64, 48)
    fx, fy, cx, cy = cam.intrinsics
    t = math.radians(tilt)
    n = np.array([math.sin(t) * math.cos(az), math.sin(t) * math.sin(az), -math.cos(t)])
    cols, rows = np.meshgrid(np.arange(64), np.arange(48))
    ray = np.stack([(cols - cx) / fx, (rows + 1 - cy) / fy, np.ones_like(cols, float)], -1)
    z = (n @ [0, 0, dist]) / (ray @ n)  # depth along the optical axis where each ray meets the plane
    z[(z <= 0) | (z > 50)] = np.nan
    inc = incidence_deg(z.astype(np.float32), cam)
    ref = np.degrees(np.arccos(np.abs(ray @ n) / np.linalg.norm(ray, axis=-1)))
    assert abs(inc[24, 32] - ref[24, 32]) < 0.5


# ----------------------------------------------------------------------------- seeding and lateral noise
def test_same_seed_same_cloud_other_seed_other_cloud(table_scene, cam_cfg):
    with World(table_scene, camera=cam_cfg) as w:
        a = w.render(np.random.default_rng(11))
        b = w.render(np.random.default_rng(11))
        c = w.render(np.random.default_rng(12))
    assert np.array_equal(a.points, b.points, equal_nan=True)
    assert not np.array_equal(a.depth_m, c.depth_m, equal_nan=True)
    both = a.valid & c.valid
    assert np.mean(a.depth_m[both] != c.depth_m[both]) > 0.3


def test_lateral_noise_borrows_depths_from_nearby_pixels(cam_cfg):
    cam = _cam(cam_cfg.at_resolution(80, 60), noise_coeff_per_m=0.0, disparity_step_px=0.0, lateral_noise_px=1.0,
               grazing_max_deg=90.0)
    z = np.full((60, 80), 2.0, np.float32)
    z[:, 40:] = 3.0
    out = kinect_noise(z, cam, np.random.default_rng(0))
    assert set(np.unique(out)) <= {np.float32(2.0), np.float32(3.0)}
    assert np.all(out[:, :34] == 2.0) and np.all(out[:, 46:] == 3.0)  # 6 sigma from the edge: untouched
    assert 0 < np.sum(out[:, 36:40] == 3.0) and 0 < np.sum(out[:, 40:44] == 2.0)  # the edge frays both ways


# ----------------------------------------------------------------------------- bad input
@settings(max_examples=25, deadline=None)
@given(a=hnp.arrays(np.float32, hnp.array_shapes(min_dims=0, max_dims=4, max_side=4)))
def test_kinect_noise_rejects_anything_but_a_2d_positive_image(cam_cfg, a):
    ok = a.ndim == 2 and min(a.shape) >= 2 and not np.any(a[np.isfinite(a)] <= 0)
    if ok:
        out = kinect_noise(a, cam_cfg, np.random.default_rng(0))
        assert out.shape == a.shape and out.dtype == np.float32
    else:
        with pytest.raises(InputError, match="kinect_noise"):
            kinect_noise(a, cam_cfg, np.random.default_rng(0))


@pytest.mark.parametrize("bad,what", [(np.ones((4, 4), np.int32), "floating"), (None, "rng")])
def test_kinect_noise_explains_bad_arguments(cam_cfg, bad, what):
    with pytest.raises(InputError, match=what):
        if what == "rng":
            kinect_noise(np.ones((4, 4), np.float32), cam_cfg, bad)
        else:
            kinect_noise(bad, cam_cfg, np.random.default_rng(0))
