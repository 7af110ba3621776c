"""III-C edge confirmation: where the camera shows a top's edge, where it cannot (grazing), and where
something standing at the edge leaves it unknown."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from perception import synthetic as S
from perception.edges import CONTINUES, ENDED, FADED, HIDDEN, walk_out
from perception.gravity import frame_from_pose
from perception.pipeline import perceive
from perception.visibility import build_depth_view
from tests.perception.conftest import frame

K = S.kinect_intrinsics(640, 480)
# A 1.8 x 1.0 m dining table seen across its corner, as the Table II "Table - 4 chairs" at 45 deg:
# the mast camera (1.3 m, 30 deg down) 2.4 m from the centre. The back edge (y = 0.5) runs away
# from the camera; past x = -0.52 a top 8 cm beyond it would be seen more than 80 deg from its
# normal, where the sensor (and this renderer) returns nothing.
T45 = S.camera_pose(1.697, -1.697, 1.3, math.radians(135.0), 30.0)
TABLE = S.rect_table(0.0, 0.0, 1.8, 1.0, height=0.75, leg=0.06, inset=0.04)


def _corner_view(extra=(), seed=0):
    pts = S.render(TABLE + list(extra), T45, K, noise_coeff_per_m=1.4e-3, rng=np.random.default_rng(seed),
                   grazing_max_deg=80.0)
    return pts


def _back(structure):
    return next(e for e in structure.edges if abs(e.start_xy[1] - 0.5) < 0.05 and abs(e.end_xy[1] - 0.5) < 0.05)


def _incidence_deg(xy, height=0.75):
    d = np.c_[xy, np.full(len(xy), height)] - T45[:3, 3]
    return np.degrees(np.arccos(np.abs(d[:, 2]) / np.linalg.norm(d, axis=1)))


@pytest.mark.parametrize("seed", [0, 1])
def test_far_edge_beyond_the_grazing_limit_is_unseeable_and_still_carries_a_seat(cfg, seed):
    """The far end of the back edge cannot be confirmed by any sensor (no return beyond 80 deg proves
    nothing); the rest of that straight edge is confirmed, so its line runs on through the unseeable
    stretch and the free seat there is found, though less than min_edge_support of it was seen."""
    res = perceive(_corner_view(seed=seed), T45, cfg, rng=np.random.default_rng(seed))
    (top,) = res.structures
    back = _back(top)
    assert back.support * back.length_m >= cfg.box_width_m
    (seg,) = back.unseeable_intervals
    p0, p1 = np.array(back.start_xy), np.array(back.end_xy)
    t = (p1 - p0) / back.length_m
    n = np.array([-t[1], t[0]])
    xy = p0 + np.linspace(*seg, 10)[:, None] * t - cfg.edge_probe_m * n
    assert (_incidence_deg(xy) > cfg.edge_max_incidence_deg - 0.5).all()     # all beyond the grazing limit
    assert xy[:, 0].max() < -0.3                                              # at the far end of the edge
    seats = [c for c in res.candidates if abs(c.location.y_m - 0.5) < 0.03 and c.location.x_m < 0.0]
    assert len(seats) == 1
    (seat,) = seats
    assert seat.edge_support < cfg.min_edge_support and seat.location.yaw_rad == pytest.approx(-math.pi / 2, abs=0.03)
    box_x = np.array(seat.box_corners)[:, 0]
    assert box_x.min() > -0.9 + 0.04 + 0.06 and box_x.max() < 0.9 - 0.1    # between the legs


def test_stretch_hidden_behind_a_backrest_carries_no_seat(cfg):
    """A chair's backrest standing 1 cm behind the back edge, taller than the top, hides the edge
    behind it: that stretch is neither confirmed nor unseeable (the backrest's seat would stand in
    the knee space, hidden too), so no seat relies on it. With the backrest further along the edge
    the seat is found again."""
    def seats(x_back):
        rest = S.Box(x_back, 0.5 + 0.01 + 0.015, 0.45, 0.03, 0.45, 0.85)
        res = perceive(_corner_view([rest]), T45, cfg, rng=np.random.default_rng(0))
        back = _back(res.structures[0])
        return back, [c for c in res.candidates if abs(c.location.y_m - 0.5) < 0.03]

    back, found = seats(-0.2)
    hidden = (0.9 + 0.2 - 0.225, 0.9 + 0.2 + 0.225)   # arc length along the back edge (from x = 0.9) behind it
    for a, b in back.observed_intervals + back.unseeable_intervals:
        assert b <= hidden[0] + 0.05 or a >= hidden[1] - 0.05
    for c in found:
        x = np.array(c.box_corners)[:, 0]
        assert x.max() < -0.2 - 0.225 or x.min() > -0.2 + 0.225 - 0.2 * 0.762   # at most 20 % over the hidden part
    _, elsewhere = seats(0.25)
    assert any(c.location.x_m < 0.0 for c in elsewhere)


def _far_edge_walk(cfg, gap_m):
    """walk_out codes along the far edge (x = 2.6) of a table seen head-on, a wall `gap_m` behind it."""
    table = S.rect_table(2.2, 0.0, 0.8, 1.6, leg=0.0)
    wall = [S.Box(2.6 + gap_m + 0.05, 0.0, 0.10, 3.0, 0.0, 2.0)] if gap_m is not None else []
    pts, T, k = frame(table + wall, size=(640, 480))
    view = build_depth_view(pts, frame_from_pose(T), cfg.depth_block_px, 4.5, k)
    y = np.linspace(-0.6, 0.6, 25)
    xy = np.c_[np.full(len(y), 2.6), y]
    return walk_out(xy, np.tile([1.0, 0.0], (len(y), 1)), 0.74, view, cfg)


def test_the_walk_past_an_edge_tells_a_gap_from_a_wall_against_it(cfg):
    """Past a free edge the rays reach the floor: ENDED. A wall 25 cm behind leaves room for rays to
    pass the top's level: ENDED. A wall flush against the edge is a surface where the top would go
    on (it might): never ENDED."""
    assert (_far_edge_walk(cfg, None) == ENDED).all()
    assert (_far_edge_walk(cfg, 0.25) == ENDED).all()
    flush = _far_edge_walk(cfg, 0.0)
    assert not (flush == ENDED).any() and set(flush.tolist()) <= {CONTINUES, HIDDEN}


def test_the_walk_past_a_far_rim_at_grazing_incidence_is_faded(cfg):
    """The same table 3.2 m away along the floor: 8 cm past its far edge a top would be seen
    beyond 80 deg; the renderer (like the sensor) returns nothing there and the walk says FADED,
    not ENDED."""
    table = S.rect_table(2.8, 0.0, 0.8, 1.6, leg=0.0)
    T = S.camera_pose(0.0, 0.0, 1.3, 0.0, 20.0)
    pts = S.render(table, T, K, grazing_max_deg=80.0)
    view = build_depth_view(pts, frame_from_pose(T), cfg.depth_block_px, 4.5, K)
    y = np.linspace(-0.3, 0.3, 7)
    codes = walk_out(np.c_[np.full(len(y), 3.2), y], np.tile([1.0, 0.0], (len(y), 1)), 0.74, view, cfg)
    assert (codes == FADED).all()


@settings(max_examples=8, deadline=None)
@given(st.floats(-15.0, 15.0), st.floats(1.2, 1.8))
def test_a_free_standing_tables_near_edge_is_confirmed_never_unseeable(cfg, yaw_deg, distance_m):
    """Whatever the camera's yaw and distance, the near edge of a free-standing table, seen at well
    below the grazing limit, is confirmed where it is in view, and no part of it is unseeable."""
    table = S.rect_table(distance_m + 0.4, 0.0, 0.8, 1.2, leg=0.05)
    pts, T, _ = frame(table, cam=(0.0, 0.0, 1.3, math.radians(yaw_deg), 30.0))
    res = perceive(pts, T, cfg, rng=np.random.default_rng(0))
    (top,) = res.structures
    near = min(top.edges, key=lambda e: 0.5 * (e.start_xy[0] + e.end_xy[0]))
    assert near.support > 0.8 and near.unseeable_intervals == ()
