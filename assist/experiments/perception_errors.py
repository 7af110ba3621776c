"""`dockassist experiment perception-errors`: how errors in the perceived docking location change
docking. Every perceived location (every frame, the refinement at the staging pose included) is
shifted along its edge, pushed under it and turned by a bias (assist/docking/perturb.py); the chair then
docks where that erroneous perception says. Perception itself can be exact (oracle, the default:
the error is then exactly the injected one) or the real pipeline with its own errors on top."""

from __future__ import annotations

import dataclasses
import sys
import time

import numpy as np

from common.errors import InputError


def _floats(text: str, what: str) -> list[float]:
    try:
        out = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise InputError(f"{what} {text!r}: expected comma-separated numbers, e.g. 0,0.05,0.1") from None
    if not out or not all(np.isfinite(out)):
        raise InputError(f"{what} {text!r}: expected finite numbers")
    return out


def register(sub):
    p = sub.add_parser("perception-errors", help="docking success against injected errors of the perceived location",
                       description=__doc__)
    p.add_argument("--scenes", nargs="*", default=["table_4_chairs", "desk", "workbench", "round_table_3_chairs"])
    p.add_argument("--lateral-m", default="0,0.05,0.10,0.15", help="biases along the edge (m), comma-separated")
    p.add_argument("--heading-deg", default="0,3,6", help="heading biases (deg), comma-separated")
    p.add_argument("--perception", choices=["oracle", "perceived"], default="oracle")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=run)


def run(args) -> int:
    from assist.cli import emit_json
    from assist.docking.perturb import LocationError
    from assist.runner import run_episode
    from assist.stack import load_stack
    from sim.scene import load_scene
    lats, heads = _floats(args.lateral_m, "--lateral-m"), _floats(args.heading_deg, "--heading-deg")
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
            sel = [r for r in rows if r["lateral_bias_m"] == lat and r["heading_bias_deg"] == head]
            print(f"[perception-errors] lateral {lat:+.3f} m heading {head:+.1f} deg: docked "
                  f"{sum(r['outcome'] == 'docked' for r in sel)}/{len(sel)}, collisions {sum(r['collision'] for r in sel)}",
                  file=sys.stderr, flush=True)
    table = []
    for lat in lats:
        for head in heads:
            sel = [r for r in rows if r["lateral_bias_m"] == lat and r["heading_bias_deg"] == head]
            clear = [r["min_clearance_m"] for r in sel if r["min_clearance_m"] is not None]
            table.append({"lateral_bias_m": lat, "heading_bias_deg": head, "episodes": len(sel),
                          "docked": sum(r["outcome"] == "docked" for r in sel),
                          "with_collision": sum(r["collision"] for r in sel),
                          "docked_clean": sum(r["outcome"] == "docked" and not r["collision"] for r in sel),
                          "box_outside_free_space": sum((r["outside_free_m"] or 0) > 0.01 for r in sel),
                          "min_clearance_median_m": float(np.median(clear)) if clear else None})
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
