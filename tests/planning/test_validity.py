import math

import numpy as np
import pytest
from hypothesis import assume, example, given, settings, strategies as st

from common.errors import InputError
from common.robot import WheelchairConfig
from planning.config import GridConfig
from planning.footprint import Rect, parts_in_band, part_rect, union_cover
from planning.occupancy import OccupancyGrid
from planning.validity import StateValidity
from planning_helpers import CHAIR, box, brute_valid, grid_of


def _random_grid(seed: int, n: int = 10) -> OccupancyGrid:
    rng = np.random.default_rng(seed)
    obs = []
    for k in range(n):
        c = rng.uniform(1.0, 5.0, 2)
        L, W = rng.uniform(0.025, 0.6, 2)
        z0 = [0.0, 0.71, 0.3][k % 3]
        obs.append(box(c[0], c[1], L, W, rng.uniform(0, math.pi), z0=z0, z1=z0 + 0.05 + rng.uniform(0, 0.6), label=f"b{k}"))
    return grid_of(obs, bounds=(0.0, 0.0, 6.0, 6.0))


GRIDS = {s: _random_grid(s) for s in range(3)}
VALIDITY = {s: StateValidity(g, CHAIR) for s, g in GRIDS.items()}


def test_layers_hold_the_right_parts():
    g = GRIDS[0]
    low = {p.name for p in parts_in_band(CHAIR, *g.band("low"))}
    high = {p.name for p in parts_in_band(CHAIR, *g.band("high"))}
    assert low == {p.name for p in CHAIR.parts}
    assert high == {"backrest", "torso"}       # footrest, shins, knees (z1 0.64) and seat pass under table tops


def test_union_cover_drops_only_covered_parts():
    rects = [part_rect(p) for p in CHAIR.parts]
    cover = union_cover(rects)
    assert {r.name for r in cover} == {"base", "footrest"}
    a, b = Rect("a", 0.0, 1.0, 0.5), Rect("b", 0.9, 2.0, 0.5)
    assert set(r.name for r in union_cover([a, b, Rect("c", 0.5, 1.5, 0.4)])) == {"a", "b"}
    assert set(r.name for r in union_cover([a, b, Rect("c", 0.5, 1.5, 0.6)])) == {"a", "b", "c"}  # wider: kept


@settings(max_examples=150, deadline=None)
@given(seed=st.sampled_from(sorted(GRIDS)), x=st.floats(1.0, 5.0), y=st.floats(1.0, 5.0), yaw=st.floats(-math.pi, math.pi))
@example(seed=1, x=3.75, y=1.0, yaw=0.0)   # the base's corner exactly on a cell's corner
def test_is_valid_equals_brute_force(seed, x, y, yaw):
    """Away from exact contact (a body part and a cell closer than 1e-7 m to touching, where
    floating point decides either way) the checker agrees with the brute force."""
    want = brute_valid(GRIDS[seed], CHAIR, x, y, yaw)
    assume(want == brute_valid(GRIDS[seed], CHAIR, x, y, yaw, tol_m=1e-7)
           and want == brute_valid(GRIDS[seed], CHAIR, x, y, yaw, tol_m=-1e-7))
    assert VALIDITY[seed].is_valid(x, y, yaw) == want


def test_is_valid_is_exact_at_contact_boundaries():
    """Walk from free poses toward obstacles, find the contact by bisection, and check poses just either side."""
    rng = np.random.default_rng(11)
    v, g = VALIDITY[1], GRIDS[1]
    checked = 0
    for _ in range(400):
        if checked >= 15:
            break
        x, y, yaw = rng.uniform(1.0, 5.0), rng.uniform(1.0, 5.0), rng.uniform(-math.pi, math.pi)
        if not brute_valid(g, CHAIR, x, y, yaw):
            continue
        d = rng.normal(size=2)
        d /= np.linalg.norm(d)
        far = 2.5
        if brute_valid(g, CHAIR, x + far * d[0], y + far * d[1], yaw):
            continue
        lo, hi = 0.0, far
        for _ in range(30):
            mid = 0.5 * (lo + hi)
            if brute_valid(g, CHAIR, x + mid * d[0], y + mid * d[1], yaw):
                lo = mid
            else:
                hi = mid
        # 0.1 um either side of the contact (the reference treats gaps under 1 nm as touching)
        assert v.is_valid(x + (lo - 1e-7) * d[0], y + (lo - 1e-7) * d[1], yaw)
        assert not v.is_valid(x + (hi + 1e-7) * d[0], y + (hi + 1e-7) * d[1], yaw)
        checked += 1
    assert checked >= 10


def test_knees_pass_under_a_table_top_but_the_torso_stops_at_its_edge():
    top = box(2.5, 3.0, 1.0, 1.0, z0=0.71, z1=0.74, label="top")   # x 2.0 .. 3.0 (on grid lines)
    v = StateValidity(grid_of([top]), CHAIR)
    torso_front = max(p.x1_m for p in CHAIR.parts if p.name in ("torso", "backrest"))
    edge = 2.0
    assert v.is_valid(edge - 0.2, 3.0, 0.0)                        # footrest/knees under the top
    assert v.is_valid(edge - torso_front - 1e-3, 3.0, 0.0)         # torso 1 mm short of the edge
    assert not v.is_valid(edge - torso_front + 1e-3, 3.0, 0.0)     # torso 1 mm under it
    leg = box(2.025, 3.0, 0.05, 0.05, z0=0.0, z1=0.71, label="leg")  # x 2.0 .. 2.05: LOW
    v2 = StateValidity(grid_of([leg]), CHAIR)
    assert v2.is_valid(edge - CHAIR.front_m - 1e-3, 3.0, 0.0)
    assert not v2.is_valid(edge - CHAIR.front_m + 1e-3, 3.0, 0.0)


def test_poses_outside_the_usable_area_are_invalid():
    v = StateValidity(grid_of([], bounds=(0, 0, 4, 4)), CHAIR)
    x0, y0, x1, y1 = v.bounds
    assert x0 > 0.6 and x1 < 3.4
    assert v.is_valid(2.0, 2.0, 1.0)
    assert not v.is_valid(x0 - 0.01, 2.0, 0.0)
    assert not v.is_valid(2.0, y1 + 0.01, 0.0)
    assert v.clearance_m(2.0, 2.0, 0.0) == 1.0                     # nothing within the 1 m cap


def test_clearance_matches_a_known_gap_and_is_zero_in_collision():
    wall = box(4.0, 3.0, 0.1, 4.0, z0=0.0, z1=2.0, label="wall")   # x 3.95 .. 4.05
    v = StateValidity(grid_of([wall]), CHAIR)
    # Facing the wall, footrest tip at x = 3.5: the occupied cells start at 3.95 -> gap 0.45 m.
    assert v.clearance_m(3.5 - CHAIR.front_m, 3.0, 0.0) == pytest.approx(0.45, abs=1e-9)
    assert v.clearance_m(3.96 - CHAIR.front_m, 3.0, 0.0) == 0.0
    c = [v.clearance_m(3.0, 3.0, a) for a in np.linspace(0, math.pi, 7)]
    assert all(0.0 < ci <= 1.0 for ci in c)


def test_contacts_name_the_part_and_the_obstacle():
    leg = box(2.025, 3.0, 0.05, 0.05, z0=0.0, z1=0.71, label="table leg")
    v = StateValidity(grid_of([leg]), CHAIR)
    cts = v.contacts(2.0 - 0.50, 3.0, 0.0)                          # footrest tip at 2.05: inside the leg
    assert cts and {c.part for c in cts} >= {"footrest"} and all(c.label == "table leg" for c in cts)
    assert v.contacts(1.0, 3.0, 0.0) == []


def test_first_invalid_motion_catches_an_obstacle_between_far_apart_poses():
    post = box(3.0, 3.0, 0.05, 0.05, z0=0.0, z1=1.0, label="post")
    v = StateValidity(grid_of([post]), CHAIR)
    poses = np.array([[1.0, 3.0, 0.0], [4.5, 3.0, 0.0]])            # both ends free, the chair drives through the post
    assert v.is_valid(*poses[0]) and v.is_valid(*poses[1])
    assert v.first_invalid(poses) == -1
    assert v.first_invalid_motion(poses) == 0


def test_disconnection_is_proved_only_when_walls_enclose():
    walls = [box(4.0, 2.5, 2.0, 0.1, z1=2.0), box(4.0, 4.5, 2.0, 0.1, z1=2.0),
             box(3.0, 3.5, 0.1, 2.1, z1=2.0), box(5.0, 3.5, 0.1, 2.1, z1=2.0)]
    from common.geometry import Pose2D
    inside, outside = Pose2D(4.0, 3.5, 0.0), Pose2D(1.5, 1.5, 0.0)
    v = StateValidity(grid_of(walls), CHAIR)
    assert v.surely_disconnected(outside, inside)
    v_open = StateValidity(grid_of(walls[:3]), CHAIR)              # east wall removed
    assert not v_open.surely_disconnected(outside, inside)


def test_chair_taller_than_the_map_is_refused():
    import dataclasses
    tall = dataclasses.replace(CHAIR, parts=CHAIR.parts[:-1] + (dataclasses.replace(CHAIR.parts[-1], z1_m=1.8),))
    with pytest.raises(InputError, match="head_height_m"):
        StateValidity(grid_of([]), tall)
    with pytest.raises(InputError, match="too small"):
        StateValidity(OccupancyGrid.empty((0, 0, 1.0, 1.0), GridConfig()), CHAIR)
