"""Perception timings for `dockassist bench`: the whole pipeline on 640 x 480 depth frames.

Frames: a synthetic organised cloud of known geometry (perception.synthetic, always) and, when the
simulator is installed, a rendered Kinect frame of the "table_4_chairs" scene with noise. Reports
the median milliseconds of every stage and of the whole call (target: 33 ms, aim 16 ms, on the
2-core development machine). Called by the bench command; registers no subcommand.
"""

from __future__ import annotations

import statistics

import numpy as np

from common.config import load_stage
from common.robot import CameraConfig, WheelchairConfig
from perception import synthetic
from perception.config import load_perception_config
from perception.pipeline import perceive
from perception.types import CameraIntrinsics
from sim.scene import load_scene

_TARGET_MS = 33.0


def _synthetic_frame():
    k = synthetic.kinect_intrinsics(640, 480)
    T = synthetic.camera_pose(0.0, 0.0, 1.3, 0.0, 30.0)
    parts = (synthetic.rect_table(2.0, 0.0, 1.6, 0.9, yaw=0.2)
             + [synthetic.Cylinder(1.7, 0.3, 0.045, 0.74, 0.84), synthetic.Box(2.1, -0.55, 0.45, 0.45, 0.0, 0.45)])
    pts = synthetic.render(parts, T, k, noise_coeff_per_m=1.4e-3, rng=np.random.default_rng(3)).astype(np.float32)
    return pts, T, k


def _sim_frame():
    try:
        from sim.world import World  # the simulator (pybullet) is optional: without it, the synthetic frame only
    except ImportError:
        return None
    scene = load_scene("table_4_chairs")
    chair, cam = load_stage(WheelchairConfig, "wheelchair"), load_stage(CameraConfig, "camera")
    with World(scene, chair, cam, start=scene.viewpoint("0").pose) as w:
        fr = w.render(np.random.default_rng(5))
    H, W = fr.depth_m.shape
    return fr.points, fr.T_world_camera, CameraIntrinsics(*fr.intrinsics, W, H)


def _time(points, T, k, cfg, reps: int) -> dict:
    rng = np.random.default_rng(0)
    perceive(points, T, cfg, camera=k, rng=rng)  # warm-up: imports, caches
    runs = [perceive(points, T, cfg, camera=k, rng=rng) for _ in range(reps)]
    stages = sorted({s for r in runs for s in r.timings_ms})
    med = {s: round(statistics.median(r.timings_ms.get(s, 0.0) for r in runs), 2) for s in stages}
    last = runs[-1]
    return {"median_ms": med, "repetitions": reps, "structures": len(last.structures),
            "locations": len(last.candidates), "within_target": med["total"] <= _TARGET_MS}


def bench_perception(quick: bool) -> dict:
    """Median milliseconds per perception stage on 640 x 480 frames."""
    cfg = load_perception_config()
    reps = 5 if quick else 30
    out = {"target_ms": _TARGET_MS, "synthetic_640x480": _time(*_synthetic_frame(), cfg, reps)}
    frame = _sim_frame()
    if frame is not None:
        out["simulated_table_4_chairs_640x480"] = _time(*frame, cfg, reps)
    return out
