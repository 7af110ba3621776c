"""`dockassist experiment perception-errors`: how errors in the perceived docking location change
docking. Every perceived location (every frame, the refinement at the staging pose included) is
shifted along its edge, pushed under it and turned by a bias (assist/docking/perturb.py); the chair then
docks where that erroneous perception says. Perception itself can be exact (oracle, the default:
the error is then exactly the injected one) or the real pipeline with its own errors on top."""

from __future__ import annotations

import dataclasses
import sys
import time

from assist.experiments._args import numbers_arg, seed_arg
from assist.docking.perturb import LocationError
from assist.experiments._tables import stats
from assist.outputs import emit_json
from sim.scene import load_scene

# Biases past these move a location off any table edge or turn it across it: nothing left to measure.
LATERAL_MAX_M = 1.0
HEADING_MAX_DEG = 90.0


def register(sub):
    p = sub.add_parser("perception-errors", help="docking success against injected errors of the perceived location",
                       description=__doc__)
    p.add_argument("--scenes", nargs="*", default=["table_4_chairs", "desk", "workbench", "round_table_3_chairs"])
    p.add_argument("--lateral-m", type=numbers_arg("--lateral-m", -LATERAL_MAX_M, LATERAL_MAX_M, "metres along the edge"),
                   default="0,0.05,0.10,0.15", help="biases along the edge (m), comma-separated")
    p.add_argument("--heading-deg", type=numbers_arg("--heading-deg", -HEADING_MAX_DEG, HEADING_MAX_DEG, "degrees"),
                   default="0,3,6", help="heading biases (deg), comma-separated")
    p.add_argument("--perception", choices=["oracle", "perceived"], default="oracle")
    p.add_argument("--seed", type=seed_arg(), default=0)
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=run)


def _cell(rows: list[dict], lat: float, head: float) -> list[dict]:
    return [r for r in rows if r["lateral_bias_m"] == lat and r["heading_bias_deg"] == head]


def _table_row(sel: list[dict], lat: float, head: float) -> dict:
    clear = stats([r["min_clearance_m"] for r in sel], "median", count=False)["median"]
    return {"lateral_bias_m": lat, "heading_bias_deg": head, "episodes": len(sel),
            "docked": sum(r["outcome"] == "docked" for r in sel),
            "with_collision": sum(r["collision"] for r in sel),
            "docked_clean": sum(r["outcome"] == "docked" and not r["collision"] for r in sel),
            "box_outside_free_space": sum((r["outside_free_m"] or 0) > 0.01 for r in sel),
            "min_clearance_median_m": clear}


def run(args) -> int:
    # The simulator and the docking stack are imported when episodes run: pybullet prints a banner, and
    # both would slow `dockassist --help`.
    from assist.runner import run_episode
    from assist.stack import load_stack  # the docking stack: slow to import, not needed for --help

    lats, heads = args.lateral_m, args.heading_deg
    scenes = [load_scene(n) for n in args.scenes]
    base = load_stack()
    rows, t0 = [], time.perf_counter()
    for lat in lats:
        for head in heads:
            err = LocationError(lateral_bias_m=lat, heading_bias_deg=head)
            stack = dataclasses.replace(base, episode=dataclasses.replace(base.episode, location_error=err))
            for sc in scenes:
                for v in sc.viewpoints:
                    r = run_episode(sc, start=v.pose, seed=args.seed, stack=stack, perception=args.perception)
                    rows.append({"lateral_bias_m": lat, "heading_bias_deg": head, "scene": sc.name, "view": v.name,
                                 "outcome": r.outcome, "collision": bool(r.collisions),
                                 "outside_free_m": r.outside_free_m, "min_clearance_m": r.min_clearance_m,
                                 "heading_error_deg": r.heading_error_deg})
            sel = _cell(rows, lat, head)
            print(f"[perception-errors] lateral {lat:+.3f} m heading {head:+.1f} deg: docked "
                  f"{sum(r['outcome'] == 'docked' for r in sel)}/{len(sel)}, collisions {sum(r['collision'] for r in sel)}",
                  file=sys.stderr, flush=True)
    table = [_table_row(_cell(rows, lat, head), lat, head) for lat in lats for head in heads]
    doc = {"perception": args.perception, "scenes": args.scenes, "table": table, "episodes": rows,
           "wall_s": time.perf_counter() - t0}
    if args.json:
        emit_json(doc)
    else:
        print(f"{'lateral m':>10} {'heading deg':>11} {'episodes':>8} {'docked':>6} {'collision':>9} "
              f"{'clean':>5} {'box out':>7} {'clearance m':>11}")
        for t in table:
            c = "-" if t["min_clearance_median_m"] is None else f"{t['min_clearance_median_m']:.3f}"
            print(f"{t['lateral_bias_m']:>10.3f} {t['heading_bias_deg']:>11.1f} {t['episodes']:>8} {t['docked']:>6} "
                  f"{t['with_collision']:>9} {t['docked_clean']:>5} {t['box_outside_free_space']:>7} {c:>11}")
    return 0
