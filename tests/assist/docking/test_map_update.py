"""The map's evidence from a look (assist/docking/map_update.py): the camera's rays from an organised depth
frame, what they clear and what they leave unknown, merged percepts, and the space known free without a
ray (the chair's footprint, the knee box and floor space perception saw free). Frames are ray-cast here
from known geometry (a floor and boxes) with the shipped camera's intrinsics and mount."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from assist.docking.candidate import Candidate
from assist.docking.map_update import (footprint_corners, frame_evidence, known_free_polygons, lattice_start_m,
                                       map_points, mark_known_free, merge_percept, ray_stride)
from assist.docking.sensing import Percept
from assist.stack import load_stack
from common.camera_mount import camera_pose_world
from common.geometry import Pose2D
from planning.free_space import frames_to_clear
from planning.occupancy import LAYERS, ObstaclePolygon, OccupancyGrid
from planning.validity import StateValidity

STACK = load_stack()
CAM, EP, GRID, CHAIR = STACK.camera, STACK.episode, STACK.planner.grid, STACK.chair
HERE = Pose2D(0.0, 0.0, 0.0)
BOUNDS = (-3.0, -3.0, 5.0, 3.0)


def cast(pose: Pose2D, boxes=(), W: int = 160, H: int = 120, dark=None, slabs=()):
    """A noise-free Kinect frame from the chair at `pose`: (optical points (H,W,3), world points of the pixels
    with a return (row-major), valid (H,W), T_world_camera). `boxes`: (x0, y0, x1, y1, z1) standing on the
    floor; `slabs`: (x0, y0, x1, y1, z) horizontal tops seen from above. `dark(world_xyz) -> bool`: surfaces
    there return nothing (a dark or shiny material)."""
    cam = CAM.at_resolution(W, H)
    fx, fy, cx, cy = cam.intrinsics
    T = camera_pose_world(pose, cam)
    R, o = T[:3, :3], T[:3, 3]
    v, u = np.mgrid[0:H, 0:W] + 0.5
    d = np.stack([(u - cx) / fx, (v - cy) / fy, np.ones_like(u)], -1).reshape(-1, 3) @ R.T
    t = np.where(d[:, 2] < 0, -o[2] / np.minimum(d[:, 2], -1e-12), np.inf)          # the floor
    for x0, y0, x1, y1, z1 in boxes:                                                 # slab test per box
        lo, hi = np.array([x0, y0, 0.0]), np.array([x1, y1, z1])
        with np.errstate(divide="ignore", invalid="ignore"):
            a, b = (lo - o) / d, (hi - o) / d
        tn, tf = np.nanmax(np.minimum(a, b), 1), np.nanmin(np.maximum(a, b), 1)
        t = np.where((tn <= tf) & (tn > 0) & (tn < t), tn, t)
    for x0, y0, x1, y1, zs in slabs:
        ts = np.where(d[:, 2] < 0, (zs - o[2]) / np.minimum(d[:, 2], -1e-12), np.inf)
        q = o + ts[:, None] * d
        on = (q[:, 0] >= x0) & (q[:, 0] <= x1) & (q[:, 1] >= y0) & (q[:, 1] <= y1) & (ts > 0) & (ts < t)
        t = np.where(on, ts, t)
    P = o + t[:, None] * d
    z_opt = t                                    # |d| has optical z = 1, so t is the optical depth
    ok = np.isfinite(t) & (z_opt >= cam.min_range_m) & (z_opt <= cam.max_range_m)
    if dark is not None:
        ok &= ~dark(P)
    opt = ((P - o) @ R)
    opt[~ok] = np.nan
    valid = ok.reshape(H, W)
    return opt.reshape(H, W, 3), P[ok], valid, T


def look(pose: Pose2D, boxes=(), **kw) -> Percept:
    _, world, valid, T = cast(pose, boxes, **kw)
    points, rays = frame_evidence(world, valid, T, CAM, EP, GRID)
    return Percept((), points, rays=rays)


def cell(g: OccupancyGrid, x: float, y: float) -> tuple[int, int]:
    return int((y - g.origin_y_m) / g.resolution_m), int((x - g.origin_x_m) / g.resolution_m)


def solid_at(g: OccupancyGrid, layer: str, x: float, y: float) -> bool:
    """Evidence in the cell at (x, y) or one next to it (a face on a cell boundary lands on either side)."""
    i, j = cell(g, x, y)
    return bool(g.evidence(layer)[i - 1:i + 2, j - 1:j + 2].any())


def test_the_camera_is_traced_every_eighth_row_and_fourth_column_at_640_and_half_that_at_320():
    assert ray_stride((480, 640), CAM, GRID) == (8, 4)
    assert ray_stride((240, 320), CAM, GRID) == (4, 2)


def test_rays_go_to_pixels_with_a_return_only_and_hit_where_map_points_keeps_the_point():
    box = (1.8, -0.3, 2.2, 0.3, 0.8)
    opt, world, valid, T = cast(HERE, [box], dark=lambda P: (P[:, 1] > 0.8))     # a dark strip to the left
    points, rays = frame_evidence(world, valid, T, CAM, EP, GRID)
    assert np.allclose(points, map_points(world, T, CAM, EP))                      # the hits are as before
    ends = {tuple(np.round(p, 6)) for p in world}
    assert all(tuple(np.round(e, 6)) in ends for e in rays.ends_m)                # every end is a return
    assert not np.any(rays.ends_m[:, 1] > 0.8)                                     # none into the dark strip
    kept = {tuple(np.round(p, 6)) for p in points}
    assert [tuple(np.round(e, 6)) in kept for e in rays.ends_m] == rays.hit.tolist()   # box hits, floor not
    assert rays.hit.any() and (~rays.hit).any() and np.all(rays.ends_m[rays.hit, 2] > 0.02)
    # Each ray starts at the camera or farther out along its own line (never behind it, never past its end).
    cam_xyz = rays.camera_m
    assert np.allclose(cam_xyz[:2], T[:2, 3]) and abs(cam_xyz[2] - T[2, 3]) < EP.floor_fit_max_offset_m
    f = np.linalg.norm(rays.origin_m - cam_xyz, axis=1) / np.linalg.norm(rays.ends_m - cam_xyz, axis=1)
    assert np.all(f >= 0) and np.all(f < 1)
    cross = np.cross(rays.origin_m - cam_xyz, rays.ends_m - cam_xyz)
    assert np.allclose(cross, 0.0, atol=1e-9)


def test_rays_starting_farther_out_still_see_the_cells_the_full_set_sees():
    """lattice_start_m: rays off the coarser lattices start where those grow sparser than the traced
    spacing; on a frame of the floor and a box they see all but a sliver of what rays from the camera see."""
    assert list(lattice_start_m(np.array([0, 1, 2, 4, 8, 16]), np.zeros(6, int), 4.0)) == [0.0, 2.0, 1.0, 0.5, 0.25, 0.0]
    assert list(lattice_start_m(np.array([2, 2]), np.array([1, 4]), 4.0)) == [2.0, 1.0]
    opt, world, valid, T = cast(HERE, [(1.8, -0.3, 2.2, 0.3, 0.8)], W=320, H=240)
    _, rays = frame_evidence(world, valid, T, CAM, EP, GRID)
    base = OccupancyGrid.unseen(BOUNDS, GRID)
    lod = base.with_rays(rays.origin_m, rays.ends_m, rays.hit)
    full = base.with_rays(rays.camera_m, rays.ends_m, rays.hit)
    for layer in LAYERS:
        a, b = ~lod.unknown(layer), ~full.unknown(layer)
        assert (a & ~b).sum() <= 0.02 * b.sum()            # rays sampled from another start: other corner cells
        assert (a & b).sum() >= 0.97 * b.sum()


def test_the_map_sees_ahead_and_keeps_unknown_what_the_camera_cannot_see():
    g = merge_percept(OccupancyGrid.unseen(BOUNDS, GRID), look(HERE, [(1.8, -0.3, 2.2, 0.3, 0.8)]))
    assert not g.unknown("low")[cell(g, 1.5, 0.0)] and not g.occupied("low")[cell(g, 1.5, 0.0)]
    assert solid_at(g, "low", 1.8, 0.0)                         # the box's face
    assert g.unknown("low")[cell(g, 2.6, 0.0)]                  # its shadow
    assert g.unknown("low")[cell(g, -1.0, 0.0)] and g.unknown("high")[cell(g, -1.0, 0.0)]   # behind the chair
    assert g.unknown("low")[cell(g, 0.0, 0.6)]                  # beside it
    assert g.occupied("low")[cell(g, -1.0, 0.0)]


def test_a_box_taken_away_is_cleared_after_the_configured_frames():
    box = (1.8, -0.3, 2.2, 0.3, 0.8)
    g = OccupancyGrid.unseen(BOUNDS, GRID)
    for _ in range(2):
        g = merge_percept(g, look(HERE, [box]))
    i, j = cell(g, 1.8, 0.0)
    face = (slice(i - 1, i + 2), slice(j - 1, j + 2))
    assert g.evidence("low")[face].any() and g.evidence("high")[face].any()
    n = frames_to_clear(GRID)
    for k in range(1, n + 1):
        g = merge_percept(g, look(HERE))
        assert g.evidence("low")[face].any() == (k < n), k
    assert not g.occupied("low")[face].any()        # seen free now
    # Its upper part, in the high layer 2.1 m from the lens: rays pass there at those heights only on their
    # way to the floor beyond 4 m, which returns nothing. It stays until the chair is near enough.
    for _ in range(n):
        g = merge_percept(g, look(HERE))
    assert g.evidence("high")[face].any()
    # Coming closer, rays cross the top's height where it was, each frame in other cells (a ray is traced
    # every 5 cm up and down at 4 m, and near the camera only the coarser lattices are: lattice_start_m).
    for k in range(6 * n):
        g = merge_percept(g, look(HERE.advanced(0.5 + 0.02 * k)))
    assert not g.evidence("high")[face].any()


def test_a_pixel_without_a_return_clears_nothing():
    """The box goes, but its place now returns nothing (a dark floor mat where it stood): within the
    camera's range, no return says nothing, so the box stays in the map and its shadow stays unknown."""
    box = (1.8, -0.3, 2.2, 0.3, 0.8)
    g = OccupancyGrid.unseen(BOUNDS, GRID)
    for _ in range(2):
        g = merge_percept(g, look(HERE, [box]))
    mat = lambda P: (P[:, 0] > 1.6) & (P[:, 0] < 3.5) & (np.abs(P[:, 1]) < 0.5)  # noqa: E731
    h = g
    for _ in range(3 * frames_to_clear(GRID)):
        h = merge_percept(h, look(HERE, dark=mat))
    assert solid_at(h, "low", 1.8, 0.0)
    assert h.unknown("low")[cell(h, 2.6, 0.0)]


def test_perfect_perception_gives_a_fully_known_map():
    table = ObstaclePolygon(np.array([[1.0, -0.5], [1.8, -0.5], [1.8, 0.5], [1.0, 0.5]]), 0.71, 0.74, "table top")
    p = Percept((), obstacle_polygons=(table,), sees_everything=True)
    g = merge_percept(OccupancyGrid.unseen(BOUNDS, GRID), p)
    exact = OccupancyGrid.from_polygons([table], BOUNDS, GRID)
    for layer in LAYERS:
        assert not g.unknown(layer).any()
        assert np.array_equal(g.occupied(layer), exact.occupied(layer))
    assert merge_percept(g, Percept(())) is g


def test_known_free_polygons_cover_the_driven_footprint_and_the_boxes_perception_saw_free():
    loc = Pose2D(2.0, 0.0, 0.0)
    make = lambda status, floor: Candidate("s0.0", "0", loc, CHAIR.dock_pose(loc), CHAIR.staging_pose(loc),  # noqa: E731
                                           status, 1.0, "test", floor)
    areas = known_free_polygons([(0.0, 0.0, 0.0), (0.1, 0.0, 0.0)], CHAIR,
                                [make("free", True), make("unobserved", None), make("free", None)], STACK.perception)
    for k in range(5):                                           # 0 to 0.1 m in 2.5 cm steps, both layers
        assert np.allclose(areas[k][0], footprint_corners(Pose2D(0.025 * k, 0.0, 0.0), CHAIR))
        assert areas[k][1] == ("low", "high")
    knees = [a for a in areas if a[1] == ("low",)]
    assert len(knees) == 2                                       # both free candidates, not the unobserved one
    x, y = knees[0][0][:, 0], knees[0][0][:, 1]
    assert (x.min(), x.max()) == pytest.approx((2.0, 2.0 + STACK.perception.box_depth_m))
    assert (y.max() - y.min()) == pytest.approx(STACK.perception.box_width_m)
    floors = areas[5 + len(knees):]
    assert len(floors) == 1 and floors[0][1] == ("low", "high")  # the one with floor_clear true
    assert floors[0][0][:, 0].min() == pytest.approx(2.0 - STACK.perception.floor_space_length_m)
    # A turn in place: footprint points move at most one cell between the poses put in between.
    turn = known_free_polygons([(0, 0, 0), (0, 0, math.pi / 2)], CHAIR, (), STACK.perception)
    reach = math.hypot(CHAIR.front_m, CHAIR.half_width_m)
    assert len(turn) >= math.ceil(reach * math.pi / 2 / 0.025) + 1


def test_the_chair_may_stand_where_it_stands_and_dock_into_the_knee_box_it_saw_free():
    """On a map that has seen only the camera's view, the chair's own pose is invalid until its footprint
    is marked known free; the table's knee box, unseen under the top, likewise. (Here the floor from the
    table's edge on returns nothing, as a dark rug would, so no ray reaches the knee space; in the shipped
    scenes a panel or the far side's chairs stop such rays, and near the edge the top itself.)"""
    top, leg_l, leg_r = (2.0, -0.6, 2.8, 0.6, 0.74), (2.0, -0.6, 2.05, -0.55, 0.74), (2.0, 0.55, 2.05, 0.6, 0.74)
    rug = lambda P: (P[:, 0] > 2.05) & (P[:, 2] < 0.01)  # noqa: E731
    g = OccupancyGrid.unseen(BOUNDS, GRID)
    for p in (HERE, HERE.advanced(0.4)):
        g = merge_percept(g, look(p, [leg_l, leg_r], dark=rug, slabs=[top]))
    here = HERE.advanced(0.4)
    assert not StateValidity(g, CHAIR).is_valid_pose(here)
    g = mark_known_free(g, known_free_polygons([HERE, here], CHAIR, (), STACK.perception))
    v = StateValidity(g, CHAIR)
    assert v.is_valid_pose(here) and v.is_valid_pose(HERE.advanced(0.2))
    assert not v.is_valid_pose(HERE.advanced(-0.3))              # behind where it has been: never seen
    loc = Pose2D(2.0, 0.0, 0.0)
    dock = CHAIR.dock_pose(loc)
    assert not v.is_valid_pose(dock)
    cand = Candidate("s0.0", "0", loc, dock, CHAIR.staging_pose(loc), "free", 1.0, "test", None)
    g2 = mark_known_free(g, known_free_polygons((), CHAIR, [cand], STACK.perception))
    assert StateValidity(g2, CHAIR).is_valid_pose(dock)
    assert g2.evidence("high")[cell(g2, 2.3, 0.0)]              # the top stays in the high layer


def test_frame_evidence_refuses_points_that_do_not_match_the_pixels():
    _, world, valid, T = cast(HERE)
    with pytest.raises(ValueError, match="points for"):
        frame_evidence(world[:-1], valid, T, CAM, EP, GRID)
    g = dataclasses.replace(GRID, ray_spacing_m=1.0)
    assert ray_stride((480, 640), CAM, g)[1] == 161
