"""The ground-truth oracle on scenes whose free intervals are computed by hand."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from common.config import from_dict
from common.errors import ConfigError
from common.geometry import Pose2D
from common.robot import WheelchairConfig
from sim.oracle import (OracleConfig, clear_floor_blockers, ground_truth, load_oracle_config, min_spacing_rad,
                        placement_blockers, seat_box, wheelchair_blockers)
from sim.oracle_sweep import sweep_circle, sweep_line
from sim.scene import Scene
from sim.solids import solids_intersect

CFG = load_oracle_config()
W, D, H = CFG.box_width_m, CFG.box_depth_m, CFG.box_height_m
CHAIR = WheelchairConfig()
TOL = 0.002  # the brief's 2 mm; the oracle promises 1 mm


def scene(**items) -> Scene:
    return from_dict(Scene, {"name": "t", **items})


def table(**kw) -> dict:
    return {"id": "T", "x_m": 0.0, "y_m": 0.0, "length_m": 1.2, "width_m": 0.8, "height_m": 0.74,
            "top_thickness_m": 0.03, "leg_size_m": 0.05, "leg_inset_m": 0.03} | kw


def edge(truth, side, sid="T"):
    return next(e for s in truth.structures if s.id == sid for e in s.edges if e.side == side)


def test_config_is_the_papers_box_and_ada_clear_floor():
    assert (CFG.box_height_m, CFG.box_width_m, CFG.box_depth_m) == pytest.approx((26 * 0.0254, 30 * 0.0254, 19 * 0.0254))
    assert (CFG.clear_floor_width_m, CFG.clear_floor_depth_m) == pytest.approx((30 * 0.0254, 48 * 0.0254), abs=1e-3)
    with pytest.raises(ConfigError, match="refine_tol_m"):
        from_dict(OracleConfig, {"sweep_step_m": 0.001, "refine_tol_m": 0.01})


def test_legged_table_front_interval_matches_hand_computation():
    # Legs 5 cm, 3 cm in: a leg occupies 0.03..0.08 m from each end and reaches 0.08 m under the
    # front edge (inside the box's 0.48 m). A box centred at s spans s -+ 0.381, so it clears the
    # left leg for s >= 0.08 + 0.381 = 0.461 and the right one for s <= 1.2 - 0.461 = 0.739.
    truth = ground_truth(scene(tables=[table()]), CHAIR, CFG)
    front = edge(truth, "front")
    assert len(front.free) == 1
    iv = front.free[0]
    assert iv.start_m == pytest.approx(0.461, abs=TOL) and iv.end_m == pytest.approx(0.739, abs=TOL)
    assert iv.start_m >= 0.461 - 1e-9 and iv.end_m <= 0.739 + 1e-9  # ends lie on the free side
    assert iv.seats == 1
    # Corners excluded: the blocked stretches run from the box's half width to the legs' limits.
    assert [(b.start_m, b.blockers) for b in front.blocked] == [(pytest.approx(W / 2), ("T:leg",)),
                                                               (pytest.approx(iv.end_m), ("T:leg",))]
    assert front.blocked[-1].end_m == pytest.approx(1.2 - W / 2)
    # The 0.8 m ends leave 0.8 - 2 * 0.08 = 0.64 m between the legs: narrower than the box.
    assert edge(truth, "left").free == () and edge(truth, "right").free == ()
    seat = next(s for s in truth.seats if s.side == "front")
    assert (seat.location.x_m, seat.location.y_m) == pytest.approx((0.0, -0.4))
    assert seat.location.yaw_rad == pytest.approx(math.pi / 2)
    assert seat.dock == CHAIR.dock_pose(seat.location) and seat.staging == CHAIR.staging_pose(seat.location)
    assert seat.dock.y_m == pytest.approx(-0.4 + CHAIR.dock_insertion_m - CHAIR.front_m)
    assert seat.floor_clear and seat.dock_free and seat.observed_fraction is None
    # Front and back boxes (0.48 m deep each) overlap under a 0.8 m wide table.
    assert seat.overlaps == ("T.back.0",)


@settings(max_examples=15, deadline=None)
@given(x=st.floats(-5, 5), y=st.floats(-5, 5), yaw=st.floats(-180, 180))
def test_intervals_do_not_depend_on_where_the_table_stands(x, y, yaw):
    ref = ground_truth(scene(tables=[table()]), CHAIR, CFG)
    moved = ground_truth(scene(tables=[table(x_m=x, y_m=y, yaw_deg=yaw)]), CHAIR, CFG)
    for side in ("front", "right", "back", "left"):
        a, b = edge(ref, side), edge(moved, side)
        assert len(a.free) == len(b.free)
        for fa, fb in zip(a.free, b.free):
            assert fa.start_m == pytest.approx(fb.start_m, abs=CFG.refine_tol_m)
            assert fa.end_m == pytest.approx(fb.end_m, abs=CFG.refine_tol_m)
    s = next(s for s in moved.seats if s.side == "front")
    assert math.degrees(s.location.yaw_rad) == pytest.approx(math.degrees(math.remainder(math.radians(yaw) + math.pi / 2,
                                                                                           2 * math.pi)), abs=1e-6)


def test_chair_pushed_under_an_edge_blocks_the_right_stretch():
    # No legs, so the chair alone blocks. Seat 0.45 wide centred at x = -0.45: s from 0.225 to 0.675
    # along the 1.8 m front edge, so boxes are blocked up to s = 0.675 + 0.381 = 1.056.
    # Pushed in: seat centre 0.185 m inside the front edge (y = -0.5), reaching 0.41 m under the top.
    truth = ground_truth(scene(tables=[table(length_m=1.8, width_m=1.0, leg_size_m=0.0)],
                               chairs=[{"id": "c", "x_m": -0.45, "y_m": -0.315, "yaw_deg": 90.0}]), CHAIR, CFG)
    front = edge(truth, "front")
    assert [(f.start_m, f.end_m) for f in front.free] == [(pytest.approx(1.056, abs=TOL), pytest.approx(1.419))]
    assert front.free[0].seats == 1
    assert front.blocked[0].start_m == pytest.approx(W / 2) and set(front.blocked[0].blockers) >= {"c:seat"}
    # The back boxes reach 0.48 m in from y = +0.5, short of the seat's front at y = -0.09: the back
    # edge keeps 1.8 - 0.762 = 1.038 m of travel, two seats.
    back = edge(truth, "back")
    assert [(f.start_m, f.end_m, f.seats) for f in back.free] == [(pytest.approx(W / 2), pytest.approx(1.8 - W / 2), 2)]


def test_pedestal_blocks_part_of_a_desk_front():
    # Pedestal 0.40 wide, 0.02 in from the right end: s from 1.08 to 1.48 on a 1.5 m front.
    desk = table(id="D", kind="desk", length_m=1.5, width_m=0.75, leg_size_m=0.0,
                 pedestals=[{"end": "right", "width_m": 0.40, "inset_m": 0.02}])
    truth = ground_truth(scene(tables=[desk]), CHAIR, CFG)
    front = edge(truth, "front", "D")
    assert [(f.start_m, f.end_m) for f in front.free] == [(pytest.approx(W / 2), pytest.approx(1.08 - W / 2, abs=TOL))]
    assert front.blocked[-1].blockers == ("D:pedestal",) and front.blocked[-1].end_m == pytest.approx(1.5 - W / 2)
    # The back edge runs from the right end, so the pedestal blocks its start: free from
    # 0.42 + 0.381 = 0.801 m. The 0.75 m ends are shorter than the box.
    back = edge(truth, "back", "D")
    assert [(f.start_m, f.end_m) for f in back.free] == [(pytest.approx(0.801, abs=TOL), pytest.approx(1.5 - W / 2))]
    assert edge(truth, "left", "D").free == edge(truth, "left", "D").blocked == ()
    assert len(truth.seats) == 2


def test_panel_blocks_only_when_it_reaches_into_the_box():
    low = ground_truth(scene(tables=[table(leg_size_m=0.0, panels=[{"side": "back", "bottom_m": 0.30}])]), CHAIR, CFG)
    high = ground_truth(scene(tables=[table(leg_size_m=0.0, panels=[{"side": "back", "bottom_m": 0.68}])]), CHAIR, CFG)
    assert edge(low, "back").free == () and edge(low, "back").blocked[0].blockers == ("T:panel",)
    assert len(edge(high, "back").free) == 1  # starts above the box's 0.66 m


def test_a_top_lower_than_the_box_blocks_every_place():
    truth = ground_truth(scene(tables=[table(height_m=0.65, leg_size_m=0.0)]), CHAIR, CFG)
    assert truth.seats == ()
    assert "T:top" in edge(truth, "front").blocked[0].blockers


@pytest.mark.parametrize("radius, foot", [(0.6, 0.1), (0.75, 0.25), (0.9, 0.3), (1.2, 0.3)])
def test_round_table_on_a_pedestal_has_a_free_circle_with_the_hand_computed_seats(radius, foot):
    truth = ground_truth(scene(round_tables=[{"id": "R", "x_m": 1.0, "y_m": -2.0, "radius_m": radius,
                                              "foot_radius_m": foot}]), CHAIR, CFG)
    b = truth.structures[0].boundary
    a = 2 * math.atan2(W / 2, radius - D)
    assert b.full_circle and b.blocked == () and b.min_spacing_rad == pytest.approx(a)
    n = math.floor(2 * math.pi / a)
    assert len(truth.seats) == n == {0.6: 2, 0.75: 3, 0.9: 4, 1.2: 6}[radius]
    for s in truth.seats:
        assert math.hypot(s.location.x_m - 1.0, s.location.y_m + 2.0) == pytest.approx(radius)
        to_centre = math.atan2(-2.0 - s.location.y_m, 1.0 - s.location.x_m)
        assert math.remainder(s.location.yaw_rad - to_centre, 2 * math.pi) == pytest.approx(0.0, abs=1e-9)
        assert s.overlaps == ()


def test_foot_wider_than_the_boxs_inner_face_blocks_the_whole_circle():
    truth = ground_truth(scene(round_tables=[{"id": "R", "x_m": 0.0, "y_m": 0.0, "radius_m": 0.6,
                                              "foot_radius_m": 0.3}]), CHAIR, CFG)
    b = truth.structures[0].boundary
    assert truth.seats == () and b.free == () and b.blocked[0].blockers == ("R:foot",)


def test_legs_of_a_round_table_block_arcs():
    # A leg at distance rho, radius r, blocks box centres within asin((w/2 + r) / rho) of its angle
    # (its centre lies inside the box's depth there); four legs at 45 + k 90 deg leave arcs of
    # half-width pi/4 - that angle, centred on 0, 90, 180 and 270 deg.
    rho, r, R = 0.6, 0.025, 0.75
    truth = ground_truth(scene(round_tables=[{"id": "R", "x_m": 0.0, "y_m": 0.0, "radius_m": R, "base": "legs",
                                              "leg_offset_m": rho, "leg_radius_m": r, "leg_start_deg": 45.0}]),
                         CHAIR, CFG)
    b = truth.structures[0].boundary
    half = math.pi / 4 - math.asin((W / 2 + r) / rho)
    assert not b.full_circle and len(b.free) == 4 and len(b.blocked) == 4
    centres = sorted((f.start_rad + f.end_rad) / 2 % (2 * math.pi) for f in b.free)
    assert centres == pytest.approx([0.0, math.pi / 2, math.pi, 3 * math.pi / 2], abs=1e-3)
    for f in b.free:
        assert (f.end_rad - f.start_rad) / 2 == pytest.approx(half, abs=TOL / R)
        assert f.seats == 1
    assert all(x.blockers == ("R:leg",) for x in b.blocked)
    # 90 deg apart is less than the 110 deg two boxes need: neighbours overlap, opposite ones do not.
    s = {x.id: x for x in truth.seats}
    assert set(s["R.round.0"].overlaps) == {"R.round.1", "R.round.3"}


@settings(max_examples=40, deadline=None)
@given(radius=st.floats(0.3, 2.0), width=st.floats(0.2, 1.0), depth=st.floats(0.1, 0.8))
def test_min_spacing_is_exact(radius, width, depth):
    a = min_spacing_rad(radius, width, depth)
    cfg = dataclasses.replace(CFG, box_width_m=width, box_depth_m=depth)

    def box(th):
        return seat_box(Pose2D(radius * math.cos(th), radius * math.sin(th), th + math.pi), cfg)

    if a >= math.pi:  # boxes reach past the centre: no two are disjoint
        assert radius <= depth or 2 * math.atan2(width / 2, radius - depth) >= math.pi
        return
    assert not solids_intersect(box(0.0), box(a + 1e-6), tol_m=0.0)
    assert solids_intersect(box(0.0), box(a - 1e-3), tol_m=0.0)


legs = st.tuples(st.floats(0.03, 0.12), st.floats(0.0, 0.15))  # leg size, inset


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(length=st.floats(0.9, 3.0), width=st.floats(0.6, 1.5), leg=legs, chair_x=st.floats(-1.0, 1.0),
       chair_in=st.floats(0.0, 1.0))
@example(length=1.0, width=1.09375, leg=(0.10546875, 0.05859375), chair_x=0.0, chair_in=0.0)  # a 3 mm free sliver
def test_intervals_never_touch_an_obstacle_and_blocked_stretches_always_do(length, width, leg, chair_x, chair_in):
    size, inset = leg
    if 2 * (size + inset) > min(length, width):
        return
    y_in, y_out = -width / 2 + 0.185, -width / 2 - 0.25 - 0.225  # pushed in (back 1 cm out) .. pulled out
    spec = dict(tables=[table(length_m=length, width_m=width, leg_size_m=size, leg_inset_m=inset)],
                chairs=[{"id": "c", "x_m": chair_x * length / 2, "y_m": y_out + chair_in * (y_in - y_out),
                         "yaw_deg": 90.0}])
    try:
        sc = scene(**spec)
    except ConfigError:
        return  # the chair's back ran into the top: not a valid scene
    truth = ground_truth(sc, CHAIR, CFG)
    solids = sc.solids()
    for e in truth.structures[0].edges:
        for f in e.free:
            for s in np.linspace(f.start_m, f.end_m, 7):
                assert placement_blockers(solids, e.location_at(float(s)), CFG) == ()
            assert f.end_m - f.start_m >= (f.seats - 1) * W - 1e-9
            assert f.end_m - f.start_m < f.seats * W
            # Interval ends are within 1 mm of a blocked position (or at the corner limit).
            for end, out in ((f.start_m, -1), (f.end_m, 1)):
                beyond = end + out * (CFG.refine_tol_m + 1e-6)
                if W / 2 < beyond < e.length_m - W / 2:
                    assert placement_blockers(solids, e.location_at(beyond), CFG) != ()
        for b in e.blocked:
            mid = (b.start_m + b.end_m) / 2
            if placement_blockers(solids, e.location_at(mid), CFG) == ():
                # The sweep samples every sweep_step_m: only a free sliver narrower than that (a
                # box with under 2.5 mm to spare each side) may lie unseen inside a blocked stretch.
                for q in (mid - CFG.sweep_step_m, mid + CFG.sweep_step_m):
                    assert placement_blockers(solids, e.location_at(q), CFG) != ()
    for seat in truth.seats:
        assert placement_blockers(solids, seat.location, CFG) == ()


@settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(count=st.integers(3, 8), offset=st.floats(0.3, 0.7), start=st.floats(-180, 180), radius=st.floats(0.01, 0.05))
def test_round_arcs_never_touch_a_leg(count, offset, start, radius):
    spec = {"id": "R", "x_m": 0.5, "y_m": -0.5, "radius_m": 0.75, "base": "legs", "leg_count": count,
            "leg_offset_m": offset, "leg_radius_m": radius, "leg_start_deg": start}
    sc = scene(round_tables=[spec])
    truth = ground_truth(sc, CHAIR, CFG)
    b, solids = truth.structures[0].boundary, sc.solids()
    for f in b.free:
        for th in np.linspace(f.start_rad, f.end_rad, 5):
            assert placement_blockers(solids, b.location_at(float(th)), CFG) == ()
    # Just inside both ends of every blocked arc the box is blocked (the ends are bisected to the
    # tolerance); inside, a free gap narrower than the sweep step may go unseen (documented).
    tol = 2 * CFG.refine_tol_m / b.radius_m
    for x in b.blocked:
        for th in (x.start_rad + tol, x.end_rad - tol):
            assert placement_blockers(solids, b.location_at(th), CFG) != ()
    covered = sum(f.end_rad - f.start_rad for f in b.free) + sum(x.end_rad - x.start_rad for x in b.blocked)
    assert covered == pytest.approx(2 * math.pi, abs=1e-9)


def test_seats_in_one_interval_are_disjoint_and_inside_it():
    # A 4.0 m bench without legs: 4.0 - 0.762 = 3.238 m of travel holds floor(3.238 / 0.762) + 1 = 5 boxes.
    truth = ground_truth(scene(tables=[table(length_m=4.0, width_m=1.2, leg_size_m=0.0)]), CHAIR, CFG)
    front = edge(truth, "front")
    assert front.free[0].seats == 5
    seats = [s for s in truth.seats if s.side == "front"]
    offsets = [s.offset_m for s in seats]
    assert all(front.free[0].start_m <= o <= front.free[0].end_m for o in offsets)
    assert np.all(np.diff(offsets) >= W - 1e-9)
    assert all(not set(s.overlaps) & {x.id for x in seats} for s in seats)
    # Equal gaps: between the interval's outer limits (half a box beyond its ends) and the boxes.
    iv = front.free[0]
    bounds = [iv.start_m - W / 2] + [v for o in offsets for v in (o - W / 2, o + W / 2)] + [iv.end_m + W / 2]
    gaps = np.diff(bounds)[0::2]
    assert gaps == pytest.approx(np.full(6, gaps[0]), abs=1e-9) and gaps[0] >= 0


def test_clear_floor_and_dock_pose_flags():
    # A chair pulled out 0.3 m in front of the only free place, then a wall 0.5 m in front of it.
    base = ground_truth(scene(tables=[table()]), CHAIR, CFG)
    front = next(s for s in base.seats if s.side == "front")
    assert front.floor_clear and clear_floor_blockers([], front.location, CFG) == ()
    with_chair = ground_truth(scene(tables=[table()], chairs=[{"id": "c", "x_m": 0.0, "y_m": -0.95, "yaw_deg": 90}]),
                              CHAIR, CFG)
    s = next(s for s in with_chair.seats if s.side == "front")
    assert not s.floor_clear and "c:seat" in s.floor_blockers and not s.dock_free
    with_wall = ground_truth(scene(tables=[table()], walls=[{"id": "w", "x0_m": -2, "y0_m": -1.4, "x1_m": 2,
                                                             "y1_m": -1.4}]), CHAIR, CFG)
    s = next(s for s in with_wall.seats if s.side == "front")
    assert not s.floor_clear and s.floor_blockers == ("w:wall",)
    assert s.dock_free  # the wall's face is 0.95 m out, the chair's back 0.72 m at the dock pose


def test_wheelchair_blockers_name_what_the_chair_touches():
    sc = scene(tables=[table()])
    solids = sc.solids()
    assert wheelchair_blockers(solids, CHAIR, Pose2D(0.0, -1.5, math.pi / 2)) == ()
    assert "T:top" in wheelchair_blockers(solids, CHAIR, Pose2D(0.0, -0.3, math.pi / 2))  # torso into the top
    assert "T:leg" in wheelchair_blockers(solids, CHAIR, Pose2D(-0.7, -0.55, math.pi / 2))


def test_to_dict_is_plain_data():
    truth = ground_truth(scene(tables=[table()], round_tables=[{"id": "R", "x_m": 3.0, "y_m": 0.0, "radius_m": 0.75,
                                                                 "foot_radius_m": 0.25}]), CHAIR, CFG)
    d = truth.to_dict()
    import json
    back = json.loads(json.dumps(d, allow_nan=False))
    assert back["seat_count"] == len(truth.seats) == 5
    assert back["structures"][1]["boundary"]["full_circle"] is True
    assert back["structures"][0]["seats"][0]["location"]["yaw_deg"] == pytest.approx(90.0)


# ---------------------------------------------------------------- the sweep on its own

def _blocked_by(intervals):
    return lambda x: ("o",) if any(a < x < b for a, b in intervals) else ()


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.floats(0.0, 3.0), st.floats(0.02, 0.8)), max_size=4))
def test_sweep_line_finds_the_complement_of_blocked_sets(raw):
    blocked = [(a, a + w) for a, w in raw]
    sw = sweep_line(_blocked_by(blocked), 0.0, 3.0, 0.005, 0.001)
    for a, b in sw.free:
        for x in np.linspace(a, b, 11):
            assert not _blocked_by(blocked)(x)
    # Every free sample of a fine grid lies in a reported interval, give or take the tolerance.
    for x in np.linspace(0.0, 3.0, 601):
        if not _blocked_by(blocked)(x) and not any(a - 0.0011 <= x <= b + 0.0011 for a, b in sw.free):
            # only a free gap shorter than the step may be missed
            lo = max([b for a, b in blocked if b <= x] + [0.0])
            hi = min([a for a, b in blocked if a >= x] + [3.0])
            assert hi - lo < 0.005 + 1e-9
    for a, b, names in sw.blocked:  # each holds blocked positions (a stretch may be shorter than the tolerance)
        assert names == ("o",) and any(_blocked_by(blocked)(x) for x in np.linspace(a, b, 101))


def test_sweep_line_with_nothing_to_sweep():
    assert sweep_line(lambda x: (), 0.5, 0.4, 0.005, 0.001).free == ()
    assert sweep_line(lambda x: (), 0.5, 0.5, 0.005, 0.001).free == ((0.5, 0.5),)


def test_sweep_circle_handles_an_arc_across_pi():
    blocked = lambda th: ("o",) if abs(math.remainder(th - math.pi, 2 * math.pi)) < 0.3 else ()  # noqa: E731
    sw = sweep_circle(blocked, -math.pi / 2, 2000, 1e-4)
    assert not sw.full and len(sw.free) == 1 and len(sw.blocked) == 1
    a, b = sw.free[0]
    assert -math.pi <= a < math.pi and b > a
    assert a == pytest.approx(-math.pi + 0.3, abs=2e-4) and b == pytest.approx(math.pi - 0.3, abs=2e-4)
    ba, bb, _ = sw.blocked[0]
    assert ba == pytest.approx(math.pi - 0.3, abs=2e-4) and bb - ba == pytest.approx(0.6, abs=4e-4)
    assert sweep_circle(lambda th: (), 0.0, 100, 1e-3).full
    assert sweep_circle(lambda th: ("x",), 0.0, 100, 1e-3).free == ()


# ---------------------------------------------------------------- visibility

from common.errors import InputError  # noqa: E402
from common.robot import CameraConfig  # noqa: E402
from sim.oracle import observe  # noqa: E402
from sim.visibility import box_samples, observed_fraction, observed_mask  # noqa: E402

CAM = CameraConfig()
# A level camera 0.33 m above the floor (the box's mid-height) at the origin, looking along +x:
# optical x = world -y, optical y = world -z, optical z = world x.
T_LEVEL = np.array([[0.0, 0.0, 1.0, 0.0], [-1.0, 0.0, 0.0, 0.0], [0.0, -1.0, 0.0, 0.33], [0.0, 0.0, 0.0, 1.0]])
SHAPE = (CAM.height_px, CAM.width_px)


def seen(depth, location=Pose2D(2.0, 0.0, 0.0), tol=CFG.visibility_depth_tolerance_m, T=T_LEVEL):
    pts = box_samples(location, W, D, H, CFG.visibility_samples)
    return observed_fraction(pts, depth, T, CAM.intrinsics, CAM.min_range_m, CAM.max_range_m, tol)


def test_box_samples_fill_the_box():
    loc = Pose2D(1.0, 2.0, 0.7)
    pts = box_samples(loc, W, D, H, (12, 8, 8))
    assert pts.shape == (12 * 8 * 8, 3)
    local = (pts[:, :2] - loc.xy) @ np.array([[math.cos(0.7), -math.sin(0.7)], [math.sin(0.7), math.cos(0.7)]])
    assert np.all((local[:, 0] > 0) & (local[:, 0] < D) & (np.abs(local[:, 1]) < W / 2))
    assert np.all((pts[:, 2] > 0) & (pts[:, 2] < H))
    assert np.mean(local, 0) == pytest.approx([D / 2, 0.0], abs=1e-9)


def test_a_clear_view_sees_the_whole_box():
    assert seen(np.full(SHAPE, 10.0, np.float32)) == 1.0


def test_a_wall_in_front_occludes_everything():
    assert seen(np.full(SHAPE, 1.0, np.float32)) == 0.0


def test_no_return_tells_nothing():
    assert seen(np.full(SHAPE, np.nan, np.float32)) == 0.0


def test_half_an_occluded_image_sees_half_the_box():
    depth = np.full(SHAPE, 10.0, np.float32)
    depth[:, : CAM.width_px // 2] = 1.0  # the image's left half (the world's +y side) is blocked
    assert seen(depth) == 0.5
    mask = observed_mask(box_samples(Pose2D(2.0, 0.0, 0.0), W, D, H, CFG.visibility_samples), depth, T_LEVEL,
                         CAM.intrinsics, CAM.min_range_m, CAM.max_range_m, 0.02)
    ys = box_samples(Pose2D(2.0, 0.0, 0.0), W, D, H, CFG.visibility_samples)[:, 1]
    assert np.all(mask == (ys < 0))


def test_depth_tolerance_decides_how_close_a_surface_may_be():
    # A surface exactly at the box's outer face (x = 2.0): the first layer of samples lies
    # 0.4826 / 16 = 0.030 m behind it, so it counts only with a tolerance above 3 cm.
    face = np.full(SHAPE, 2.0, np.float32)
    assert seen(face, tol=0.02) == 0.0
    assert seen(face, tol=0.05) == pytest.approx(1 / 8)


def test_out_of_range_and_behind_the_camera_are_unobserved():
    far = np.full(SHAPE, 10.0, np.float32)
    assert seen(far, location=Pose2D(4.5, 0.0, 0.0)) == 0.0  # beyond the 4.0 m range
    assert seen(far, location=Pose2D(-3.0, 0.0, math.pi)) == 0.0
    assert seen(far, location=Pose2D(0.2, 0.0, 0.0)) == 0.0  # nearer than 0.8 m


def test_visibility_rejects_bad_arrays():
    pts = box_samples(Pose2D(2.0, 0.0, 0.0), W, D, H, (2, 2, 2))
    with pytest.raises(InputError, match="2-D"):
        observed_mask(pts, np.zeros((4, 4, 3)), T_LEVEL, CAM.intrinsics, 0.8, 4.0, 0.02)
    with pytest.raises(InputError, match="4x4"):
        observed_mask(pts, np.zeros(SHAPE), np.eye(3), CAM.intrinsics, 0.8, 4.0, 0.02)
    with pytest.raises(InputError, match="counts"):
        box_samples(Pose2D(0, 0, 0), W, D, H, (0, 2, 2))


@pytest.mark.parametrize("wall", [False, True])
def test_observe_on_a_rendered_frame(wall):
    """The real camera in PyBullet: a table 2.1 m ahead is seen; a wall in between hides every seat."""
    from sim.world import World

    items = dict(tables=[table(x_m=2.2, yaw_deg=-90.0)])  # front edge at x = 1.8, facing the chair
    if wall:
        items["walls"] = [{"id": "w", "x0_m": 1.0, "y0_m": -3.0, "x1_m": 1.0, "y1_m": 3.0}]
    sc = scene(**items)
    truth = ground_truth(sc, CHAIR, CFG)
    with World(sc, CHAIR, CAM, start=Pose2D(0.0, 0.0, 0.0)) as world:
        frame = world.render(None, noise=False, width_px=320, height_px=240)
    seen_truth = observe(truth, frame.depth_m, frame.T_world_camera, frame.intrinsics, CAM)
    front = next(s for s in seen_truth.seats if s.side == "front")
    back = next(s for s in seen_truth.seats if s.side == "back")
    if wall:
        assert all(s.unobserved for s in seen_truth.seats)
    else:
        assert front.observed_fraction > 0.5 and not front.unobserved
        assert back.observed_fraction < front.observed_fraction  # seen only under the top, past the front box
