import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from common.errors import InputError
from common.geometry import oriented_box_corners, polygons_overlap
from planning.config import GridConfig
from planning.occupancy import ObstaclePolygon, OccupancyGrid, bounds_around, cells_overlapping_polygon
from planning_helpers import box, grid_of

CFG = GridConfig()


def test_grid_shape_and_cell_centres():
    g = OccupancyGrid.empty((1.0, -2.0, 3.0, 0.5), CFG)
    assert (g.rows, g.cols) == (100, 80)
    assert g.bounds == pytest.approx((1.0, -2.0, 3.0, 0.5))
    assert g.cell_center(0, 0) == pytest.approx((1.0125, -1.9875))
    assert not g.occupied("low").any() and not g.occupied("high").any()


def test_grid_aligned_box_fills_exactly_its_cells():
    g = grid_of([box(2.0, 2.0, 0.5, 0.25, z1=0.5)])   # x 1.75..2.25, y 1.875..2.125
    occ = g.occupied("low")
    assert occ.sum() == 20 * 10
    ii, jj = np.nonzero(occ)
    assert (jj.min(), jj.max(), ii.min(), ii.max()) == (70, 89, 75, 84)
    assert not g.occupied("high").any()


@settings(max_examples=40, deadline=None)
@given(cx=st.floats(0.5, 3.5), cy=st.floats(0.5, 3.5), length=st.floats(0.01, 1.0), width=st.floats(0.01, 1.0),
       yaw=st.floats(-math.pi, math.pi))
def test_rasterised_cells_are_exactly_the_cells_sharing_area(cx, cy, length, width, yaw):
    poly = oriented_box_corners((cx, cy), yaw, length, width)
    res = 0.05
    ii, jj = cells_overlapping_polygon(poly, 0.0, 0.0, res, 80, 80)
    got = set(zip(ii.tolist(), jj.tolist()))
    i0, i1 = int((poly[:, 1].min()) / res) - 1, int(poly[:, 1].max() / res) + 1
    j0, j1 = int((poly[:, 0].min()) / res) - 1, int(poly[:, 0].max() / res) + 1
    for i in range(max(0, i0), min(80, i1 + 1)):
        for j in range(max(0, j0), min(80, j1 + 1)):
            sq = oriented_box_corners(((j + 0.5) * res, (i + 0.5) * res), 0.0, res, res)
            # shares area with margin: a definite overlap must be in, a definite separation must be out
            if polygons_overlap(poly, sq, tol_m=1e-6):
                assert (i, j) in got
            if not polygons_overlap(poly, sq, tol_m=-1e-6):
                assert (i, j) not in got


def test_polygon_layers_follow_height_bands():
    top = box(2.0, 2.0, 1.0, 0.6, z0=0.71, z1=0.74, label="top")       # table top: HIGH only
    leg = box(3.0, 3.0, 0.05, 0.05, z0=0.0, z1=0.71, label="leg")      # reaches into both bands
    rug = box(5.0, 5.0, 1.0, 1.0, z0=0.0, z1=0.02, label="rug")        # below floor clearance: nowhere
    lamp = box(6.0, 6.0, 0.3, 0.3, z0=1.8, z1=2.0, label="lamp")       # above head height: nowhere
    g = grid_of([top, leg, rug, lamp])
    lo, hi = g.occupied("low"), g.occupied("high")
    i, j = int(2.0 / 0.025), int(2.0 / 0.025)
    assert hi[i, j] and not lo[i, j] and g.label_at("high", i, j) == "top"
    i, j = int(3.0 / 0.025), int(3.0 / 0.025)
    assert lo[i, j] and hi[i, j] and g.label_at("low", i, j) == "leg"
    assert not lo[int(5 / 0.025), int(5 / 0.025)] and not hi[int(5 / 0.025), int(5 / 0.025)]
    assert not hi[int(6 / 0.025), int(6 / 0.025)]


def test_points_go_to_layers_by_height_and_need_min_points():
    g = OccupancyGrid.empty((0, 0, 2, 2), CFG)
    pts = np.array([[0.51, 0.51, 0.01],    # floor
                    [0.51, 0.51, 0.30],    # LOW
                    [1.01, 1.01, 0.80],    # HIGH
                    [1.01, 1.01, 0.85],    # HIGH, same cell
                    [1.51, 1.51, 2.00],    # above head height
                    [5.00, 5.00, 0.30]])   # outside the grid
    g1 = g.with_points(pts)
    assert g1.points_used == 3 and g1.points_outside == 1
    assert not g1.occupied("low").any()                # 1 point < min_points_per_cell = 2
    assert g1.occupied("high")[40, 40] and g1.occupied("high").sum() == 1
    g2 = g1.with_points(pts)                           # a second frame sees the LOW point again
    assert g2.occupied("low")[20, 20] and g2.occupied("low").sum() == 1
    assert g2.points_used == 6
    assert not g.occupied("high").any()                # the original is unchanged (grids are values)


def test_decay_fades_old_evidence():
    g = OccupancyGrid.from_points(np.array([[0.5, 0.5, 0.3]] * 3), (0, 0, 1, 1), CFG)
    assert g.occupied("low").sum() == 1
    assert g.decayed(0.5).occupied("low").sum() == 0   # 1.5 < 2
    with pytest.raises(InputError):
        g.decayed(0.0)


def test_bad_inputs_say_what_is_wrong():
    g = OccupancyGrid.empty((0, 0, 1, 1), CFG)
    with pytest.raises(InputError, match=r"\(N,3\)"):
        g.with_points(np.zeros((4, 2)))
    with pytest.raises(InputError, match="NaN"):
        g.with_points(np.array([[0.1, 0.1, np.nan]]))
    with pytest.raises(InputError, match="x_max > x_min"):
        OccupancyGrid.empty((1, 0, 0, 1), CFG)
    with pytest.raises(InputError, match="max_cells"):
        OccupancyGrid.empty((0, 0, 1000, 1000), CFG)
    with pytest.raises(InputError, match="convex"):
        ObstaclePolygon(np.array([[0, 0], [2, 0], [1, 0.2], [2, 2], [0, 2]]), 0.0, 1.0)
    with pytest.raises(InputError, match="no area"):
        ObstaclePolygon(np.array([[0, 0], [1, 1], [2, 2]]), 0.0, 1.0)
    with pytest.raises(InputError, match="z_max_m"):
        ObstaclePolygon(np.array([[0, 0], [1, 0], [1, 1]]), 1.0, 0.5)
    with pytest.raises(InputError, match="ObstaclePolygon"):
        g.with_polygons([np.zeros((3, 2))])
    with pytest.raises(InputError):
        bounds_around(np.zeros((0, 2)), 1.0)


def test_bounds_around_adds_margin():
    assert bounds_around([(0, 0), (2, 1)], 0.5) == pytest.approx((-0.5, -0.5, 2.5, 1.5))


# ------------------------------------------------------------------ free, occupied and unknown (issue #16)
def test_an_unseen_map_blocks_everything_until_seen_and_an_empty_or_exact_map_knows_every_cell():
    unseen = OccupancyGrid.unseen((0, 0, 2, 2), CFG)
    assert unseen.unknown("low").all() and unseen.occupied("low").all() and unseen.occupied("high").all()
    assert not unseen.evidence("low").any()
    assert unseen.label_at("low", 3, 3) == "unknown"
    free = dataclasses.replace(unseen, config=dataclasses.replace(CFG, unknown_is_free=True))
    assert not free.occupied("low").any()
    # `empty` and maps of exact polygons are what they always were: seen everywhere, free but the polygons.
    assert not OccupancyGrid.empty((0, 0, 2, 2), CFG).unknown("low").any()
    g = grid_of([box(2.0, 2.0, 0.5, 0.25, z1=0.5)])
    for layer in ("low", "high"):
        assert not g.unknown(layer).any() and np.array_equal(g.occupied(layer), g.evidence(layer))
    assert g.occupied("low").sum() == 200 and not g.occupied("high").any()


def test_known_free_cells_are_the_closed_squares_a_polygon_touches_and_evidence_still_wins():
    g = OccupancyGrid.unseen((0, 0, 2, 2), CFG).with_points(np.array([[0.51, 0.51, 0.3]] * 2))
    square = np.array([[0.5, 0.5], [1.0, 0.5], [1.0, 1.0], [0.5, 1.0]])    # on grid lines: 20 x 20 cells
    k = g.with_known_free([square], ("low",))
    kf = k.known_free("low")
    ii, jj = np.nonzero(kf)
    assert (ii.min(), ii.max(), jj.min(), jj.max()) == (19, 40, 19, 40)       # touching neighbours count
    assert not k.known_free("high").any()
    assert k.occupied("low")[20, 20]                                          # the points there still block
    assert not k.occupied("low")[30, 30] and k.occupied("high")[30, 30]       # free in LOW only
    assert k.unknown("low")[30, 30]                                           # known free is not seen


def test_cleared_cells_are_emptied_and_known_free_and_seen_everywhere_knows_all():
    g = OccupancyGrid.unseen((0, 0, 2, 2), CFG).with_points(np.array([[0.51, 0.51, 0.3]] * 3 + [[0.51, 0.51, 0.9]] * 3))
    c = g.cleared((np.array([20]), np.array([20])), (np.array([20]), np.array([20])))
    for layer in ("low", "high"):
        assert g.occupied(layer)[20, 20] and not c.occupied(layer)[20, 20] and c.known_free(layer)[20, 20]
        assert c.occupied(layer)[21, 21]                                       # still unknown
    s = g.seen_everywhere()
    assert s.occupied("low")[20, 20] and s.occupied("low").sum() == 1 and s.occupied("high").sum() == 1


def test_points_clamp_at_the_configured_maximum_and_record_their_heights():
    g = OccupancyGrid.empty((0, 0, 1, 1), CFG).with_points(np.array([[0.51, 0.51, z] for z in np.linspace(0.1, 0.5, 40)]))
    assert g.low_counts[20, 20] == CFG.max_points_per_cell
    assert g.low_hit_z_m[20, 20] == pytest.approx((0.1, 0.5))
    assert np.isinf(g.low_hit_z_m[0, 0]).all()
