"""Static PyBullet bodies for the floor and for every `Solid` of a scene.

One body per solid, so a contact names its owner (the furniture id) and part ("leg", "top", ...).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import pybullet as p

from sim.scene import Scene
from sim.solids import Solid
from sim.wheelchair import set_static_group

FLOOR_OWNER = "floor"
# The floor: a slab whose top is z = 0, large enough that no scene reaches its edge.
_FLOOR_HALF_SIZE_M = 50.0
_FLOOR_HALF_THICKNESS_M = 0.5
# Friction of static bodies. Bullet multiplies the two bodies' coefficients, so with 1.0 here a
# wheel's `wheel_friction` is the effective tyre-floor coefficient.
_STATIC_FRICTION = 1.0

# Colours for pictures (RGBA).
_RGBA = {
    "floor": (0.82, 0.82, 0.80, 1.0),
    "table": (0.62, 0.44, 0.26, 1.0),
    "desk": (0.55, 0.55, 0.58, 1.0),
    "workbench": (0.72, 0.60, 0.40, 1.0),
    "round_table": (0.66, 0.50, 0.32, 1.0),
    "chair": (0.35, 0.22, 0.14, 1.0),
    "wall": (0.92, 0.91, 0.87, 1.0),
    "plate": (0.97, 0.97, 0.97, 1.0),
    "bowl": (0.85, 0.90, 0.97, 1.0),
    "mug": (0.75, 0.15, 0.15, 1.0),
}
_LEG_DARKEN = 0.75  # legs, panels and pedestals a shade darker than the top


@dataclass(frozen=True)
class BodyTag:
    owner: str  # furniture id, or "floor"
    part: str
    kind: str   # "table", "desk", "workbench", "round_table", "chair", "wall", "plate", "bowl", "mug", "floor"


def owner_kinds(scene: Scene) -> dict[str, str]:
    kinds = {t.id: t.kind for t in scene.tables}
    kinds.update({t.id: "round_table" for t in scene.round_tables})
    kinds.update({c.id: "chair" for c in scene.chairs})
    kinds.update({w.id: "wall" for w in scene.walls})
    kinds.update({o.id: o.kind for o in scene.objects})
    return kinds


def _rgba(kind: str, part: str) -> list[float]:
    r, g, b, a = _RGBA.get(kind, (0.6, 0.6, 0.6, 1.0))
    k = _LEG_DARKEN if part in ("leg", "panel", "pedestal", "foot") else 1.0
    return [r * k, g * k, b * k, a]


def add_floor(client: int) -> int:
    he = [_FLOOR_HALF_SIZE_M, _FLOOR_HALF_SIZE_M, _FLOOR_HALF_THICKNESS_M]
    col = p.createCollisionShape(p.GEOM_BOX, halfExtents=he, physicsClientId=client)
    vis = p.createVisualShape(p.GEOM_BOX, halfExtents=he, rgbaColor=list(_RGBA["floor"]), physicsClientId=client)
    body = p.createMultiBody(0, col, vis, basePosition=[0, 0, -_FLOOR_HALF_THICKNESS_M], physicsClientId=client)
    p.changeDynamics(body, -1, lateralFriction=_STATIC_FRICTION, physicsClientId=client)
    set_static_group(client, body, is_floor=True)
    return body


def add_solid(client: int, solid: Solid, kind: str) -> int:
    rgba = _rgba(kind, solid.part)
    if solid.kind == "box":
        he = [s / 2.0 for s in solid.size]
        col = p.createCollisionShape(p.GEOM_BOX, halfExtents=he, physicsClientId=client)
        vis = p.createVisualShape(p.GEOM_BOX, halfExtents=he, rgbaColor=rgba, physicsClientId=client)
    else:
        r, h = solid.radius_m, solid.size[2]
        # PyBullet names a cylinder's length `height` for collision shapes but `length` for visual ones.
        col = p.createCollisionShape(p.GEOM_CYLINDER, radius=r, height=h, physicsClientId=client)
        vis = p.createVisualShape(p.GEOM_CYLINDER, radius=r, length=h, rgbaColor=rgba, physicsClientId=client)
    quat = p.getQuaternionFromEuler([0.0, 0.0, solid.yaw_rad])
    body = p.createMultiBody(0, col, vis, basePosition=list(solid.center), baseOrientation=quat, physicsClientId=client)
    p.changeDynamics(body, -1, lateralFriction=_STATIC_FRICTION, physicsClientId=client)
    set_static_group(client, body, is_floor=False)
    return body


def build_static_world(client: int, scene: Scene) -> tuple[int, dict[int, BodyTag]]:
    """Add the floor and every solid of `scene`; returns (floor body id, body id -> tag)."""
    floor = add_floor(client)
    tags = {floor: BodyTag(FLOOR_OWNER, "floor", "floor")}
    kinds = owner_kinds(scene)
    for s in scene.solids():
        if not all(math.isfinite(v) for v in (*s.center, *s.size, s.yaw_rad)):
            raise ValueError(f"solid {s.part} of {s.owner!r} has a non-finite dimension")
        kind = kinds.get(s.owner, "")
        tags[add_solid(client, s, kind)] = BodyTag(s.owner, s.part, kind)
    return floor, tags
