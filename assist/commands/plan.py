"""`dockassist plan`: plan and time a docking path in a scene, on a map made from the scene's exact solids.

The start is the scene's wheelchair start, a named viewpoint (--view) or --from x,y,yaw. The goal is a
seat of the ground-truth oracle by index (see `dockassist scene NAME --json`) or a dock pose x,y,yaw;
the staging pose lies `staging_distance_m` (config/wheelchair.yaml) behind the dock pose. Angles on the
command line are in degrees.
"""

from __future__ import annotations

import sys
import time

from assist.experiments._args import pose, pose_arg, seat_index
from assist.evaluation.exact_map import scene_grid
from assist.outputs import emit_json
from common.config import load_stage
from common.errors import InputError
from common.robot import WheelchairConfig
from planning.config import load_planner_config
from planning.draw import draw_plan
from planning.planner import plan_docking
from planning.reeds_shepp import ompl_modules
from planning.validity import StateValidity
from sim.scene import load_scene


def register(sub):
    p = sub.add_parser("plan", help="plan and time a docking path in a scene (Reeds-Shepp + Ruckig)",
                       description=__doc__.splitlines()[0])
    p.add_argument("--scene", required=True, metavar="NAME|PATH", help="a shipped scene name or a scene YAML file")
    p.add_argument("--to", required=True, metavar="INDEX|x,y,yaw",
                   help="a ground-truth seat index (0, 1, ...) or a dock pose x,y,yaw (m, m, degrees)")
    p.add_argument("--from", dest="start", type=pose_arg("--from"), metavar="x,y,yaw",
                   help="start pose (m, m, degrees); default: the scene's wheelchair_start")
    p.add_argument("--view", metavar="V", help="start at the scene's viewpoint V instead")
    p.add_argument("--config", metavar="FILE", help="planner config (default: config/planner.yaml)")
    p.add_argument("--json", action="store_true", help="print the plan's summary as one JSON document")
    p.add_argument("--png", metavar="FILE", help="draw the path over the map and the motion profiles (PNG)")
    p.set_defaults(func=run)


def _goal(scene, to: str, chair: WheelchairConfig):
    if to.strip().lstrip("-").isdigit():
        from sim.oracle import ground_truth  # pybullet (a banner, and a slower --help) only when a seat is asked for
        s = seat_index(to, ground_truth(scene, chair), scene.name)
        return s.dock, s.staging, s.id
    dock = pose(to, "--to")
    return dock, dock.advanced(-chair.staging_distance_m), None


def run(args) -> int:
    if args.start is not None and args.view:
        raise InputError("give either --from or --view, not both")
    t0 = time.perf_counter()
    scene = load_scene(args.scene)
    chair = load_stage(WheelchairConfig, "wheelchair")
    cfg = load_planner_config(args.config)
    dock, staging, seat_id = _goal(scene, args.to, chair)
    start = args.start if args.start is not None else scene.start_pose(args.view or None)
    ompl_modules(cfg.search.seed)        # import OMPL and seed it here, so the plan's times are its own
    t1 = time.perf_counter()
    grid = scene_grid(scene, cfg, (start, staging, dock))
    t2 = time.perf_counter()
    validity = StateValidity(grid, chair)
    t3 = time.perf_counter()
    plan = plan_docking(validity, start, dock, staging, cfg)
    doc = {"scene": scene.name, "seat": seat_id, **plan.summary()}
    doc["time_ms"] = {"load": (t1 - t0) * 1e3, "map": (t2 - t1) * 1e3, "validity": (t3 - t2) * 1e3,
                      **{f"plan_{k}": v for k, v in plan.timings_ms.items()}}
    doc["time_ms"] = {k: round(v, 3) for k, v in doc["time_ms"].items()}
    doc["map"] = {"bounds": [round(v, 3) for v in grid.bounds], "resolution_m": grid.resolution_m,
                  "cells": [grid.rows, grid.cols], "checks": validity.checks}
    if args.png:
        where = f"seat {seat_id}" if seat_id else "dock " + ", ".join(f"{v:.2f}" for v in dock.as_tuple()[:2])
        draw_plan(plan, grid, chair, args.png, cfg.timing,
                  title=f"{scene.name}: {where} — {plan.planner}, {plan.path.length_m:.2f} m "
                        f"({plan.path.reverse_length_m:.2f} m reverse), {plan.path.cusps} cusps, "
                        f"{plan.trajectory.duration_s:.1f} s")
        print(f"wrote {args.png}", file=sys.stderr)
    if args.json:
        emit_json(doc)
    else:
        print(f"{scene.name}: {'seat ' + seat_id if seat_id else 'dock pose'} via {plan.planner}")
        print(f"  path {plan.path.length_m:.2f} m, reverse {plan.path.reverse_length_m:.2f} m, cusps {plan.path.cusps}, "
              f"duration {plan.trajectory.duration_s:.2f} s, cost {plan.cost:.2f}")
        print("  time: " + ", ".join(f"{k} {v:.1f} ms" for k, v in doc["time_ms"].items()))
    return 0
