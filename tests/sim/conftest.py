"""Shared fixtures for the simulator tests: scenes with known geometry built in code."""

from __future__ import annotations

import dataclasses

import pytest

from common.config import from_dict, load_stage
from common.robot import CameraConfig, WheelchairConfig
from sim.scene import Scene


def _make_scene(**items) -> Scene:
    return from_dict(Scene, {"name": "test", **items})


def _wall_ahead(distance_m: float, cam: CameraConfig, half_length_m: float = 4.0) -> Scene:
    thick = 0.10
    x = cam.mount_x_m + distance_m + thick / 2
    return _make_scene(walls=[{"id": "wall", "x0_m": x, "y0_m": -half_length_m, "x1_m": x, "y1_m": half_length_m,
                               "thickness_m": thick, "height_m": 3.0}])


@pytest.fixture(scope="session")
def make_scene():
    """A validated scene from keyword lists, e.g. make_scene(tables=[{...}], walls=[{...}])."""
    return _make_scene


@pytest.fixture(scope="session")
def wall_ahead():
    """wall_ahead(distance_m, cam): a wall across x whose face is `distance_m` ahead of the lens of a
    chair at the origin facing +x (lens at x = cam.mount_x_m)."""
    return _wall_ahead


@pytest.fixture(scope="session")
def chair_cfg() -> WheelchairConfig:
    return load_stage(WheelchairConfig, "wheelchair")


@pytest.fixture(scope="session")
def cam_cfg() -> CameraConfig:
    return load_stage(CameraConfig, "camera")


@pytest.fixture(scope="session")
def level_cam(cam_cfg) -> CameraConfig:
    """The configured camera, looking straight ahead (no pitch): a wall ahead is fronto-parallel."""
    return dataclasses.replace(cam_cfg, pitch_deg=0.0, roll_deg=0.0, yaw_deg=0.0)


@pytest.fixture
def empty_scene() -> Scene:
    return _make_scene()


@pytest.fixture
def table_scene() -> Scene:
    """One 1.2 x 0.8 m table, 0.74 m high, spanning x 1.9..3.1 and y -0.4..0.4 (a chair at the origin faces it)."""
    return _make_scene(tables=[{"id": "t1", "x_m": 2.5, "y_m": 0.0, "yaw_deg": 0.0, "length_m": 1.2, "width_m": 0.8,
                               "height_m": 0.74, "top_thickness_m": 0.03, "leg_size_m": 0.05, "leg_inset_m": 0.03}])
