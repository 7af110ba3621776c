"""`dockassist experiment faults`: every injected fault (assist/evaluation/faults.py) over scenes and
seeds, perception in the loop: outcomes, docking success (the truth's verdict) with 95 % Wilson
intervals, collisions, false successes and false docked claims, and how long the chair took to
stop after a camera fault began."""

from __future__ import annotations

import math
import sys
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from assist.evaluation.faults import FRAME_FAULTS, Fault
from assist.experiments._args import count_arg, seed_arg
from assist.experiments._tables import contact_names
from assist.outputs import emit_json, optional_folder, write_csv, writing_into
from sim.scene import load_scene

INF = math.inf
# Each fault while the chair drives: it leaves its start at about 1 s and reaches the staging pose
# of the nearest seat of a shipped scene after 4-8 s, so a fault from 2 s on meets it moving.
FAULTS = {
    "blackout 1 s": Fault("blackout", 2.0, 1.0),
    "blackout 2 s": Fault("blackout", 2.0, 2.0),
    "blackout 3 s": Fault("blackout", 2.0, 3.0),
    "blackout 6 s": Fault("blackout", 2.0, 6.0),
    "sparse frames 2 s": Fault("sparse", 2.0, 2.0, 50),
    "noise burst 2 s": Fault("noise", 2.0, 2.0, 0.05),
    "stale frames 2 s": Fault("stale", 2.0, 2.0),
    "camera pitch +2 deg": Fault("camera_pose", 0.0, INF, 2.0),
    "table lost 2 s": Fault("lose_table", 2.0, 2.0),
    "odometry bias 3 %": Fault("odometry_bias", 0.0, INF, 0.03),
    "odometry bias 6 %": Fault("odometry_bias", 0.0, INF, 0.06),
    "wheel slip 30 % 2.5 s": Fault("wheel_slip", 2.0, 2.5, 0.30),
    "obstacle in the approach": Fault("obstacle", 3.0),
    "person walks across": Fault("person", 2.0, 4.0, 1.0),
    "chair onto the seat": Fault("chair_onto_seat", 0.5),
    "planner timeout": Fault("planner_timeout"),
}
SCENES = ("table_4_chairs", "desk", "workbench", "table_rotated", "round_table_3_chairs")
SEEDS_MAX = 100
JOBS_MAX = 64


def register(sub):
    p = sub.add_parser("faults", help="docking under injected sensor, odometry, planner and world faults",
                       description=__doc__)
    p.add_argument("--scenes", nargs="*", default=list(SCENES), help=f"scene names (default: {' '.join(SCENES)})")
    p.add_argument("--faults", nargs="*", choices=list(FAULTS), metavar="NAME", help="faults by name (default: all)")
    p.add_argument("--seeds", type=count_arg("--seeds", 1, SEEDS_MAX, "seeds per scene and fault"), default=4,
                   help="seeds per scene and fault (default 4: 320 episodes)")
    p.add_argument("--seed", type=seed_arg(), default=0, help="first seed")
    p.add_argument("--jobs", type=count_arg("--jobs", 1, JOBS_MAX, "worker processes"), default=2)
    p.add_argument("--out", help="write episodes.csv here")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=run)


def run_task(task) -> dict:
    """One episode (scene, fault name, seed) as a row; runs in a worker process."""
    from assist.runner import run_episode  # deferred: a worker imports the simulator only when it runs
    scene, name, seed = task
    fault = FAULTS[name]
    t0 = time.perf_counter()
    r = run_episode(load_scene(scene), seed=seed, faults=(fault,))
    return {"scene": scene, "fault": name, "seed": seed, "outcome": r.outcome, "success": r.success,
            "claimed_docked": r.outcome == "docked", "collisions": ";".join(contact_names(r.collisions)),
            "lateral_error_m": r.lateral_error_m, "heading_error_deg": r.heading_error_deg,
            "time_to_stop_s": time_to_stop(r.track, fault) if fault.kind in FRAME_FAULTS else None,
            "duration_s": r.duration_s, "wall_s": time.perf_counter() - t0, "reason": r.reason}


def time_to_stop(track, fault: Fault, v_stop_mps: float = 0.01) -> float | None:
    """From the fault's start until the commanded speed first fell below `v_stop_mps` (0 when the
    chair stood already); None when the fault began after the episode ended."""
    t = np.asarray(track.t_s, float)
    v = np.abs(np.asarray([c[0] for c in track.cmd], float))
    after = np.flatnonzero(t >= fault.t0_s)
    if len(after) == 0:
        return None
    stopped = after[v[after] < v_stop_mps]
    return float(t[stopped[0]] - fault.t0_s) if len(stopped) else None


def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """95 % Wilson score interval of a rate k / n."""
    if n == 0:
        return (0.0, 1.0)
    p = k / n
    d = 1.0 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return (max(0.0, c - h), min(1.0, c + h))


def summarise(rows: list[dict]) -> dict:
    out = {}
    for name in dict.fromkeys(r["fault"] for r in rows):
        rs = [r for r in rows if r["fault"] == name]
        ok = sum(r["success"] for r in rs)
        stops = [r["time_to_stop_s"] for r in rs if r["time_to_stop_s"] is not None]
        out[name] = {"episodes": len(rs), "success": ok, "success_rate": ok / len(rs), "success_ci95": wilson(ok, len(rs)),
                     "outcomes": {o: sum(r["outcome"] == o for r in rs) for o in sorted({r["outcome"] for r in rs})},
                     "episodes_with_collision": sum(bool(r["collisions"]) for r in rs),
                     # success is the truth's verdict; a false success would be one outside the tolerance
                     "false_successes": sum(r["success"] and (r["lateral_error_m"] is None or abs(r["lateral_error_m"]) > 0.03
                                                              or abs(r["heading_error_deg"]) > 2.0) for r in rs),
                     "false_docked_claims": sum(r["claimed_docked"] and not r["success"] for r in rs),
                     "time_to_stop_s_max": max(stops) if stops else None,
                     "time_to_stop_s_median": float(np.median(stops)) if stops else None}
    return out


def run(args) -> int:
    scenes = [load_scene(s).name for s in args.scenes]   # a bad name fails now, in one line
    out = optional_folder(args.out)
    names = args.faults or list(FAULTS)
    tasks = [(s, f, args.seed + k) for f in names for s in scenes for k in range(args.seeds)]
    rows, t0 = [], time.perf_counter()
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        for row in pool.map(run_task, tasks):
            rows.append(row)
            print(f"[faults] {len(rows):4d}/{len(tasks)} {row['fault']:26s} {row['scene']:22s} seed {row['seed']} "
                  f"{row['outcome']:16s} {'ok' if row['success'] else '--'}", file=sys.stderr, flush=True)
    summary = summarise(rows)
    if out is not None:
        with writing_into(out):
            write_csv(rows, out / "episodes.csv")
    doc = {"scenes": scenes, "seeds": [args.seed, args.seed + args.seeds - 1], "episodes": len(rows),
           "wall_s": time.perf_counter() - t0, "faults": summary}
    if args.json:
        emit_json(doc)
    else:
        print_table(summary)
    return 0


def print_table(summary: dict) -> None:
    print(f"{'fault':26s} {'n':>4s} {'docked (95% CI)':>20s} {'collide':>7s} {'false succ':>10s} {'false claim':>11s} "
          f"{'stop max s':>10s}  outcomes")
    for name, s in summary.items():
        lo, hi = s["success_ci95"]
        stop = "-" if s["time_to_stop_s_max"] is None else f"{s['time_to_stop_s_max']:.2f}"
        outs = ", ".join(f"{k} {v}" for k, v in s["outcomes"].items())
        print(f"{name:26s} {s['episodes']:4d} {s['success']:4d} ({lo:.2f}-{hi:.2f})      {s['episodes_with_collision']:7d} "
              f"{s['false_successes']:10d} {s['false_docked_claims']:11d} {stop:>10s}  {outs}")
