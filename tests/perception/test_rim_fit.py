"""III-D refined: a round top's circle fitted where rays show its rim, the rest as lower bounds."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from perception import synthetic as S
from perception.config import load_perception_config
from perception.gravity import frame_from_pose, row_norms
from perception.pipeline import level_mask, perceive, working_set, _scales
from perception.rim_fit import arc_span_deg, fit_circle_bounded, rim_evidence
from perception.shape import classify
from perception.surfaces import find_surfaces
from perception.visibility import build_depth_view

CFG = load_perception_config()
K = S.kinect_intrinsics(640, 480)
# A 1.8 m round table with its rim 1.8 m in front of a mast camera (1.3 m, 30 deg down), as in the
# Table II scene "Circular table - 3 chairs". A circle fitted to its whole outline errs by 0.8-1.3 cm.
CENTRE, RADIUS = np.array([2.7, 0.0]), 0.9


def _oblique(seed: int, yaw_deg: float = 0.0):
    T = S.camera_pose(0.0, 0.0, 1.3, math.radians(yaw_deg), 30.0)
    parts = S.round_table(*CENTRE, RADIUS, height=0.74, thickness=0.03, pedestal=0.06)
    pts = S.render(parts, T, K, noise_coeff_per_m=1.4e-3, rng=np.random.default_rng(seed), grazing_max_deg=80.0)
    return pts, T


@pytest.mark.parametrize("seed,yaw_deg", [(0, 0.0), (1, 0.0), (2, 8.0), (3, -8.0)])
def test_obliquely_seen_round_table_centre_and_radius_within_1cm(cfg, seed, yaw_deg):
    """The far rim never returns (grazing incidence beyond 80 deg): the top seen ends well short of
    it. The circle is still within 1 cm in centre and radius."""
    pts, T = _oblique(seed, yaw_deg)
    W = pts.reshape(-1, 3)
    W = W[np.isfinite(W).all(axis=1)] @ T[:3, :3].T + T[:3, 3]
    top = W[W[:, 2] > 0.72]
    assert top[:, 0].max() < CENTRE[0] + RADIUS - 0.05          # the far rim is not in the data
    s, = perceive(pts, T, cfg, rng=np.random.default_rng(seed)).structures
    assert s.shape == "circular"
    assert np.linalg.norm(np.array(s.center_xy) - CENTRE) < 0.01
    assert s.radius_m == pytest.approx(RADIUS, abs=0.01)


def test_rim_evidence_excludes_the_outline_where_the_top_faded_out():
    """Hull vertices on the far chord (the top lost at grazing incidence) are not rim; those on the
    near arc, with the floor seen past them, are."""
    pts, T = _oblique(0)
    rng = np.random.default_rng(0)
    Pc, w, n_px, grid = working_set(pts, CFG, rng)
    frame = frame_from_pose(T)
    P = frame.to_frame(Pc)
    r = row_norms(P - frame.t)
    patch, = find_surfaces(P, r, w, _scales(w, n_px, CFG).min_points, CFG, rng, level_mask(P, grid, CFG))
    view = build_depth_view(pts, frame, CFG.depth_block_px, float(r.max()), K)
    hull = classify(P[patch.index, :2], CFG, rng).hull
    ev = rim_evidence(hull, CENTRE, patch.height_m, view, CFG)
    depth_in = RADIUS - np.linalg.norm(hull - CENTRE, axis=1)
    ahead = hull[:, 0] > CENTRE[0] + 0.3                       # the far part, facing away from the camera
    assert ahead.any() and not ev[ahead & (depth_in > 0.03)].any()
    near = hull[:, 0] < CENTRE[0] - 0.5
    assert near.any() and ev[near].mean() > 0.5
    assert arc_span_deg(hull[ev], CENTRE) >= CFG.rim_min_arc_deg
    assert not rim_evidence(hull, CENTRE, patch.height_m, None, CFG).any()


@settings(max_examples=40, deadline=None)
@given(st.floats(0.4, 1.2), st.floats(-2, 2), st.floats(-2, 2), st.floats(60.0, 200.0), st.floats(-math.pi, math.pi),
       st.floats(0.0, 0.06), st.integers(0, 10_000))
def test_bounded_fit_keeps_the_seen_top_inside(r, x, y, arc_deg, start, shrink, seed):
    """Rim points on an arc (a few mm of noise) fix the circle; points elsewhere, up to 6 cm inside,
    are lower bounds: the fitted circle holds every one of them, and from a quarter turn of rim on
    it stays within 2 cm of the true one."""
    rng = np.random.default_rng(seed)
    a = start + np.radians(arc_deg) * rng.uniform(0, 1, 40)
    rim = np.c_[x + r * np.cos(a), y + r * np.sin(a)] + rng.normal(0, 0.002, (40, 2))
    b = start + np.radians(arc_deg) + rng.uniform(0, 2 * math.pi - np.radians(arc_deg), 30)
    rb = r - rng.uniform(0, shrink, 30)
    bounds = np.c_[x + rb * np.cos(b), y + rb * np.sin(b)]
    # start from a deliberately poor guess: shifted and shrunk
    c, rr = fit_circle_bounded(rim, bounds, np.array([x, y]) + 0.03, r - 0.03)
    assert np.all(np.linalg.norm(bounds - c, axis=1) <= rr + 1e-9)
    if arc_deg >= 90.0:
        assert np.linalg.norm(c - (x, y)) < 0.02 and rr == pytest.approx(r, abs=0.02)


def test_arc_span():
    c = np.zeros(2)
    pts = np.c_[np.cos(np.radians([350.0, 10.0, 40.0])), np.sin(np.radians([350.0, 10.0, 40.0]))]
    assert arc_span_deg(pts, c) == pytest.approx(50.0)
    assert arc_span_deg(pts[:1], c) == 0.0
