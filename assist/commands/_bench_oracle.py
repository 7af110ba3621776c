"""Ground-truth oracle timings for `dockassist bench`: free intervals, seats and visibility.

Called by the bench command (this module registers no subcommand of its own).
"""

from __future__ import annotations

import statistics
import time

import numpy as np

from assist.commands._timing import ms_summary
from common.config import load_stage
from common.robot import CameraConfig, WheelchairConfig
from common.camera_mount import camera_pose_world
from sim.oracle import ground_truth, load_oracle_config, observe
from sim.scene import load_scene, shipped_scenes


def bench_oracle(quick: bool) -> dict:
    """`ground_truth()` on every shipped scene (edges, sweeps, seats, clear-floor and dock checks) and
    `observe()` of all seats against one synthetic depth image per scene."""
    chair, cam, cfg = load_stage(WheelchairConfig, "wheelchair"), load_stage(CameraConfig, "camera"), load_oracle_config()
    reps = 1 if quick else 3
    per_scene, observe_s = {}, []
    for name in shipped_scenes():
        sc = load_scene(name)
        times = []
        for _ in range(reps):
            t0 = time.perf_counter()
            truth = ground_truth(sc, chair, cfg)
            times.append(time.perf_counter() - t0)
        per_scene[name] = {**ms_summary(times), "seats": len(truth.seats)}
        depth = np.full((cam.height_px, cam.width_px), 10.0, np.float32)  # an empty view: every sample is tested
        T = camera_pose_world(sc.wheelchair_start.pose, cam)
        t0 = time.perf_counter()
        observe(truth, depth, T, cam.intrinsics, cam)
        observe_s.append((time.perf_counter() - t0) / max(1, len(truth.seats)))
    all_ms = [v["median_ms"] for v in per_scene.values()]
    return {"quick": bool(quick), "ground_truth_per_scene": per_scene,
            "ground_truth_median_ms": round(statistics.median(all_ms), 2),
            "observe_per_seat": ms_summary(observe_s)}
