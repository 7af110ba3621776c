"""`dockassist experiment docking`: closed-loop docking over every shipped scene and start pose,
with perception in the loop and with perfect (oracle) perception beside it."""

from __future__ import annotations

import csv
import math
import sys
import time
from pathlib import Path

import numpy as np

from common.errors import InputError


def register(sub):
    p = sub.add_parser("docking", help="closed-loop docking success and accuracy over the shipped scenes",
                       description=__doc__)
    p.add_argument("--scenes", nargs="*", help="scene names (default: every shipped scene)")
    p.add_argument("--runs", type=int, default=1, help="seeds per start pose (default 1)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--modes", nargs="*", default=["perceived", "oracle"], choices=["perceived", "oracle"])
    p.add_argument("--out", help="write episodes.csv here")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=run)


def _starts(scene):
    """Every named viewpoint, plus the scene's start pose when it differs from all of them."""
    out = [(v.name, v.pose) for v in scene.viewpoints]
    s = scene.wheelchair_start.pose
    if all(math.hypot(s.x_m - p.x_m, s.y_m - p.y_m) > 0.05 or abs(s.yaw_rad - p.yaw_rad) > 1e-3 for _, p in out):
        out.append(("start", s))
    return out


def summarise(rows: list[dict]) -> dict:
    if not rows:
        return {}
    ok = [r for r in rows if r["outcome"] == "docked"]
    lat = np.array([abs(r["lateral_error_m"]) for r in ok if r["lateral_error_m"] is not None])
    head = np.array([abs(r["heading_error_deg"]) for r in ok if r["heading_error_deg"] is not None])
    within = [r for r in ok if r["lateral_error_m"] is not None and abs(r["lateral_error_m"]) <= 0.03
              and abs(r["heading_error_deg"]) <= 2.0 and not r["collisions"]]
    return {"episodes": len(rows), "docked": len(ok), "docked_rate": len(ok) / len(rows),
            "success_within_3cm_2deg_no_collision_rate": len(within) / len(rows),
            "episodes_with_collision": sum(1 for r in rows if r["collisions"]),
            "lateral_error_m": {"median": float(np.median(lat)) if lat.size else None,
                                "p95": float(np.percentile(lat, 95)) if lat.size else None,
                                "max": float(lat.max()) if lat.size else None},
            "heading_error_deg": {"median": float(np.median(head)) if head.size else None,
                                  "p95": float(np.percentile(head, 95)) if head.size else None,
                                  "max": float(head.max()) if head.size else None},
            "outcomes": {o: sum(1 for r in rows if r["outcome"] == o) for o in sorted({r["outcome"] for r in rows})},
            "median_wall_s": float(np.median([r["wall_s"] for r in rows]))}


def run(args) -> int:
    from assist.cli import emit_json
    from assist.runner import run_episode
    from assist.stack import load_stack
    from sim.scene import load_scene, shipped_scenes
    if args.runs < 1:
        raise InputError("--runs must be at least 1")
    names = args.scenes or shipped_scenes()
    stack = load_stack()
    rows = []
    t0 = time.perf_counter()
    for name in names:
        scene = load_scene(name)
        for view, pose in _starts(scene):
            for k in range(args.runs):
                seed = args.seed + k
                for mode in args.modes:
                    r = run_episode(scene, start=pose, seed=seed, stack=stack, perception=mode)
                    row = {"scene": name, "start": view, "seed": seed, "mode": mode, "outcome": r.outcome,
                           "reason": r.reason, "seat": r.seat, "lateral_error_m": r.lateral_error_m,
                           "longitudinal_error_m": r.longitudinal_error_m, "heading_error_deg": r.heading_error_deg,
                           "collisions": ";".join(f"{c.chair_part}>{c.other_owner}:{c.other_part}" for c in r.collisions),
                           "min_clearance_m": r.min_clearance_m, "path_length_m": r.path_length_m,
                           "reverse_m": r.reverse_m, "cusps": r.cusps, "duration_s": r.duration_s,
                           "wall_s": r.wall_s, "replans": r.replans, "tries": r.tries}
                    rows.append(row)
                    lat = "-" if r.lateral_error_m is None else f"{100 * r.lateral_error_m:+.1f} cm"
                    hd = "-" if r.heading_error_deg is None else f"{r.heading_error_deg:+.2f} deg"
                    print(f"[docking] {name:32s} {view:6s} seed {seed} {mode:9s} {r.outcome:15s} {lat:>9s} {hd:>10s}"
                          f"{'  COLLISION ' + row['collisions'] if r.collisions else ''}", file=sys.stderr, flush=True)
    doc = {"modes": {m: summarise([r for r in rows if r["mode"] == m]) for m in args.modes},
           "wall_s": time.perf_counter() - t0, "episodes": rows}
    if args.out:
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        with open(out / "episodes.csv", "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
    if args.json:
        emit_json(doc)
    else:
        for m, s in doc["modes"].items():
            print(f"{m}: docked {s['docked']}/{s['episodes']} ({100 * s['docked_rate']:.1f} %), within 3 cm / 2 deg and "
                  f"no collision {100 * s['success_within_3cm_2deg_no_collision_rate']:.1f} %, collisions in "
                  f"{s['episodes_with_collision']}; lateral median {s['lateral_error_m']['median']}, max "
                  f"{s['lateral_error_m']['max']}; heading median {s['heading_error_deg']['median']}, max "
                  f"{s['heading_error_deg']['max']}")
    return 0
