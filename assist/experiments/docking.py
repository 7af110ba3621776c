"""`dockassist experiment docking`: closed-loop docking over every shipped scene and start pose,
with perception in the loop and with perfect (oracle) perception beside it."""

from __future__ import annotations

import sys
import time

from assist.experiments._args import count_arg, seed_arg
from assist.evaluation.views import starts
from assist.experiments._tables import contact_names, stats
from assist.outputs import emit_json, optional_folder, write_csv, writing_into
from sim.scene import load_scene, shipped_scenes

RUNS_MAX = 100   # seeds per start: each runs every start pose of every scene in both modes


def register(sub):
    p = sub.add_parser("docking", help="closed-loop docking success and accuracy over the shipped scenes",
                       description=__doc__)
    p.add_argument("--scenes", nargs="*", help="scene names (default: every shipped scene)")
    p.add_argument("--runs", type=count_arg("--runs", 1, RUNS_MAX, "seeds per start pose; more run for days"), default=1,
                   help="seeds per start pose (default 1)")
    p.add_argument("--seed", type=seed_arg(), default=0)
    p.add_argument("--modes", nargs="*", default=["perceived", "oracle"], choices=["perceived", "oracle"])
    p.add_argument("--out", help="write episodes.csv here")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=run)


def summarise(rows: list[dict]) -> dict:
    if not rows:
        return {}
    ok = [r for r in rows if r["outcome"] == "docked"]
    within = [r for r in ok if r["lateral_error_m"] is not None and abs(r["lateral_error_m"]) <= 0.03
              and abs(r["heading_error_deg"]) <= 2.0 and not r["collisions"]]
    return {"episodes": len(rows), "docked": len(ok), "docked_rate": len(ok) / len(rows),
            "success_within_3cm_2deg_no_collision_rate": len(within) / len(rows),
            "episodes_with_collision": sum(1 for r in rows if r["collisions"]),
            "lateral_error_m": _abs_stats(r["lateral_error_m"] for r in ok),
            "heading_error_deg": _abs_stats(r["heading_error_deg"] for r in ok),
            "outcomes": {o: sum(1 for r in rows if r["outcome"] == o) for o in sorted({r["outcome"] for r in rows})},
            "median_wall_s": stats([r["wall_s"] for r in rows], "median", count=False)["median"]}


def _abs_stats(values) -> dict:
    return stats([abs(v) for v in values if v is not None], "median", "p95", "max", count=False)


def _row(name: str, view: str, seed: int, mode: str, r) -> dict:
    return {"scene": name, "start": view, "seed": seed, "mode": mode, "outcome": r.outcome,
            "reason": r.reason, "seat": r.seat, "lateral_error_m": r.lateral_error_m,
            "longitudinal_error_m": r.longitudinal_error_m, "heading_error_deg": r.heading_error_deg,
            "collisions": ";".join(contact_names(r.collisions)),
            "min_clearance_m": r.min_clearance_m, "path_length_m": r.path_length_m,
            "reverse_m": r.reverse_m, "cusps": r.cusps, "duration_s": r.duration_s,
            "wall_s": r.wall_s, "replans": r.replans, "tries": r.tries}


def _progress(row: dict, r) -> None:
    lat = "-" if r.lateral_error_m is None else f"{100 * r.lateral_error_m:+.1f} cm"
    hd = "-" if r.heading_error_deg is None else f"{r.heading_error_deg:+.2f} deg"
    print(f"[docking] {row['scene']:32s} {row['start']:6s} seed {row['seed']} {row['mode']:9s} {r.outcome:15s} "
          f"{lat:>9s} {hd:>10s}{'  COLLISION ' + row['collisions'] if r.collisions else ''}", file=sys.stderr, flush=True)


def run(args) -> int:
    # The simulator and the docking stack are imported when episodes run: pybullet prints a banner, and
    # both would slow `dockassist --help`.
    from assist.runner import run_episode
    from assist.stack import load_stack  # the docking stack: slow to import, not needed for --help

    out_dir = optional_folder(args.out)  # before the episodes: a bad folder fails now, not after them
    names = args.scenes or shipped_scenes()
    stack = load_stack()
    rows = []
    t0 = time.perf_counter()
    for name in names:
        scene = load_scene(name)
        for view, pose in starts(scene):
            for k in range(args.runs):
                seed = args.seed + k
                for mode in args.modes:
                    r = run_episode(scene, start=pose, seed=seed, stack=stack, perception=mode)
                    rows.append(_row(name, view, seed, mode, r))
                    _progress(rows[-1], r)
    doc = {"modes": {m: summarise([r for r in rows if r["mode"] == m]) for m in args.modes},
           "wall_s": time.perf_counter() - t0, "episodes": rows}
    if out_dir is not None:
        with writing_into(out_dir):
            write_csv(rows, out_dir / "episodes.csv")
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
