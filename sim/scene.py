"""Scene description: furniture, objects, walls, the wheelchair's start and named viewpoints.

Scenes are YAML files in `config/scenes/` (documented field by field in `docs/scenes.md`).
Every piece of furniture turns into a list of `Solid`s; that one list feeds the PyBullet world,
the ground-truth oracle and the overlap check below.

Rectangular tables use a local frame at the centre of the top, on the floor: x along
`length_m`, y along `width_m`. Seen from the front (standing at -y, looking toward +y), the
sides are `front` (-y), `back` (+y), `left` (-x) and `right` (+x).

Loading is linear in the items (tests/sim/test_scene_scale.py): the overlap check pairs only solids
sharing a grid cell (sim/scene_overlap.py), libyaml parses the YAML, and this module has no `from
__future__ import annotations` on purpose: the config loader calls typing.get_type_hints per item,
which compiles string annotations anew each time (half the time of building a large scene).
"""

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np
import yaml

from common.config import CONFIG_DIR, FieldProblem, from_dict, named_yaml, param, read_yaml
from common.errors import ConfigError
from common.geometry import Pose2D, transform_points_2d
from sim.scene_overlap import first_overlap
from sim.solids import Solid, box_solid, cylinder_solid

SCENES_DIR = CONFIG_DIR / "scenes"
Side = Literal["front", "back", "left", "right"]


@dataclass(frozen=True)
class Panel:
    """A vertical board under a rectangular top along one side (modesty or side panel)."""

    side: Side
    inset_m: float = param(0.02, ge=0.0, doc="from the top's edge inward to the panel's outer face")
    thickness_m: float = param(0.018, gt=0.0, le=0.1)
    bottom_m: float = param(0.0, ge=0.0, doc="height of the panel's lower edge above the floor")


@dataclass(frozen=True)
class Pedestal:
    """A drawer pedestal standing under the top at the left or right end, blocking that part of the knee space."""

    end: Literal["left", "right"]
    width_m: float = param(0.40, gt=0.0, doc="along the table's length")
    inset_m: float = param(0.02, ge=0.0, doc="from the top's end and its front/back edges inward")


@dataclass(frozen=True)
class RectTable:
    id: str
    x_m: float = param()
    y_m: float = param()
    yaw_deg: float = param(0.0, doc="direction of the length axis, counter-clockwise from world x")
    length_m: float = param(1.2, gt=0.3, le=6.0)
    width_m: float = param(0.8, gt=0.3, le=3.0)
    height_m: float = param(0.74, gt=0.3, le=1.5, doc="floor to the top surface (ADA: 0.71 to 0.86)")
    top_thickness_m: float = param(0.03, gt=0.005, le=0.15)
    kind: Literal["table", "desk", "workbench"] = "table"
    leg_size_m: float = param(0.05, ge=0.0, le=0.3, doc="square legs at the four corners; 0 for none")
    leg_inset_m: float = param(0.03, ge=0.0, doc="from the top's edges to the legs' outer faces")
    panels: tuple[Panel, ...] = ()
    pedestals: tuple[Pedestal, ...] = ()

    @property
    def pose(self) -> Pose2D:
        return Pose2D(self.x_m, self.y_m, math.radians(self.yaw_deg))

    def check(self):
        for i, p in enumerate(self.panels):
            span, along = (self.width_m, self.length_m) if p.side in ("front", "back") else (self.length_m, self.width_m)
            if p.inset_m + p.thickness_m > span / 2:
                raise FieldProblem(f"panels[{i}].inset_m", "puts the panel past the middle of the top")
            if 2 * p.inset_m >= along:
                raise FieldProblem(f"panels[{i}].inset_m", "leaves the panel no length (it is inset from both ends)")
            if p.bottom_m >= self.height_m - self.top_thickness_m:
                raise FieldProblem(f"panels[{i}].bottom_m", "is above the underside of the top")
        if sum(p.width_m + p.inset_m for p in self.pedestals) > self.length_m:
            raise FieldProblem("pedestals", "are wider than the table")
        for i, d in enumerate(self.pedestals):
            if 2 * d.inset_m >= self.width_m:
                raise FieldProblem(f"pedestals[{i}].inset_m", "leaves the pedestal no depth (inset from front and back)")
        if len({d.end for d in self.pedestals}) != len(self.pedestals):
            raise FieldProblem("pedestals", "two pedestals at the same end")
        if 2 * (self.leg_inset_m + self.leg_size_m) > min(self.length_m, self.width_m):
            raise FieldProblem("leg_inset_m", "legs do not fit under the top")

    def solids(self) -> list[Solid]:
        L, W, H, T = self.length_m, self.width_m, self.height_m, self.top_thickness_m
        under = H - T
        local: list[tuple[str, tuple, tuple]] = [("top", (0.0, 0.0, H - T / 2), (L, W, T))]
        if self.leg_size_m > 0:
            dx = L / 2 - self.leg_inset_m - self.leg_size_m / 2
            dy = W / 2 - self.leg_inset_m - self.leg_size_m / 2
            for sx in (-1, 1):
                for sy in (-1, 1):
                    local.append(("leg", (sx * dx, sy * dy, under / 2), (self.leg_size_m, self.leg_size_m, under)))
        for p in self.panels:
            h = under - p.bottom_m
            zc = p.bottom_m + h / 2
            if p.side in ("front", "back"):
                sy = -1 if p.side == "front" else 1
                y = sy * (W / 2 - p.inset_m - p.thickness_m / 2)
                local.append(("panel", (0.0, y, zc), (L - 2 * p.inset_m, p.thickness_m, h)))
            else:
                sx = -1 if p.side == "left" else 1
                x = sx * (L / 2 - p.inset_m - p.thickness_m / 2)
                local.append(("panel", (x, 0.0, zc), (p.thickness_m, W - 2 * p.inset_m, h)))
        for d in self.pedestals:
            sx = -1 if d.end == "left" else 1
            x = sx * (L / 2 - d.inset_m - d.width_m / 2)
            local.append(("pedestal", (x, 0.0, under / 2), (d.width_m, W - 2 * d.inset_m, under)))
        yaw = math.radians(self.yaw_deg)
        out = []
        for part, c, s in local:
            xy = transform_points_2d(np.array([c[:2]]), self.x_m, self.y_m, yaw)[0]
            out.append(box_solid(self.id, part, (xy[0], xy[1], c[2]), s, yaw))
        return out

    def top_corners(self) -> np.ndarray:
        """(4,2) world corners of the top, counter-clockwise from (+x, +y)."""
        hl, hw = self.length_m / 2, self.width_m / 2
        return transform_points_2d(np.array([[hl, hw], [-hl, hw], [-hl, -hw], [hl, -hw]]),
                                   self.x_m, self.y_m, math.radians(self.yaw_deg))

    def contains_xy(self, x: float, y: float, margin_m: float = 0.0) -> bool:
        local = Pose2D(x, y, 0.0).relative_to(self.pose)
        return (abs(local.x_m) <= self.length_m / 2 - margin_m) and (abs(local.y_m) <= self.width_m / 2 - margin_m)


@dataclass(frozen=True)
class RoundTable:
    id: str
    x_m: float = param()
    y_m: float = param()
    radius_m: float = param(0.6, gt=0.2, le=2.0)
    height_m: float = param(0.74, gt=0.3, le=1.5)
    top_thickness_m: float = param(0.03, gt=0.005, le=0.15)
    base: Literal["pedestal", "legs"] = "pedestal"
    pedestal_radius_m: float = param(0.05, gt=0.0, doc="column radius (base: pedestal)")
    foot_radius_m: float = param(0.30, ge=0.0, doc="radius of the floor disc under the column (base: pedestal); 0 for none")
    foot_height_m: float = param(0.03, gt=0.0, le=0.2)
    leg_count: int = param(4, ge=3, le=8, doc="(base: legs)")
    leg_radius_m: float = param(0.025, gt=0.0, doc="(base: legs)")
    leg_offset_m: float = param(0.45, gt=0.0, doc="centre of the table to each leg's axis (base: legs)")
    leg_start_deg: float = param(45.0, doc="angle of the first leg (base: legs)")

    def check(self):
        if self.base == "legs" and self.leg_offset_m + self.leg_radius_m > self.radius_m:
            raise FieldProblem("leg_offset_m", "puts the legs outside the top")
        if self.base == "pedestal" and self.foot_radius_m > self.radius_m:
            raise FieldProblem("foot_radius_m", "is larger than the top")

    def solids(self) -> list[Solid]:
        H, T = self.height_m, self.top_thickness_m
        c = (self.x_m, self.y_m)
        out = [cylinder_solid(self.id, "top", c, self.radius_m, H - T, H)]
        if self.base == "pedestal":
            z0 = 0.0
            if self.foot_radius_m > 0:
                out.append(cylinder_solid(self.id, "foot", c, self.foot_radius_m, 0.0, self.foot_height_m))
                z0 = self.foot_height_m
            out.append(cylinder_solid(self.id, "pedestal", c, self.pedestal_radius_m, z0, H - T))
        else:
            for k in range(self.leg_count):
                a = math.radians(self.leg_start_deg) + 2 * math.pi * k / self.leg_count
                xy = (self.x_m + self.leg_offset_m * math.cos(a), self.y_m + self.leg_offset_m * math.sin(a))
                out.append(cylinder_solid(self.id, "leg", xy, self.leg_radius_m, 0.0, H - T))
        return out

    def contains_xy(self, x: float, y: float, margin_m: float = 0.0) -> bool:
        return math.hypot(x - self.x_m, y - self.y_m) <= self.radius_m - margin_m


@dataclass(frozen=True)
class Chair:
    """A four-legged chair; `yaw_deg` is the direction a person sitting on it faces."""

    id: str
    x_m: float = param(doc="centre of the seat")
    y_m: float = param()
    yaw_deg: float = param(0.0)
    seat_width_m: float = param(0.45, gt=0.2, le=1.0)
    seat_depth_m: float = param(0.45, gt=0.2, le=1.0)
    seat_height_m: float = param(0.45, gt=0.2, le=0.8, doc="floor to the top of the seat")
    seat_thickness_m: float = param(0.04, gt=0.005, le=0.15)
    back_height_m: float = param(0.85, gt=0.3, le=1.5, doc="floor to the top of the backrest")
    back_thickness_m: float = param(0.03, gt=0.005, le=0.15)
    leg_size_m: float = param(0.03, gt=0.005, le=0.1)

    def check(self):
        if self.back_height_m <= self.seat_height_m:
            raise FieldProblem("back_height_m", "must be above seat_height_m")

    def solids(self) -> list[Solid]:
        sw, sd, sh, st = self.seat_width_m, self.seat_depth_m, self.seat_height_m, self.seat_thickness_m
        lz = sh - st
        dx, dy = sd / 2 - self.leg_size_m / 2, sw / 2 - self.leg_size_m / 2
        # Local frame: x toward where the sitter faces, so the back is at -x.
        local = [("seat", (0.0, 0.0, sh - st / 2), (sd, sw, st)),
                 ("back", (-sd / 2 + self.back_thickness_m / 2, 0.0, (sh + self.back_height_m) / 2),
                  (self.back_thickness_m, sw, self.back_height_m - sh))]
        for sx in (-1, 1):
            for sy in (-1, 1):
                local.append(("leg", (sx * dx, sy * dy, lz / 2), (self.leg_size_m, self.leg_size_m, lz)))
        yaw = math.radians(self.yaw_deg)
        out = []
        for part, c, s in local:
            xy = transform_points_2d(np.array([c[:2]]), self.x_m, self.y_m, yaw)[0]
            out.append(box_solid(self.id, part, (xy[0], xy[1], c[2]), s, yaw))
        return out


@dataclass(frozen=True)
class TableObject:
    """A plate, bowl or mug standing on a table (an upright cylinder)."""

    id: str
    on: str = param(doc="id of the table it stands on")
    x_m: float = param()
    y_m: float = param()
    kind: Literal["plate", "bowl", "mug"] = "plate"
    radius_m: float = param(0.12, gt=0.02, le=0.3)
    height_m: float = param(0.025, gt=0.005, le=0.3)


@dataclass(frozen=True)
class Wall:
    id: str
    x0_m: float = param()
    y0_m: float = param()
    x1_m: float = param()
    y1_m: float = param()
    thickness_m: float = param(0.10, gt=0.01, le=1.0)
    height_m: float = param(2.5, gt=0.5, le=5.0)

    def check(self):
        if math.hypot(self.x1_m - self.x0_m, self.y1_m - self.y0_m) < 0.05:
            raise FieldProblem("x1_m", "wall is shorter than 5 cm")

    def solids(self) -> list[Solid]:
        L = math.hypot(self.x1_m - self.x0_m, self.y1_m - self.y0_m)
        yaw = math.atan2(self.y1_m - self.y0_m, self.x1_m - self.x0_m)
        c = ((self.x0_m + self.x1_m) / 2, (self.y0_m + self.y1_m) / 2, self.height_m / 2)
        return [box_solid(self.id, "wall", c, (L, self.thickness_m, self.height_m), yaw)]


@dataclass(frozen=True)
class PoseSpec:
    """A wheelchair base pose (midpoint of the drive axle on the floor)."""

    x_m: float = param()
    y_m: float = param()
    yaw_deg: float = param(0.0)

    @property
    def pose(self) -> Pose2D:
        return Pose2D(self.x_m, self.y_m, math.radians(self.yaw_deg))


@dataclass(frozen=True)
class Viewpoint:
    """A named place for the wheelchair (and so its mast camera) to look from."""

    name: str
    x_m: float = param()
    y_m: float = param()
    yaw_deg: float = param(0.0)

    @property
    def pose(self) -> Pose2D:
        return Pose2D(self.x_m, self.y_m, math.radians(self.yaw_deg))


@dataclass(frozen=True)
class Scene:
    name: str
    description: str = ""
    tables: tuple[RectTable, ...] = ()
    round_tables: tuple[RoundTable, ...] = ()
    chairs: tuple[Chair, ...] = ()
    objects: tuple[TableObject, ...] = ()
    walls: tuple[Wall, ...] = ()
    wheelchair_start: PoseSpec = PoseSpec(0.0, 0.0, 0.0)
    viewpoints: tuple[Viewpoint, ...] = ()
    source: str = ""  # file it came from; filled by the loader

    @property
    def docking_structures(self) -> tuple:
        return self.tables + self.round_tables

    def structure(self, sid: str):
        for s in self.docking_structures:
            if s.id == sid:
                return s
        raise KeyError(sid)

    def viewpoint(self, name: str) -> Viewpoint:
        for v in self.viewpoints:
            if v.name == str(name):
                return v
        known = ", ".join(v.name for v in self.viewpoints) or "none"
        raise ConfigError(self.source or self.name, "viewpoints", f"no viewpoint named {name!r} (this scene has: {known})")

    def start_pose(self, view: str | None = None):
        """Where an episode starts: the viewpoint `view` (ConfigError naming the scene file when it has
        none of that name) or, without one, the wheelchair start."""
        return self.viewpoint(view).pose if view is not None else self.wheelchair_start.pose

    def object_solids(self) -> list[Solid]:
        tops = {s.id: s.height_m for s in self.docking_structures}    # one look-up table, not a scan per object
        return [cylinder_solid(o.id, o.kind, (o.x_m, o.y_m), o.radius_m, tops[o.on], tops[o.on] + o.height_m)
                for o in self.objects]

    def solids(self) -> list[Solid]:
        out: list[Solid] = []
        for item in self.tables + self.round_tables + self.chairs + self.walls:
            out.extend(item.solids())
        return out + self.object_solids()

    def check(self):
        seen: set[str] = set()
        groups = (("tables", self.tables), ("round_tables", self.round_tables), ("chairs", self.chairs),
                  ("objects", self.objects), ("walls", self.walls))
        for gname, items in groups:
            for i, it in enumerate(items):
                if it.id in seen:
                    raise FieldProblem(f"{gname}[{i}].id", f"duplicate id {it.id!r}")
                seen.add(it.id)
        structs = {s.id: s for s in self.docking_structures}
        for i, o in enumerate(self.objects):
            if o.on not in structs:
                raise FieldProblem(f"objects[{i}].on", f"no table with id {o.on!r}")
            if not structs[o.on].contains_xy(o.x_m, o.y_m, margin_m=o.radius_m):
                raise FieldProblem(f"objects[{i}]", f"does not stand inside the top of {o.on!r}")
        names = [v.name for v in self.viewpoints]
        if len(set(names)) != len(names):
            raise FieldProblem("viewpoints", "names must be unique")
        self._check_overlaps()

    def _check_overlaps(self):
        # Objects stand on their table's top (touching, not overlapping), so they are checked too.
        solids = self.solids()
        hit = first_overlap(solids)
        if hit is not None:
            a, b = solids[hit[0]], solids[hit[1]]
            raise FieldProblem(_field_of(self, a.owner),
                               f"{a.part} of {a.owner!r} overlaps {b.part} of {b.owner!r} "
                               f"({_field_of(self, b.owner)}); move or resize one of them")


def _field_of(scene: Scene, item_id: str) -> str:
    for gname in ("tables", "round_tables", "chairs", "walls", "objects"):
        for i, it in enumerate(getattr(scene, gname)):
            if it.id == item_id:
                return f"{gname}[{i}]"
    return item_id


def scene_path(name_or_path: str | Path) -> Path:
    """A scene name (`table_4_chairs`) or a path to a YAML file."""
    return named_yaml(name_or_path, SCENES_DIR, "scene")


def _unbool_on_keys(data):
    """YAML 1.1 reads an unquoted `on:` key as the boolean true; objects' `on` field is meant."""
    if isinstance(data, dict) and isinstance(data.get("objects"), list):
        for o in data["objects"]:
            if isinstance(o, dict) and True in o and "on" not in o:
                o["on"] = o.pop(True)
    return data


def _read_scene_yaml(p: Path):
    """The YAML document, parsed by libyaml (7 times faster than PyYAML's Python parser on a scene of
    10,000 chairs: 1.1 s against 7.1 s) with the same safe constructors. Anything it cannot read
    is read again by `read_yaml`, so a missing file or a YAML error is reported as for every config."""
    loader = getattr(yaml, "CSafeLoader", None)
    if loader is None or not p.is_file():
        return read_yaml(p)
    try:
        return yaml.load(p.read_text(), Loader=loader)
    except (yaml.YAMLError, UnicodeDecodeError, OSError):
        return read_yaml(p)


def load_scene(name_or_path: str | Path) -> Scene:
    p = scene_path(name_or_path)
    return dataclasses.replace(from_dict(Scene, _unbool_on_keys(_read_scene_yaml(p)), source=str(p)), source=str(p))


def shipped_scenes() -> list[str]:
    return sorted(x.stem for x in SCENES_DIR.glob("*.yaml"))
