"""Scenes load in time linear in their items, and the grid broad phase of the overlap check finds
exactly the overlap (and so the error) that testing all pairs found.

Before: 500 chairs took 73 s to load and 1,000 more than 200 s (all pairs of solids tested).
"""

from __future__ import annotations

import math
import time

import pytest
from hypothesis import given, settings, strategies as st

from common.errors import ConfigError
from sim.scene import load_scene
from sim.scene_overlap import first_overlap
from sim.solids import box_solid, cylinder_solid, solids_intersect

# Measured on this 2-core machine: 2,000 items (500 tables with a chair at each end and a mug)
# load in 1.5-3 s; 10,000 chairs in 4.5 s. The bound is generous for a shared machine.
_LOAD_2000_S = 20.0
# Loading 4 N items against N: 4 if linear, 16 if quadratic. Measured 3.3-4.2.
_MAX_RATIO_4N = 8.0


def dining_hall(n_items: int) -> str:
    """A scene of `n_items` (a multiple of 4): tables 3 m apart in a square grid, each with a chair
    pulled out at either end and a mug on the top, inside four walls. Nothing overlaps."""
    cells = n_items // 4
    side = math.ceil(math.sqrt(cells))
    tables, chairs, objects = [], [], []
    for k in range(cells):
        x, y = 3.0 * (k % side), 3.0 * (k // side)
        tables.append(f"  - {{id: t{k}, x_m: {x}, y_m: {y}, length_m: 1.2, width_m: 0.8}}")
        chairs.append(f"  - {{id: cl{k}, x_m: {x - 0.95}, y_m: {y}, yaw_deg: 0}}")
        chairs.append(f"  - {{id: cr{k}, x_m: {x + 0.95}, y_m: {y}, yaw_deg: 180}}")
        objects.append(f"  - {{id: m{k}, 'on': t{k}, kind: mug, x_m: {x + 0.2}, y_m: {y}, radius_m: 0.04, height_m: 0.1}}")
    far = 3.0 * side                                         # walls 2 m round the grid, open at the corners
    walls = [f"  - {{id: w{i}, x0_m: {a}, y0_m: {b}, x1_m: {c}, y1_m: {d}}}" for i, (a, b, c, d) in
             enumerate([(-1.5, -2, far - 0.5, -2), (far, -1.5, far, far - 0.5), (-1.5, far, far - 0.5, far),
                        (-2, -1.5, -2, far - 0.5)])]
    return "\n".join(["name: dining_hall", "tables:", *tables, "chairs:", *chairs, "objects:", *objects,
                      "walls:", *walls]) + "\n"


def _load_time(tmp_path, n_items: int, repeats: int = 2) -> float:
    p = tmp_path / f"hall_{n_items}.yaml"
    p.write_text(dining_hall(n_items))
    best = math.inf
    for _ in range(repeats):
        t = time.perf_counter()
        sc = load_scene(p)
        best = min(best, time.perf_counter() - t)
    assert len(sc.tables) + len(sc.chairs) + len(sc.objects) == n_items and len(sc.walls) == 4
    return best


def test_a_scene_of_2000_items_loads_in_seconds(tmp_path):
    assert _load_time(tmp_path, 2000, repeats=1) < _LOAD_2000_S


def test_load_time_grows_linearly(tmp_path):
    """The time at 4 N items over the time at N, in one run (best of two each): near 4, not 16."""
    ratio = _load_time(tmp_path, 2000) / _load_time(tmp_path, 500)
    assert ratio < _MAX_RATIO_4N, ratio


def test_an_overlap_deep_in_a_large_scene_is_reported_as_before(tmp_path):
    """Table 350's right-hand chair pushed in so far that its backrest cuts into the top."""
    k, side = 350, math.ceil(math.sqrt(500))
    x = 3.0 * (k % side)
    text = dining_hall(2000).replace(f"{{id: cr{k}, x_m: {x + 0.95},", f"{{id: cr{k}, x_m: {x + 0.3},")
    p = tmp_path / "overlap.yaml"
    p.write_text(text)
    with pytest.raises(ConfigError) as e:
        load_scene(p)
    assert str(e.value) == (f"{p}: tables[{k}]: top of 't{k}' overlaps back of 'cr{k}' (chairs[{2 * k + 1}]); "
                            "move or resize one of them")


def _all_pairs(solids, tol_m=1e-4):
    for i, a in enumerate(solids):
        for j in range(i + 1, len(solids)):
            if a.owner != solids[j].owner and solids_intersect(a, solids[j], tol_m=tol_m):
                return i, j
    return None


@st.composite
def solid_sets(draw):
    """Up to 40 boxes (turned, some long as walls) and cylinders, in a few metres or spread far."""
    spread = draw(st.sampled_from([2.0, 10.0, 1e4]))
    out = []
    for k in range(draw(st.integers(0, 40))):
        owner = f"o{draw(st.integers(0, 15))}"
        x, y = draw(st.floats(-spread, spread)), draw(st.floats(-spread, spread))
        z0, h = draw(st.floats(0.0, 1.0)), draw(st.floats(0.01, 1.0))
        if draw(st.booleans()):
            size = (draw(st.sampled_from([0.03, 0.4, 1.5, 30.0])), draw(st.floats(0.02, 1.0)), h)
            out.append(box_solid(owner, f"p{k}", (x, y, z0 + h / 2), size, draw(st.floats(-math.pi, math.pi))))
        else:
            out.append(cylinder_solid(owner, f"p{k}", (x, y), draw(st.floats(0.01, 2.0)), z0, z0 + h))
    return out


@settings(max_examples=150, deadline=None)
@given(solid_sets())
def test_grid_broad_phase_finds_the_pair_all_pairs_finds(solids):
    assert first_overlap(solids) == _all_pairs(solids)
