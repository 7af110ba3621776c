"""Simulator timings for `dockassist bench`: world construction, depth frames, physics steps.

Called by the bench command (this module registers no subcommand of its own).
"""

from __future__ import annotations

import time

import numpy as np

from assist.commands._timing import ms_summary
from common.config import from_dict
from sim.scene import SCENES_DIR, Scene, load_scene
from sim.world import World

_SCENE = "table_4_chairs"
# Used when the shipped scene file is missing: the same dining table with four chairs.
_FALLBACK = {
    "name": _SCENE,
    "tables": [{"id": "table", "x_m": 0.0, "y_m": 0.0, "length_m": 1.8, "width_m": 1.0, "height_m": 0.75,
                "leg_size_m": 0.06, "leg_inset_m": 0.04}],
    "chairs": [{"id": "chair_front_left", "x_m": -0.45, "y_m": -0.31, "yaw_deg": 90.0},
               {"id": "chair_back_right", "x_m": 0.45, "y_m": 0.31, "yaw_deg": -90.0},
               {"id": "chair_front_right", "x_m": 0.45, "y_m": -0.98, "yaw_deg": 80.0},
               {"id": "chair_back_left", "x_m": -0.45, "y_m": 0.98, "yaw_deg": -100.0}],
    "wheelchair_start": {"x_m": 0.0, "y_m": -2.1, "yaw_deg": 90.0},
}
_RESOLUTIONS = ((640, 480), (320, 240))


def _scene() -> Scene:
    if (SCENES_DIR / f"{_SCENE}.yaml").exists():
        return load_scene(_SCENE)
    return from_dict(Scene, _FALLBACK)


def bench_sim(quick: bool) -> dict:
    """Median wall-clock times of the simulator's hot paths on a shipped-looking scene.

    Frames are rendered with Kinect noise on and turned into a world-frame cloud (what an episode
    does at every perception update). Physics steps run with the chair driving an arc."""
    scene = _scene()
    frames = 3 if quick else 10
    steps = 480 if quick else 4800
    builds = []
    for _ in range(3 if quick else 5):
        t0 = time.perf_counter()
        World(scene).close()
        builds.append(time.perf_counter() - t0)
    out: dict = {"scene": scene.name, "quick": bool(quick), "world_build": ms_summary(builds), "render_cloud": {}}
    rng = np.random.default_rng(0)
    with World(scene) as w:
        w.step(24)
        for W, H in _RESOLUTIONS:
            times, points = [], 0
            w.render(rng, width_px=W, height_px=H)  # warm-up: first-call allocations
            for _ in range(frames):
                t0 = time.perf_counter()
                cloud = w.render(rng, width_px=W, height_px=H).world_points()
                times.append(time.perf_counter() - t0)
                points = len(cloud)
            out["render_cloud"][f"{W}x{H}"] = {**ms_summary(times), "points": points}
        w.drive(0.4, 0.3)
        t0 = time.perf_counter()
        w.step(steps)
        dt = time.perf_counter() - t0
    out["physics"] = {"steps": steps, "time_step_s": w.time_step_s, "steps_per_s": round(steps / dt, 1),
                      "real_time_factor": round(steps * w.time_step_s / dt, 1)}
    return out
