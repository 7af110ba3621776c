"""III-A: horizontal tops at table height, split into structures, eta scaled to the data."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from perception import synthetic as S
from perception.pipeline import perceive
from tests.perception.conftest import frame


def _structures(parts, cfg, **kw):
    pts, T, k = frame(parts, **kw)
    return perceive(pts, T, cfg, rng=np.random.default_rng(0))


@pytest.mark.parametrize("method", ["vertical_histogram", "ransac"])
def test_two_tables_two_structures_at_their_heights(cfg, method):
    parts = S.rect_table(2.2, -0.8, 1.0, 0.7, height=0.74) + S.rect_table(2.2, 0.8, 1.0, 0.7, height=0.80)
    res = _structures(parts, dataclasses.replace(cfg, surface_method=method))
    heights = sorted(s.height_m for s in res.structures)
    assert len(heights) == 2
    assert heights[0] == pytest.approx(0.74, abs=0.01) and heights[1] == pytest.approx(0.80, abs=0.01)


def test_surfaces_below_tau_or_too_high_are_not_tables(cfg):
    """A chair seat (0.45 m) and a shelf above reach (1.4 m) are horizontal but not docking structures."""
    parts = [S.Box(2.0, 0.0, 1.0, 0.8, 0.42, 0.45), S.Box(2.4, 0.0, 1.2, 0.5, 1.37, 1.40)]
    res = _structures(parts, cfg, cam=(0.0, 0.0, 1.6, 0.0, 20.0))
    assert res.structures == () and res.refusal_codes == ("no_table_surface",)


def test_eta_scales_with_resolution(cfg):
    """The same small top passes eta at 640 x 480 and at 160 x 120: the threshold follows the pixel count."""
    parts = [S.Box(2.3, 0.0, 0.45, 0.35, 0.71, 0.74)]
    # eta_eff = eta * (pixels / 307200) / (pixels per working point): 640 x 480 is strided by 2.
    res = _structures(parts, cfg, size=(640, 480))
    assert len(res.structures) == 1
    assert res.min_points_effective == pytest.approx(cfg.min_points / 4)
    res = _structures(parts, cfg, size=(160, 120))
    assert len(res.structures) == 1
    assert res.min_points_effective == pytest.approx(cfg.min_points * 19200 / 307200)


def test_eta_rejects_a_top_with_too_few_points(cfg):
    """A 20 x 20 cm top far away has fewer than eta points: not a candidate."""
    res = _structures([S.Box(3.0, 0.0, 0.2, 0.2, 0.71, 0.74)], cfg, size=(640, 480))
    assert res.structures == ()
    bigger = dataclasses.replace(cfg, min_points=50)
    assert len(_structures([S.Box(3.0, 0.0, 0.2, 0.2, 0.71, 0.74)], bigger, size=(640, 480)).structures) == 1


def test_a_wall_slice_at_table_height_is_not_a_top(cfg):
    """A wall crossing the table-height band, cut by the image's upper border: no structure."""
    res = _structures([S.Box(2.6, 0.0, 0.1, 4.0, 0.0, 2.5)], cfg, cam=(0.0, 0.0, 1.3, 0.0, 35.0), noise=1.4e-3)
    assert res.structures == ()


def test_unorganised_cloud_gives_the_same_table(cfg):
    pts, T, _ = frame(S.rect_table(2.0, 0.0, 1.2, 0.8))
    flat = pts.reshape(-1, 3)
    res = perceive(flat[np.isfinite(flat).all(axis=1)], T, cfg, rng=np.random.default_rng(0))
    assert len(res.structures) == 1 and res.structures[0].height_m == pytest.approx(0.74, abs=0.005)
