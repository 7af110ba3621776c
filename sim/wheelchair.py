"""The simulated wheelchair: a URDF generated from `WheelchairConfig` and `CameraConfig`.

Links, all hung from the base link (origin: drive-axle midpoint on the floor, x forward):
- one fixed link per body part (`WheelchairConfig.parts`: base, seat, backrest, footrest, shins,
  knees, torso) with a collision box, so a contact names the part that touched;
- two drive wheels on continuous joints about y, driven in VELOCITY_CONTROL; each meets the
  floor as a sphere, and furniture through a fixed side link holding the tyre's cylinder;
- casters as frictionless spheres on fixed joints, hanging just clear of a level floor;
- the camera link at the mast mount, in the body convention (x forward, y left, z up); positive
  pitch turns x down.

All of the chair's and user's mass sits on the base link with its inertial frame at the link
origin, so `getBasePositionAndOrientation` (which reports the inertial frame) is the base frame.
With the centre of mass on the axle at floor height the chair stands on its drive wheels without
rocking; pitching on a real chair's suspension is not modelled.
"""

from __future__ import annotations

import math
import os
import tempfile
from dataclasses import dataclass

import numpy as np
import pybullet as p

from common.robot import CameraConfig, WheelchairConfig

# Masses of links that are not the base: about 2 kg is a 14 in solid-tyre drive wheel, 0.5 kg a
# 5 in caster; fixed links only need a small positive mass.
_WHEEL_MASS_KG = 2.0
_CASTER_MASS_KG = 0.5
_FIXED_LINK_MASS_KG = 0.01
# A geared drive's motor rotor, seen at the wheel, adds its inertia times the gear ratio squared:
# about 4e-4 kg m^2 x 25^2 = 0.25 kg m^2 for a wheelchair motor. It matters numerically too: with
# only the bare wheel's 0.03 kg m^2, PyBullet's solver let the tyres skid when a saturated motor
# reversed a turn (up to 0.4 rad of yaw lost in 0.5 s over random command sequences; measured
# worst 2 mrad per 0.5 s segment with the rotor).
_ROTOR_INERTIA_KGM2 = 0.25

# Colours (RGBA) for pictures: chair frame dark grey, user blue, wheels black.
_CHAIR_RGBA = "0.25 0.25 0.28 1"
_USER_RGBA = "0.30 0.45 0.75 1"
_WHEEL_RGBA = "0.05 0.05 0.05 1"
_USER_PARTS = frozenset({"shins", "knees", "torso"})
_ROLL_TO_Y = "1.5707963 0 0"
_SIDE_SUFFIX = "_side"

# The casters hang this far above a level floor, so the drive wheels carry the chair's weight
# as a mid-wheel-drive chair's caster suspension arranges; the casters catch it when it pitches
# (by at most 0.3 degrees at 0.4 m from the axle). Six rigid contacts on one level would share
# the load arbitrarily, and PyBullet leaves the drive wheels unloaded, spinning in place.
_CASTER_GAP_M = 0.002

# Collision groups (bit masks): tyres touch only the floor, their side cylinders only furniture.
GROUP_CHAIR = 1
GROUP_FURNITURE = 2
GROUP_FLOOR = 4
GROUP_TYRE = 8
GROUP_WHEEL_SIDE = 16

CAMERA_LINK = "camera"
LEFT_WHEEL_JOINT = "wheel_left_joint"
RIGHT_WHEEL_JOINT = "wheel_right_joint"


@dataclass(frozen=True)
class ChairBody:
    """A wheelchair loaded into one PyBullet client."""

    client: int
    body_id: int
    left_wheel_joint: int
    right_wheel_joint: int
    camera_link: int
    link_names: dict  # link index -> part name ("base_link" for -1, wheel/caster/camera names, body parts)
    caster_links: tuple[int, ...]


def _inertia_box(mass: float, sx: float, sy: float, sz: float) -> str:
    ixx, iyy, izz = (mass / 12.0 * (b * b + c * c) for b, c in ((sy, sz), (sx, sz), (sx, sy)))
    return f'<inertia ixx="{ixx:.6g}" ixy="0" ixz="0" iyy="{iyy:.6g}" iyz="0" izz="{izz:.6g}"/>'


def _wheel_inertia(mass: float, radius: float, width: float, rotor: float) -> str:
    """A solid disc turning about y, plus a rotor's axial inertia (half of it on the other two axes,
    as for a disc, so the tensor stays physical)."""
    axial = mass * radius ** 2 / 2 + rotor
    radial = mass * radius ** 2 / 4 + mass * width ** 2 / 12 + rotor / 2
    return f'<inertia ixx="{radial:.6g}" ixy="0" ixz="0" iyy="{axial:.6g}" iyz="0" izz="{radial:.6g}"/>'


def _link(name: str, mass: float, inertia: str, visual: str = "", collision: str = "", xyz: str = "0 0 0",
          rpy: str = "0 0 0", rgba: str = _CHAIR_RGBA) -> str:
    origin = f'<origin xyz="{xyz}" rpy="{rpy}"/>'
    shape = ""
    if visual:
        shape += (f'<visual>{origin}<geometry>{visual}</geometry>'
                  f'<material name="{name}_mat"><color rgba="{rgba}"/></material></visual>')
    if collision:
        shape += f'<collision>{origin}<geometry>{collision}</geometry></collision>'
    return (f'<link name="{name}"><inertial><origin xyz="0 0 0"/><mass value="{mass:.6g}"/>{inertia}</inertial>'
            f'{shape}</link>')


def _joint(name: str, kind: str, child: str, xyz: str, rpy: str = "0 0 0", axis: str = "") -> str:
    ax = f'<axis xyz="{axis}"/>' if axis else ""
    return (f'<joint name="{name}" type="{kind}"><parent link="base_link"/><child link="{child}"/>'
            f'<origin xyz="{xyz}" rpy="{rpy}"/>{ax}</joint>')


def wheelchair_urdf(chair: WheelchairConfig, cam: CameraConfig) -> str:
    """The URDF text of the chair, its user and the camera link."""
    total = chair.mass_kg + chair.user_mass_kg
    top = max(pt.z1_m for pt in chair.parts)
    links = [_link("base_link", total, _inertia_box(total, chair.length_m, 2 * chair.half_width_m, top))]
    joints = []
    tiny = _inertia_box(_FIXED_LINK_MASS_KG, 0.01, 0.01, 0.01)
    for pt in chair.parts:
        box = f'<box size="{pt.x1_m - pt.x0_m:.6g} {2 * pt.half_width_m:.6g} {pt.z1_m - pt.z0_m:.6g}"/>'
        rgba = _USER_RGBA if pt.name in _USER_PARTS else _CHAIR_RGBA
        links.append(_link(pt.name, _FIXED_LINK_MASS_KG, tiny, box, box, rgba=rgba))
        joints.append(_joint(f"{pt.name}_joint", "fixed", pt.name,
                             f"{(pt.x0_m + pt.x1_m) / 2:.6g} 0 {(pt.z0_m + pt.z1_m) / 2:.6g}"))
    r, w = chair.wheel_radius_m, chair.wheel_width_m
    wheel_inertia = _wheel_inertia(_WHEEL_MASS_KG, r, w, _ROTOR_INERTIA_KGM2)
    # A cylinder's axis is its local z; roll it onto y, the wheel axle.
    tyre = f'<cylinder radius="{r:.6g}" length="{w:.6g}"/>'
    for side, sy, jname in (("left", 1, LEFT_WHEEL_JOINT), ("right", -1, RIGHT_WHEEL_JOINT)):
        xyz = f"0 {sy * chair.track_m / 2:.6g} {r:.6g}"
        # The turning wheel meets the floor as a sphere of the wheel's radius: a single contact in
        # the wheel's centre plane, so the effective track is exactly track_m (a flat cylinder
        # rocks between the two rims of its tread and turns the chair 3-5 % slower than commanded).
        links.append(_link(f"wheel_{side}", _WHEEL_MASS_KG, wheel_inertia, tyre, f'<sphere radius="{r:.6g}"/>',
                           rpy=_ROLL_TO_Y, rgba=_WHEEL_RGBA))
        joints.append(_joint(jname, "continuous", f"wheel_{side}", xyz, axis="0 1 0"))
        # What furniture touches is the tyre's true cylinder, on a link that does not turn.
        links.append(_link(f"wheel_{side}{_SIDE_SUFFIX}", _FIXED_LINK_MASS_KG, tiny, "", tyre, rpy=_ROLL_TO_Y))
        joints.append(_joint(f"wheel_{side}{_SIDE_SUFFIX}_joint", "fixed", f"wheel_{side}{_SIDE_SUFFIX}", xyz))
    cr = chair.caster_radius_m
    caster_inertia = _inertia_box(_CASTER_MASS_KG, 2 * cr, 2 * cr, 2 * cr)
    sphere = f'<sphere radius="{cr:.6g}"/>'
    for i, cx in enumerate(chair.caster_x_m):
        for side, sy in (("left", 1), ("right", -1)):
            name = f"caster_{i}_{side}"
            links.append(_link(name, _CASTER_MASS_KG, caster_inertia, sphere, sphere, rgba=_WHEEL_RGBA))
            joints.append(_joint(f"{name}_joint", "fixed", name,
                                 f"{cx:.6g} {sy * chair.caster_half_track_m:.6g} {cr + _CASTER_GAP_M:.6g}"))
    links.append(_link(CAMERA_LINK, _FIXED_LINK_MASS_KG, tiny))
    rpy = " ".join(f"{math.radians(a):.9g}" for a in (cam.roll_deg, cam.pitch_deg, cam.yaw_deg))
    joints.append(_joint(f"{CAMERA_LINK}_joint", "fixed", CAMERA_LINK,
                         f"{cam.mount_x_m:.6g} {cam.mount_y_m:.6g} {cam.mount_z_m:.6g}", rpy=rpy))
    # One element per line: PyBullet's URDF reader fails on lines longer than about 8 kB.
    return "\n".join(['<?xml version="1.0"?>', '<robot name="wheelchair">', *links, *joints, "</robot>"])


def set_static_group(client: int, body: int, is_floor: bool) -> None:
    """Collision group of a static body: the floor meets the chair and its tyres; furniture meets
    the chair and the tyres' side cylinders."""
    if is_floor:
        p.setCollisionFilterGroupMask(body, -1, GROUP_FLOOR, GROUP_CHAIR | GROUP_TYRE, physicsClientId=client)
    else:
        p.setCollisionFilterGroupMask(body, -1, GROUP_FURNITURE, GROUP_CHAIR | GROUP_WHEEL_SIDE, physicsClientId=client)


def load_wheelchair(client: int, chair: WheelchairConfig, cam: CameraConfig,
                    xyz: tuple[float, float, float], quat: tuple[float, float, float, float]) -> ChairBody:
    """Write the URDF to a temporary file, load it into `client` at the base pose, delete the file."""
    fd, path = tempfile.mkstemp(suffix=".urdf", prefix="dockassist_chair_")
    try:
        with os.fdopen(fd, "w") as f:
            f.write(wheelchair_urdf(chair, cam))
        # URDF_USE_INERTIA_FROM_FILE: keep the inertia above instead of one PyBullet derives from
        # the collision shapes.
        body = p.loadURDF(path, basePosition=xyz, baseOrientation=quat, useFixedBase=False,
                          flags=p.URDF_USE_INERTIA_FROM_FILE, physicsClientId=client)
    finally:
        os.unlink(path)
    # getBasePositionAndOrientation reports the base's inertial frame; the world reads it as the
    # base frame, which holds only while the two coincide.
    inertial_xyz = p.getDynamicsInfo(body, -1, physicsClientId=client)[3]
    if max(abs(v) for v in inertial_xyz) > 1e-9:
        raise RuntimeError(f"wheelchair base inertial frame is offset by {inertial_xyz}; it must sit at the link origin")
    names = {-1: "base_link"}
    joints = {}
    for j in range(p.getNumJoints(body, physicsClientId=client)):
        info = p.getJointInfo(body, j, physicsClientId=client)
        joints[info[1].decode()] = j
        names[j] = info[12].decode()
    by_link = {v: k for k, v in names.items()}
    left, right = joints[LEFT_WHEEL_JOINT], joints[RIGHT_WHEEL_JOINT]
    casters = tuple(j for j, n in names.items() if n.startswith("caster_"))
    for j, name in names.items():
        if j in (left, right):
            group, mask = GROUP_TYRE, GROUP_FLOOR
        elif name.endswith(_SIDE_SUFFIX):
            group, mask = GROUP_WHEEL_SIDE, GROUP_FURNITURE
        else:
            group, mask = GROUP_CHAIR, GROUP_FLOOR | GROUP_FURNITURE
        p.setCollisionFilterGroupMask(body, j, group, mask, physicsClientId=client)
    for j in casters:
        # Frictionless spheres stand in for swivel casters: they hold the chair up, never steer it.
        p.changeDynamics(body, j, lateralFriction=0.0, rollingFriction=0.0, spinningFriction=0.0,
                         physicsClientId=client)
    for j in (left, right):
        # Wheels turn only under their motors: no rolling resistance, no joint damping.
        p.changeDynamics(body, j, lateralFriction=chair.wheel_friction, rollingFriction=0.0, spinningFriction=0.0,
                         jointDamping=0.0, physicsClientId=client)
    p.changeDynamics(body, -1, linearDamping=0.0, angularDamping=0.0, physicsClientId=client)
    # Contacts report the side cylinder under the wheel's own name.
    part_names = {j: (n[: -len(_SIDE_SUFFIX)] if n.endswith(_SIDE_SUFFIX) else n) for j, n in names.items()}
    return ChairBody(client, body, left, right, by_link[CAMERA_LINK], part_names, casters)


def unicycle_to_wheels(v_mps: float, omega_radps: float, chair: WheelchairConfig) -> tuple[float, float]:
    """Wheel speeds (left, right) in rad/s for a forward speed and a turn rate (counter-clockwise positive)."""
    half = chair.track_m / 2.0
    return ((v_mps - omega_radps * half) / chair.wheel_radius_m,
            (v_mps + omega_radps * half) / chair.wheel_radius_m)


def limit_wheel_speeds(left_radps: float, right_radps: float, max_radps: float) -> tuple[float, float]:
    """Scale both wheels by the same factor so neither exceeds `max_radps`.

    Scaling (rather than clipping each wheel) keeps the ratio of the two, so the chair still
    follows the commanded curvature, only slower."""
    peak = max(abs(left_radps), abs(right_radps))
    if peak <= max_radps:
        return float(left_radps), float(right_radps)
    k = max_radps / peak
    return float(left_radps * k), float(right_radps * k)


def base_pose_from_state(pos, quat) -> tuple[np.ndarray, float]:
    """(xyz, yaw) of the base frame from PyBullet's base position and orientation.

    Yaw is the heading of the base x axis projected on the floor, so it stays right if the chair tilts."""
    R = np.array(p.getMatrixFromQuaternion(quat)).reshape(3, 3)
    return np.asarray(pos, float), math.atan2(R[1, 0], R[0, 0])
