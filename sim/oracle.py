"""Ground truth for docking: where the paper's knee-space box fits under each table, from exact geometry.

For every docking structure of a scene (`RectTable`, `RoundTable`) the oracle lists its edges
(or its round boundary) and, along each, the free intervals of box-centre positions at which the
box of Jain & Argall (26 x 30 x 19 in, h x w x d), outer face on the edge, extending inward,
30 in side along the edge, from the floor up, touches no solid but the structure's own top and
stays within the edge (corners excluded). A free interval holds `seats` disjoint placements;
each seat has a location (middle of the box's outer face, yaw pointing under the table), a dock
and a staging pose, and flags for the ADA clear floor space in front of it and for the
wheelchair's body at the dock pose. `observe()` adds the fraction of each seat's box a
noise-free depth image saw (`sim.visibility`).

Frames: straight edges run counter-clockwise round the top (front, right, back, left; the front
edge from the front-left corner to the front-right one); `offset_m` of a seat is the distance of
its box centre from the edge's start. Round boundaries use the world angle of the seat's
location about the table centre.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from common.config import FieldProblem, load_stage, param
from common.geometry import Pose2D
from common.robot import CameraConfig, WheelchairConfig
from sim.oracle_sweep import Blockers, Obstacles, box_at, sweep_circle, sweep_line
from sim.scene import RectTable, RoundTable, Scene
from sim.solids import Solid, box_solid, solids_intersect
from sim.visibility import box_samples, observed_fraction

_SIDES = ("front", "right", "back", "left")
_CORNER_OF_SIDE = {"front": 2, "right": 3, "back": 0, "left": 1}  # start corner in RectTable.top_corners()


@dataclass(frozen=True)
class OracleConfig:
    """Box and clear-floor sizes of the ground truth (config/oracle.yaml cites the paper and ADA)."""

    box_height_m: float = param(0.6604, gt=0.0, le=2.0, doc="26 in (Jain & Argall, Sec. III-E)")
    box_width_m: float = param(0.762, gt=0.0, le=3.0, doc="30 in, along the edge")
    box_depth_m: float = param(0.4826, gt=0.0, le=2.0, doc="19 in, from the edge inward")
    sweep_step_m: float = param(0.005, gt=0.0, le=0.1)
    refine_tol_m: float = param(0.001, gt=0.0, le=0.1)
    clear_floor_width_m: float = param(0.762, gt=0.0, doc="ADA 305.3: 30 in")
    clear_floor_depth_m: float = param(1.219, gt=0.0, doc="ADA 305.3: 48 in")
    clear_floor_height_m: float = param(0.686, gt=0.0, doc="ADA 306.3: 27 in knee clearance")
    visibility_samples: tuple[int, int, int] = param((12, 8, 8), ge=1, le=100)
    visibility_depth_tolerance_m: float = param(0.02, ge=0.0, le=0.5)

    def check(self):
        if self.refine_tol_m > self.sweep_step_m:
            raise FieldProblem("refine_tol_m", "must not exceed sweep_step_m")


def load_oracle_config() -> OracleConfig:
    return load_stage(OracleConfig, "oracle")


@dataclass(frozen=True)
class FreeInterval:
    """Box-centre offsets along a straight edge (metres from the edge's start) where the box fits."""

    start_m: float
    end_m: float
    seats: int


@dataclass(frozen=True)
class BlockedStretch:
    start_m: float
    end_m: float
    blockers: Blockers  # "owner:part" of every solid that blocks some placement in it


@dataclass(frozen=True)
class FreeArc:
    """Angles (world, about the table centre) of box centres where the box fits; end_rad > start_rad."""

    start_rad: float
    end_rad: float
    seats: int


@dataclass(frozen=True)
class BlockedArc:
    start_rad: float
    end_rad: float
    blockers: Blockers


@dataclass(frozen=True)
class Edge:
    side: str
    start_xy: tuple[float, float]
    end_xy: tuple[float, float]
    normal_xy: tuple[float, float]  # unit, pointing under the table
    length_m: float
    free: tuple[FreeInterval, ...]
    blocked: tuple[BlockedStretch, ...]

    def location_at(self, offset_m: float) -> Pose2D:
        """The docking location whose box centre is `offset_m` from the edge's start."""
        t = (np.array(self.end_xy) - np.array(self.start_xy)) / self.length_m
        p = np.array(self.start_xy) + offset_m * t
        return Pose2D(p[0], p[1], math.atan2(self.normal_xy[1], self.normal_xy[0]))


@dataclass(frozen=True)
class Boundary:
    center_xy: tuple[float, float]
    radius_m: float
    min_spacing_rad: float  # smallest angle between the centres of two boxes that do not overlap
    full_circle: bool       # free all the way round
    free: tuple[FreeArc, ...]
    blocked: tuple[BlockedArc, ...]

    def location_at(self, angle_rad: float) -> Pose2D:
        return Pose2D(self.center_xy[0] + self.radius_m * math.cos(angle_rad),
                      self.center_xy[1] + self.radius_m * math.sin(angle_rad), angle_rad + math.pi)


@dataclass(frozen=True)
class Seat:
    """One disjoint box placement in a free interval: a place where one wheelchair can dock."""

    id: str                    # "<structure>.<side>.<k>", k counting along the edge / round the circle
    structure_id: str
    side: str                  # front / right / back / left, or round
    location: Pose2D           # middle of the box's outer face on the edge; yaw points under the table
    dock: Pose2D               # WheelchairConfig.dock_pose(location)
    staging: Pose2D            # WheelchairConfig.staging_pose(location)
    offset_m: float | None     # straight edges: box centre from the edge's start
    angle_rad: float | None    # round tables: world angle of the location about the centre
    floor_clear: bool          # ADA clear floor space in front of the edge free below the knee height
    floor_blockers: Blockers
    dock_free: bool            # the wheelchair's body at the dock pose touches nothing
    dock_blockers: Blockers
    overlaps: tuple[str, ...]  # other seats (e.g. round a corner) whose boxes overlap this one
    observed_fraction: float | None = None  # of the box volume, from observe(); None until then

    @property
    def unobserved(self) -> bool | None:
        return None if self.observed_fraction is None else self.observed_fraction == 0.0


@dataclass(frozen=True)
class StructureTruth:
    id: str
    kind: str                  # table / desk / workbench / round_table
    shape: str                 # rectangular / circular
    underside_m: float         # floor to the underside of the top
    edges: tuple[Edge, ...]    # rectangular: front, right, back, left
    boundary: Boundary | None  # circular
    seats: tuple[Seat, ...]


@dataclass(frozen=True)
class GroundTruth:
    scene: str
    config: OracleConfig
    structures: tuple[StructureTruth, ...]

    @property
    def seats(self) -> tuple[Seat, ...]:
        return tuple(s for st in self.structures for s in st.seats)

    def seat(self, seat_id: str) -> Seat:
        for s in self.seats:
            if s.id == seat_id:
                return s
        raise KeyError(seat_id)

    def to_dict(self) -> dict:
        d = _plain(self)
        d["seat_count"] = len(self.seats)
        return d


def _plain(obj):
    if isinstance(obj, Pose2D):
        return {"x_m": obj.x_m, "y_m": obj.y_m, "yaw_rad": obj.yaw_rad, "yaw_deg": math.degrees(obj.yaw_rad)}
    if dataclasses.is_dataclass(obj):
        return {f.name: _plain(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    return obj


# ---------------------------------------------------------------- placements and checks

def seat_box(location: Pose2D, cfg: OracleConfig) -> Solid:
    """The paper's box at a docking location (outer face on the edge, extending under the table)."""
    return box_at(location, cfg.box_width_m, cfg.box_depth_m, cfg.box_height_m, part="knee_box")


def placement_blockers(solids: list[Solid], location: Pose2D, cfg: OracleConfig) -> Blockers:
    """Solids the box at `location` touches ("owner:part"); empty when it is free. Scoring uses this
    for detected locations; a structure's top only counts when it reaches down into the box."""
    return Obstacles(solids, cfg.box_height_m).hits(seat_box(location, cfg))


def clear_floor_blockers(solids: list[Solid], location: Pose2D, cfg: OracleConfig) -> Blockers:
    """Solids below the knee height in the ADA clear floor space in front of the edge at `location`."""
    out = Pose2D(location.x_m, location.y_m, location.yaw_rad + math.pi)
    space = box_at(out, cfg.clear_floor_width_m, cfg.clear_floor_depth_m, cfg.clear_floor_height_m, part="clear_floor")
    return Obstacles(solids, cfg.clear_floor_height_m).hits(space)


def wheelchair_solids(chair: WheelchairConfig, base: Pose2D) -> list[Solid]:
    """The chair's collision boxes at a base pose: body parts, drive wheels and casters (as boxes
    around them)."""
    parts = [(p.name, (p.x0_m + p.x1_m) / 2, 0.0, (p.z0_m + p.z1_m) / 2, (p.x1_m - p.x0_m, 2 * p.half_width_m,
                                                                      p.z1_m - p.z0_m)) for p in chair.parts]
    r, w = chair.wheel_radius_m, chair.wheel_width_m
    for name, sy in (("wheel_left", 1), ("wheel_right", -1)):
        parts.append((name, 0.0, sy * chair.track_m / 2, r, (2 * r, w, 2 * r)))
    rc = chair.caster_radius_m
    for k, cx in enumerate(chair.caster_x_m):
        for name, sy in (("left", 1), ("right", -1)):
            parts.append((f"caster_{k}_{name}", cx, sy * chair.caster_half_track_m, rc, (2 * rc, 2 * rc, 2 * rc)))
    out = []
    for name, x, y, z, size in parts:
        c = base.compose(Pose2D(x, y, 0.0))
        out.append(box_solid("wheelchair", name, (c.x_m, c.y_m, z), size, base.yaw_rad))
    return out


def wheelchair_blockers(solids: list[Solid], chair: WheelchairConfig, base: Pose2D) -> Blockers:
    """Solids the wheelchair's body touches at `base` ("owner:part"), empty when it stands free."""
    obst = Obstacles(solids, below_m=10.0)
    return tuple(sorted({h for part in wheelchair_solids(chair, base) for h in obst.hits(part)}))


# ---------------------------------------------------------------- sweeps

def _seat_offsets(a: float, b: float, k: int, width: float) -> list[float]:
    """k box centres in [a, b]: the free length split into k + 1 equal gaps around the boxes."""
    gap = (b - a + width - k * width) / (k + 1)
    return [a - width / 2 + gap * (i + 1) + width * (i + 0.5) for i in range(k)]


def _rect_edges(table: RectTable, solids: list[Solid], cfg: OracleConfig) -> list[Edge]:
    corners = table.top_corners()
    edges = []
    for side in _SIDES:
        i = _CORNER_OF_SIDE[side]
        p0, p1 = corners[i], corners[(i + 1) % 4]
        L = float(np.hypot(*(p1 - p0)))
        t = (p1 - p0) / L
        n = np.array([-t[1], t[0]])  # corners run counter-clockwise: the left normal points inward
        yaw = math.atan2(n[1], n[0])
        mid = (p0 + p1) / 2
        region = box_at(Pose2D(mid[0], mid[1], yaw), L, cfg.box_depth_m, cfg.box_height_m)
        obst = Obstacles(solids, cfg.box_height_m, region)

        def test(s, p0=p0, t=t, yaw=yaw, obst=obst):
            q = p0 + s * t
            return obst.hits(seat_box(Pose2D(q[0], q[1], yaw), cfg))

        half = cfg.box_width_m / 2
        sw = sweep_line(test, half, L - half, cfg.sweep_step_m, cfg.refine_tol_m)
        free = tuple(FreeInterval(a, b, int(math.floor((b - a) / cfg.box_width_m + 1e-9)) + 1) for a, b in sw.free)
        blocked = tuple(BlockedStretch(a, b, names) for a, b, names in sw.blocked)
        edges.append(Edge(side, (float(p0[0]), float(p0[1])), (float(p1[0]), float(p1[1])),
                          (float(n[0]), float(n[1])), L, free, blocked))
    return edges


def min_spacing_rad(radius_m: float, width_m: float, depth_m: float) -> float:
    """Smallest angle between two boxes under a circle of `radius_m` that do not overlap.

    Two boxes at angles +-a/2 are mirror images about the bisector; they are disjoint exactly
    when each lies on its own side of it, i.e. when its inner corners (at distance R - d along its
    axis, w/2 across) do: a >= 2 atan2(w/2, R - d). When R <= d every box covers the centre, so
    no two are disjoint (2 pi)."""
    inner = radius_m - depth_m
    return 2.0 * math.pi if inner <= 0 else 2.0 * math.atan2(width_m / 2.0, inner)


def _arc_seats(extent: float, spacing: float) -> int:
    most = max(1, int(math.floor(2.0 * math.pi / spacing + 1e-9)))
    return min(int(math.floor(extent / spacing + 1e-9)) + 1, most)


def _round_boundary(table: RoundTable, solids: list[Solid], cfg: OracleConfig) -> Boundary:
    R = table.radius_m
    c = (table.x_m, table.y_m)
    obst = Obstacles(solids, cfg.box_height_m)
    bound = Boundary(c, R, min_spacing_rad(R, cfg.box_width_m, cfg.box_depth_m), False, (), ())

    def test(th):
        return obst.hits(seat_box(bound.location_at(th), cfg))

    n = max(16, math.ceil(2.0 * math.pi * R / cfg.sweep_step_m))
    sw = sweep_circle(test, -math.pi / 2, n, cfg.refine_tol_m / R)
    sp = bound.min_spacing_rad
    if sw.full:
        free = (FreeArc(-math.pi, math.pi, max(1, int(math.floor(2.0 * math.pi / sp + 1e-9)))),)
    else:
        free = tuple(FreeArc(a, b, _arc_seats(b - a, sp)) for a, b in sw.free)
    blocked = tuple(BlockedArc(a, b, names) for a, b, names in sw.blocked)
    return dataclasses.replace(bound, full_circle=sw.full, free=free, blocked=blocked)


# ---------------------------------------------------------------- assembly

def ground_truth(scene: Scene, chair: WheelchairConfig | None = None, cfg: OracleConfig | None = None) -> GroundTruth:
    """Edges, free intervals, blocked stretches and seats of every docking structure in `scene`."""
    chair = chair if chair is not None else load_stage(WheelchairConfig, "wheelchair")
    cfg = cfg if cfg is not None else load_oracle_config()
    solids = scene.solids()
    structures = []
    for st in scene.docking_structures:
        places: list[tuple[str, Pose2D, float | None, float | None]] = []
        if isinstance(st, RectTable):
            edges, boundary = tuple(_rect_edges(st, solids, cfg)), None
            for e in edges:
                for iv in e.free:
                    for s in _seat_offsets(iv.start_m, iv.end_m, iv.seats, cfg.box_width_m):
                        places.append((e.side, e.location_at(s), s, None))
            kind, shape = st.kind, "rectangular"
        else:
            edges, boundary = (), _round_boundary(st, solids, cfg)
            sp = boundary.min_spacing_rad
            for arc in boundary.free:
                if boundary.full_circle:
                    angles = [-math.pi / 2 + 2.0 * math.pi * i / arc.seats for i in range(arc.seats)]
                else:
                    angles = _seat_offsets(arc.start_rad, arc.end_rad, arc.seats, sp)
                places += [("round", boundary.location_at(a), None, float(math.remainder(a, 2 * math.pi)))
                           for a in angles]
            kind, shape = "round_table", "circular"
        seats = _make_seats(st.id, places, solids, chair, cfg)
        structures.append(StructureTruth(st.id, kind, shape, st.height_m - st.top_thickness_m,
                                         edges, boundary, seats))
    return GroundTruth(scene.name, cfg, _mark_overlaps(structures, cfg))


def _make_seats(sid, places, solids, chair, cfg) -> tuple[Seat, ...]:
    out, count = [], {}
    for side, loc, off, ang in places:
        k = count.get(side, 0)
        count[side] = k + 1
        fb = clear_floor_blockers(solids, loc, cfg)
        dock = chair.dock_pose(loc)
        db = wheelchair_blockers(solids, chair, dock)
        out.append(Seat(f"{sid}.{side}.{k}", sid, side, loc, dock, chair.staging_pose(loc), off, ang,
                        not fb, fb, not db, db, ()))
    return tuple(out)


def _mark_overlaps(structures, cfg) -> tuple[StructureTruth, ...]:
    seats = [s for st in structures for s in st.seats]
    boxes = {s.id: seat_box(s.location, cfg) for s in seats}
    over = {s.id: [] for s in seats}
    for i, a in enumerate(seats):
        for b in seats[i + 1:]:
            if solids_intersect(boxes[a.id], boxes[b.id], 1e-6):
                over[a.id].append(b.id)
                over[b.id].append(a.id)
    return tuple(dataclasses.replace(st, seats=tuple(dataclasses.replace(s, overlaps=tuple(over[s.id]))
                                                     for s in st.seats)) for st in structures)


def observe(truth: GroundTruth, depth_m: np.ndarray, T_world_camera: np.ndarray, intrinsics,
            camera: CameraConfig, **kwargs) -> GroundTruth:
    """`truth` with every seat's observed fraction from a noise-free depth image (sim.visibility).
    Extra keyword arguments go to `sim.visibility.observed_mask` (e.g. pixel_offset)."""
    cfg = truth.config

    def seen(seat: Seat) -> float:
        pts = box_samples(seat.location, cfg.box_width_m, cfg.box_depth_m, cfg.box_height_m, cfg.visibility_samples)
        return observed_fraction(pts, depth_m, T_world_camera, intrinsics, camera.min_range_m, camera.max_range_m,
                                 cfg.visibility_depth_tolerance_m, **kwargs)

    return dataclasses.replace(truth, structures=tuple(
        dataclasses.replace(st, seats=tuple(dataclasses.replace(s, observed_fraction=seen(s)) for s in st.seats))
        for st in truth.structures))
