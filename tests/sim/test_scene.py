"""Scenes as data: the shipped scenes, the schema's checks and errors, and the scene docs."""

from __future__ import annotations

import dataclasses
import math
import re
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from common.config import PROJECT_ROOT, from_dict
from common.errors import ConfigError
from common.robot import CameraConfig, WheelchairConfig
from sim import scene as schema
from sim.oracle import ground_truth, load_oracle_config, wheelchair_blockers
from sim.scene import RectTable, RoundTable, Scene, load_scene, shipped_scenes
from tests.conftest import fuzz_settings, record_time

PAPER_SCENES = ["table_4_chairs", "desk", "desk_2_objects", "workbench", "workbench_2_objects",
                "workbench_1_object_1_chair", "round_table_3_chairs", "round_table_2_objects_3_chairs"]
CHAIR = WheelchairConfig()
CAM = CameraConfig()
ORACLE = load_oracle_config()

# Seats per scene, from the geometry in each file (box 0.762 wide, 0.4826 deep; see docs/scenes.md):
EXPECTED_SEATS = {
    # 1.8 m edges between 6 cm legs 4 cm in: 1.8 - 2 (0.10 + 0.381) = 0.838 m of travel. Chairs pushed
    # in at x = -0.45 / +0.45 block it up to 0.675 + 0.381 = 1.056 m: one seat left on each long
    # side; reaching 0.42 m under, they also block both 1.0 m ends.
    "table_4_chairs": 2,
    # Front: 0.025 m side panel to the pedestal at 1.08 m: 0.406..0.699, one seat; back: modesty panel.
    "desk": 1, "desk_2_objects": 1,
    # 2.4 m front between 7 cm legs 3 cm in: 2.4 - 2 (0.10 + 0.381) = 1.438 m: floor(1.438 / 0.762) + 1.
    "workbench": 2, "workbench_2_objects": 2,
    # A chair at x = -0.60 blocks up to 1.206 m; 1.206..1.919 holds one.
    "workbench_1_object_1_chair": 1,
    # R = 0.9: 84.8 deg per box; two pushed-in chairs leave a front arc (1) and a back arc of 88 deg (2).
    "round_table_3_chairs": 3,
    # R = 0.75: 109.9 deg per box; one pushed-in chair leaves a 192 deg arc: floor(192 / 109.9) + 1.
    "round_table_2_objects_3_chairs": 2,
    # 1.2 x 0.8 m, 5 cm legs 3 cm in: one seat per long side, none at the ends.
    "table_rotated": 2,
    # That table (1.4 m: 0.461..0.939, one per side) and a free 1.5 m round table (3).
    "two_tables": 5,
    # Front (the end chair blocks the right half), back (chair side blocked) and left end: one each.
    "room_corner": 3,
    # One narrow arc between each pair of the four legs.
    "round_table_legs": 4,
}


@pytest.fixture(scope="module")
def scenes() -> dict[str, Scene]:
    return {n: load_scene(n) for n in shipped_scenes()}


def test_the_papers_configurations_are_shipped(scenes):
    assert set(PAPER_SCENES) <= set(scenes)
    assert set(EXPECTED_SEATS) == set(scenes), "every shipped scene needs its hand-derived seat count here"


@pytest.mark.parametrize("name", sorted(EXPECTED_SEATS))
def test_shipped_scene_has_its_seats_and_a_free_start(name, scenes):
    sc = scenes[name]
    assert sc.name == name and len(sc.description) > 40
    truth = ground_truth(sc, CHAIR, ORACLE)
    assert len(truth.seats) == EXPECTED_SEATS[name]
    solids = sc.solids()
    assert wheelchair_blockers(solids, CHAIR, sc.wheelchair_start.pose) == ()
    for v in sc.viewpoints:
        assert wheelchair_blockers(solids, CHAIR, v.pose) == (), f"viewpoint {v.name}"


def _lens(pose, cam=CAM):
    return pose.xy + cam.mount_x_m * pose.heading


def _bearing_deg(pose, xy) -> float:
    v = np.asarray(xy) - _lens(pose)
    return math.degrees(math.remainder(math.atan2(v[1], v[0]) - pose.yaw_rad, 2 * math.pi))


@pytest.mark.parametrize("name", PAPER_SCENES)
def test_paper_viewpoints_face_the_structure_as_in_the_paper(name, scenes):
    sc = scenes[name]
    st_ = sc.docking_structures[0]
    names = [v.name for v in sc.viewpoints]
    if isinstance(st_, RoundTable):
        assert names == ["0"]
        assert abs(_bearing_deg(sc.viewpoint("0").pose, (st_.x_m, st_.y_m))) < 1.0
        return
    assert isinstance(st_, RectTable) and st_.length_m >= st_.width_m
    assert names == ["0", "45", "-45"]
    front_normal = st_.yaw_deg + 90.0  # the direction under the table across its front (long) edge
    corners = st_.top_corners()
    for v, offset in (("0", 0.0), ("45", 45.0), ("-45", -45.0)):
        pose = sc.viewpoint(v).pose
        assert math.remainder(math.degrees(pose.yaw_rad) - front_normal - offset, 360.0) == pytest.approx(0.0, abs=0.1)
        assert abs(_bearing_deg(pose, (st_.x_m, st_.y_m))) < 1.0  # looking at the centre
        near = min(float(np.hypot(*(c - _lens(pose)))) for c in corners)
        assert near < 3.0  # within the paper's ~3 m working range
    # Head-on, every corner of the front edge is inside the 57 deg field.
    pose = sc.viewpoint("0").pose
    front = corners[2:4]
    assert all(abs(_bearing_deg(pose, c)) < CAM.hfov_deg / 2 for c in front)


@pytest.mark.parametrize("name", sorted(EXPECTED_SEATS))
def test_shipped_furniture_follows_ada_heights(name, scenes):
    for t in scenes[name].docking_structures:
        assert 0.71 <= t.height_m <= 0.86 + 1e-9  # ADA 902.3: 28-34 in
        assert t.height_m - t.top_thickness_m >= 0.686  # ADA 306.3: 27 in knee clearance


# ---------------------------------------------------------------- errors a user sees

def write(tmp_path: Path, text: str, name: str = "s.yaml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


BAD = {
    "unknown field": ("name: s\ntables:\n  - {id: t, x_m: 0, y_m: 0, lenght_m: 1.2}\n",
                      r"tables\[0\]\.lenght_m: unknown field \(did you mean 'length_m'\?\)"),
    "negative size": ("name: s\ntables:\n  - {id: t, x_m: 0, y_m: 0, width_m: -0.8}\n",
                      r"tables\[0\]\.width_m: must be > 0\.3, got -0\.8"),
    "overlapping furniture": ("name: s\ntables:\n  - {id: t, x_m: 0, y_m: 0}\n"
                              "chairs:\n  - {id: c, x_m: 0.55, y_m: 0.0}\n",
                              r"tables\[0\]: .* of 't' overlaps .* of 'c' \(chairs\[0\]\)"),
    "two tables overlapping": ("name: s\ntables:\n  - {id: a, x_m: 0, y_m: 0}\n  - {id: b, x_m: 1.0, y_m: 0}\n",
                               r"tables\[0\]: top of 'a' overlaps top of 'b' \(tables\[1\]\)"),
    "unknown kind": ("name: s\nround_tables:\n  - {id: r, x_m: 0, y_m: 0, base: tripod}\n",
                     r"round_tables\[0\]\.base: must be one of 'pedestal', 'legs', got 'tripod'"),
    "object off its table": ("name: s\ntables:\n  - {id: t, x_m: 0, y_m: 0}\n"
                             "objects:\n  - {id: m, on: t, x_m: 0.7, y_m: 0}\n",
                             r"objects\[0\]: does not stand inside the top of 't'"),
    "object on no table": ("name: s\nobjects:\n  - {id: m, on: t, x_m: 0, y_m: 0}\n",
                           r"objects\[0\]\.on: no table with id 't'"),
    "duplicate id": ("name: s\nchairs:\n  - {id: c, x_m: 0, y_m: 0}\n  - {id: c, x_m: 3, y_m: 0}\n",
                     r"chairs\[1\]\.id: duplicate id 'c'"),
    "missing field": ("name: s\nwalls:\n  - {id: w, x0_m: 0, y0_m: 0, x1_m: 1}\n", r"walls\[0\]\.y1_m: is required"),
    "panel past the middle": ("name: s\ntables:\n  - {id: t, x_m: 0, y_m: 0, panels: [{side: front, inset_m: 0.5}]}\n",
                              r"tables\[0\]\.panels\[0\]\.inset_m: puts the panel past the middle"),
    "pedestal with no depth": ("name: s\ntables:\n  - {id: t, x_m: 0, y_m: 0, pedestals: [{end: left, inset_m: 0.4}]}\n",
                               r"tables\[0\]\.pedestals\[0\]\.inset_m: leaves the pedestal no depth"),
    "two pedestals at one end": ("name: s\ntables:\n  - {id: t, x_m: 0, y_m: 0, length_m: 2.0, "
                                 "pedestals: [{end: left}, {end: left}]}\n", r"tables\[0\]\.pedestals: two pedestals"),
    "not yaml": ("name: s\ntables:\n  - {id: t, x_m: 0\n", r"line \d+: not valid YAML"),
    "not a mapping": ("- just\n- a list\n", r"\(top level\): must be a mapping"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_scene_gives_one_line_naming_file_and_field(case, tmp_path):
    text, pattern = BAD[case]
    p = write(tmp_path, text)
    with pytest.raises(ConfigError) as e:
        load_scene(p)
    msg = str(e.value)
    assert "\n" not in msg and msg.startswith(str(p) + ": ")
    assert re.search(pattern, msg), msg


def test_missing_file_and_unknown_name(tmp_path):
    with pytest.raises(ConfigError, match=r"nope\.yaml: file not found"):
        load_scene(tmp_path / "nope.yaml")
    with pytest.raises(ConfigError, match=r"no such scene; give a path to a YAML file or one of: .*desk"):
        load_scene("no_such_scene")


def test_unknown_viewpoint_names_the_file_and_field():
    sc = load_scene("desk")
    with pytest.raises(ConfigError) as e:
        sc.viewpoint("90")
    assert str(e.value) == (f"{sc.source}: viewpoints: no viewpoint named '90' (this scene has: 0, 45, -45)")


def test_unquoted_on_key_is_the_objects_table(tmp_path):
    # YAML 1.1 reads a bare `on:` key as true; the loader maps it back for objects.
    p = write(tmp_path, "name: s\ntables:\n  - {id: t, x_m: 0, y_m: 0}\nobjects:\n  - {id: m, on: t, x_m: 0, y_m: 0}\n")
    assert load_scene(p).objects[0].on == "t"
    q = write(tmp_path, 'name: s\ntables:\n  - {id: t, x_m: 0, y_m: 0}\nobjects:\n  - {id: m, "on": t, x_m: 0, y_m: 0}\n',
              "q.yaml")
    assert load_scene(q).objects[0].on == "t"


def test_objects_stand_on_the_top(scenes):
    sc = scenes["desk_2_objects"]
    desk = sc.structure("desk")
    for s in sc.object_solids():
        assert s.z_min == pytest.approx(desk.height_m)
        assert 0.02 <= s.z_max - desk.height_m <= 0.15  # the paper's object band above the surface


# ---------------------------------------------------------------- geometry of the schema

@settings(max_examples=60, deadline=None)
@given(length=st.floats(0.31, 6.0), width=st.floats(0.31, 3.0), size=st.floats(0.0, 0.3), inset=st.floats(0.0, 0.5),
       yaw=st.floats(-180, 180), x=st.floats(-5, 5), y=st.floats(-5, 5))
def test_table_solids_stay_under_the_top(length, width, size, inset, yaw, x, y):
    spec = {"id": "t", "x_m": x, "y_m": y, "yaw_deg": yaw, "length_m": length, "width_m": width,
            "leg_size_m": size, "leg_inset_m": inset}
    try:
        t = from_dict(RectTable, spec)
    except ConfigError as e:
        assert "leg_inset_m: legs do not fit" in str(e) and 2 * (size + inset) > min(length, width)
        return
    for s in t.solids():
        assert min(s.size) > 0
        assert all(t.contains_xy(*c, margin_m=-1e-6) for c in s.footprint())
        assert s.z_max <= t.height_m + 1e-9 and s.z_min >= -1e-9


@settings(max_examples=40, deadline=None)
@given(side=st.sampled_from(["front", "back", "left", "right"]), inset=st.floats(0.0, 0.6),
       thick=st.floats(0.001, 0.1), length=st.floats(0.5, 3.0), width=st.floats(0.5, 1.5))
def test_valid_panels_have_positive_size_inside_the_top(side, inset, thick, length, width):
    spec = {"id": "t", "x_m": 0, "y_m": 0, "length_m": length, "width_m": width, "leg_size_m": 0.0,
            "panels": [{"side": side, "inset_m": inset, "thickness_m": thick}]}
    try:
        t = from_dict(RectTable, spec)
    except ConfigError as e:
        assert "panels[0].inset_m" in str(e)
        return
    panel = next(s for s in t.solids() if s.part == "panel")
    assert min(panel.size) > 0
    assert all(t.contains_xy(*c, margin_m=-1e-6) for c in panel.footprint())


# ---------------------------------------------------------------- the docs

DOC = (PROJECT_ROOT / "docs" / "scenes.md").read_text()


@pytest.mark.parametrize("cls", [schema.RectTable, schema.Panel, schema.Pedestal, schema.RoundTable, schema.Chair,
                                 schema.TableObject, schema.Wall, schema.PoseSpec, schema.Viewpoint, schema.Scene],
                         ids=lambda c: c.__name__)
def test_docs_describe_every_field(cls):
    for f in dataclasses.fields(cls):
        assert f"`{f.name}`" in DOC, f"docs/scenes.md does not describe {cls.__name__}.{f.name}"


def test_docs_example_loads(tmp_path):
    block = re.search(r"## Example\n\n```yaml\n(.*?)```", DOC, re.S).group(1)
    sc = load_scene(write(tmp_path, block))
    assert sc.name == "my_kitchen" and yaml.safe_load(block)["chairs"]
    truth = ground_truth(sc, CHAIR, ORACLE)
    assert truth.seats and wheelchair_blockers(sc.solids(), CHAIR, sc.wheelchair_start.pose) == ()


def test_docs_list_every_shipped_scene():
    for name in shipped_scenes():
        assert f"`{name}`" in DOC


# ---------------------------------------------------------------- fuzzing the loader

_SCENE_TEXTS = [(schema.SCENES_DIR / f"{n}.yaml").read_text() for n in ("table_4_chairs", "desk_2_objects",
                                                                         "round_table_legs", "room_corner")]
_YAML_VALUES = ["0", "-1", "1e308", "-1e308", "1e-300", "1e400", ".nan", "-.inf", "null", "~", "true", "'0'", "x",
                "[]", "[1, 2]", "{}", "{a: 1}", "-0.0", "3000000000", "99999999999999999999999", "'on'", "on",
                "table", "chairs", "&a 1", "*a", "!!binary aGk=", "\"\\x00\"", "|\n  text"]
# A shipped scene of up to 30 items loads in tens of milliseconds; 5 s per mutated file allows a
# shared machine a hundredfold.
_SCENE_BOUND_S = 5.0


@st.composite
def _mutated_scene(draw) -> str:
    lines = draw(st.sampled_from(_SCENE_TEXTS)).splitlines()
    for _ in range(draw(st.integers(1, 4))):
        i = draw(st.integers(0, len(lines) - 1))
        op = draw(st.sampled_from(["value", "value", "value", "drop", "repeat", "swap", "cut", "chars"]))
        if op == "value" and ":" in lines[i]:
            head, _, rest = lines[i].partition(":")
            fields = rest.split(",")
            k = draw(st.integers(0, len(fields) - 1))
            key, sep, _ = fields[k].rpartition(":")
            fields[k] = f"{key}{sep} {draw(st.sampled_from(_YAML_VALUES))}" if sep else f" {draw(st.sampled_from(_YAML_VALUES))}"
            lines[i] = head + ":" + ",".join(fields)
        elif op == "drop" and len(lines) > 1:
            lines.pop(i)
        elif op == "repeat":
            lines.insert(i, lines[i])
        elif op == "swap":
            j = draw(st.integers(0, len(lines) - 1))
            lines[i], lines[j] = lines[j], lines[i]
        elif op == "cut":
            lines = lines[:i] + [lines[i][:draw(st.integers(0, len(lines[i])))]]
        elif op == "chars":
            at = draw(st.integers(0, len(lines[i])))
            lines[i] = lines[i][:at] + draw(st.text(alphabet="{}[]:,-'\"#&*!| \t0.5e", max_size=4)) + lines[i][at:]
    return "\n".join(lines) + "\n"


@fuzz_settings(40)
@given(_mutated_scene())
def test_mutated_scene_yaml_loads_or_raises_a_config_error(tmp_path_factory, text):
    """Whatever a hand edit does to a scene file: a scene, or one line naming the file (never a traceback)."""
    p = tmp_path_factory.mktemp("scene") / "s.yaml"
    p.write_text(text)
    t = time.perf_counter()
    try:
        sc = load_scene(p)
    except ConfigError as e:
        assert "\n" not in str(e) and str(e).startswith(str(p)), str(e)
        sc = None
    record_time("load_scene", time.perf_counter() - t)
    assert time.perf_counter() - t < _SCENE_BOUND_S
    assert sc is None or isinstance(sc, Scene)
