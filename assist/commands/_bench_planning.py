"""Planning speed: request-to-trajectory time of docking queries in three typical scenes.

Scenes (built here, like the shipped ones): a 1.2 x 0.8 m table with legs and four chairs in a room, a
desk with a side panel and a drawer pedestal against a wall, a 1.8 m round pedestal table with two chairs pushed in.
Docking goals are the oracle's free seats. Starts are drawn (seeded) 2-3 m from the dock pose:
"typical" ones in front of the seat (bearing within 60 deg of the edge's outward normal, heading
within 45 deg of the dock), "anywhere" ones at any bearing and heading. Maps are oracle-perfect
(every solid rasterised), built once per scene.
"""

from __future__ import annotations

import dataclasses
import math
import statistics
import time

import numpy as np

from assist.evaluation.exact_map import scene_grid
from common.config import from_dict, load_stage
from common.geometry import Pose2D
from common.robot import WheelchairConfig
from planning.config import load_planner_config
from planning.errors import PlanningError
from planning.planner import plan_docking
from planning.timing import _limits, _solve, time_path
from planning.validity import StateValidity
from sim.oracle import ground_truth
from sim.scene import Scene

_ROOM = [{"id": "south", "x0_m": -3.4, "y0_m": -3.5, "x1_m": 3.4, "y1_m": -3.5},
         {"id": "north", "x0_m": -3.4, "y0_m": 2.5, "x1_m": 3.4, "y1_m": 2.5},
         {"id": "west", "x0_m": -3.5, "y0_m": -3.5, "x1_m": -3.5, "y1_m": 2.5},
         {"id": "east", "x0_m": 3.5, "y0_m": -3.5, "x1_m": 3.5, "y1_m": 2.5}]

SCENES = {
    "table_4_chairs": {
        "name": "bench_table_4_chairs",
        "tables": [{"id": "table", "x_m": 0.0, "y_m": 0.0, "length_m": 1.2, "width_m": 0.8, "height_m": 0.74}],
        "chairs": [{"id": "c1", "x_m": -0.3, "y_m": 0.75, "yaw_deg": -90.0}, {"id": "c2", "x_m": 0.3, "y_m": 0.75, "yaw_deg": -90.0},
                   {"id": "c3", "x_m": -1.0, "y_m": 0.0, "yaw_deg": 0.0}, {"id": "c4", "x_m": 1.0, "y_m": 0.0, "yaw_deg": 180.0}],
        "walls": _ROOM},
    "desk": {
        "name": "bench_desk",
        "tables": [{"id": "desk", "kind": "desk", "x_m": 0.0, "y_m": 0.0, "length_m": 1.5, "width_m": 0.75, "height_m": 0.74,
                    "leg_size_m": 0.0, "panels": [{"side": "left", "inset_m": 0.0, "thickness_m": 0.025},
                                                  {"side": "back", "inset_m": 0.05, "bottom_m": 0.2}],
                    "pedestals": [{"end": "right", "width_m": 0.40}]}],
        "walls": [{"id": "wall", "x0_m": -3.0, "y0_m": 0.475, "x1_m": 3.0, "y1_m": 0.475}]},
    "round_table": {
        "name": "bench_round_table",
        "round_tables": [{"id": "round", "x_m": 0.0, "y_m": 0.0, "radius_m": 0.9, "height_m": 0.74,
                          "pedestal_radius_m": 0.06, "foot_radius_m": 0.30}],
        "chairs": [{"id": "c1", "x_m": -0.672, "y_m": 0.245, "yaw_deg": -20.0},
                   {"id": "c2", "x_m": 0.672, "y_m": 0.245, "yaw_deg": 200.0}]},
}


def _starts(v: StateValidity, dock: Pose2D, rng: np.random.Generator, n: int, typical: bool) -> list[Pose2D]:
    out, tries = [], 0
    outward = dock.yaw_rad + math.pi
    while len(out) < n and tries < 200 * n:
        tries += 1
        r = rng.uniform(2.0, 3.0)
        bearing = outward + (rng.uniform(-1, 1) * math.radians(60) if typical else rng.uniform(-math.pi, math.pi))
        x, y = dock.x_m + r * math.cos(bearing), dock.y_m + r * math.sin(bearing)
        toward = math.atan2(dock.y_m - y, dock.x_m - x)
        yaw = toward + rng.uniform(-1, 1) * math.radians(45) if typical else rng.uniform(-math.pi, math.pi)
        if v.is_valid(x, y, yaw):
            out.append(Pose2D(x, y, yaw))
    return out


def _stats(ms: list[float]) -> dict:
    if not ms:
        return {"n": 0}
    a = np.array(ms)
    return {"n": len(ms), "median_ms": round(float(np.median(a)), 2), "p90_ms": round(float(np.percentile(a, 90)), 2),
            "max_ms": round(float(a.max()), 2)}


def _check_rate(v: StateValidity, rng: np.random.Generator, n: int) -> dict:
    b = v.bounds
    P = np.c_[rng.uniform(b[0], b[2], n), rng.uniform(b[1], b[3], n), rng.uniform(-math.pi, math.pi, n)].tolist()
    t = time.perf_counter()
    ok = [v.is_valid(*p) for p in P]
    us = (time.perf_counter() - t) / n * 1e6
    near = [p for p, o in zip(P, ok) if o and v.clearance_m(*p, cap_m=0.1) < 0.05][:300]
    t = time.perf_counter()
    for p in near:
        v.is_valid(*p)
    us_near = (time.perf_counter() - t) / max(1, len(near)) * 1e6
    return {"uniform_us": round(us, 2), "within_5cm_us": round(us_near, 2), "within_5cm_n": len(near)}


def _ruckig_us(plans, cfg) -> float:
    per, n = 0.0, 0
    for plan in plans[:20]:
        for pc in plan.trajectory.pieces:
            lim = _limits(cfg.timing, pc.kind)
            lim = dataclasses.replace(lim, a_max_mps2=pc.a_max_mps2, j_max_mps3=pc.j_max_mps3)
            t = time.perf_counter()
            for _ in range(20):
                _solve(pc.length_m, pc.v_cap_mps, lim, pc.v_start_mps, pc.v_end_mps)
            per += (time.perf_counter() - t) / 20
            n += 1
    return round(per / max(1, n) * 1e6, 2)


def _run(cfg, chair, n_per_scene: int, seed: int, with_detail: bool):
    rng = np.random.default_rng(seed)
    out, plans = {}, []
    all_typ, all_any = [], []
    for name, doc in SCENES.items():
        scene = from_dict(Scene, doc)
        seats = [s for s in ground_truth(scene, chair).seats if s.dock_free]
        t0 = time.perf_counter()
        grid = scene_grid(scene, cfg, [p for s in seats for p in (s.dock, s.staging)])
        t1 = time.perf_counter()
        v = StateValidity(grid, chair)
        t2 = time.perf_counter()
        res = {"seats": len(seats), "map_ms": round((t1 - t0) * 1e3, 2), "validity_ms": round((t2 - t1) * 1e3, 2),
               "cells": grid.rows * grid.cols}
        if with_detail:
            res["is_valid"] = _check_rate(v, rng, 5000)
        for kind, store in (("typical", all_typ), ("anywhere", all_any)):
            ms, sources, fails, checks, durations = [], {}, {}, [], []
            for k in range(n_per_scene):
                seat = seats[k % len(seats)]
                starts = _starts(v, seat.dock, rng, 1, kind == "typical")
                if not starts:
                    continue
                c0 = v.checks
                t = time.perf_counter()
                try:
                    plan = plan_docking(v, starts[0], seat.dock, seat.staging, cfg)
                except PlanningError as e:
                    fails[type(e).__name__] = fails.get(type(e).__name__, 0) + 1
                    continue
                finally:
                    elapsed = (time.perf_counter() - t) * 1e3
                ms.append(elapsed)
                checks.append(v.checks - c0)
                durations.append(plan.trajectory.duration_s)
                src = plan.planner.split("+")[0]
                sources[src] = sources.get(src, 0) + 1
                plans.append(plan)
            store += ms
            res[kind] = {**_stats(ms), "planners": sources, "failures": fails,
                         "median_checks": int(statistics.median(checks)) if checks else 0,
                         "median_duration_s": round(statistics.median(durations), 2) if durations else None}
        out[name] = res
    return out, plans, all_typ, all_any


def bench_planning(quick: bool) -> dict:
    cfg = load_planner_config()
    chair = load_stage(WheelchairConfig, "wheelchair")
    n = 8 if quick else 40
    _run(cfg, chair, 1, 99, False)                     # warm up: imports, OMPL seeding
    scenes, plans, typ, anyw = _run(cfg, chair, n, 1, True)
    doc = {"target": "median request-to-trajectory <= 20 ms for typical docking queries",
           "typical": _stats(typ), "anywhere": _stats(anyw), "scenes": scenes,
           "ruckig_us_per_piece": _ruckig_us(plans, cfg)}
    t = time.perf_counter()
    for p in plans[:20]:
        time_path(p.path, cfg.timing)
    doc["time_path_ms"] = round((time.perf_counter() - t) / max(1, min(20, len(plans))) * 1e3, 3)
    if not quick:   # the turning radius against success, speed and drive time over the same scenes
        sweep = {}
        for rho in (0.3, 0.5, 0.8):
            c = dataclasses.replace(cfg, search=dataclasses.replace(cfg.search, turning_radius_m=rho))
            sc, _, t_ms, a_ms = _run(c, chair, 16, 5, False)
            sweep[str(rho)] = {
                "typical": _stats(t_ms), "anywhere": _stats(a_ms),
                "failures": sum(sum(s[k]["failures"].values()) for s in sc.values() for k in ("typical", "anywhere")),
                "median_duration_s": {k: statistics.median([s[k]["median_duration_s"] for s in sc.values()
                                                            if s[k]["median_duration_s"] is not None])
                                      for k in ("typical", "anywhere")}}
        doc["turning_radius_sweep"] = sweep
    return doc
