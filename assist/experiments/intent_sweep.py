"""`dockassist experiment intent-sweep`: the intent belief alone, over many random layouts, fast
enough to compare settings of config/intent.yaml (`--set`, `--grid`).

Each layout (assist/experiments/_sweep_layouts.py, driven by assist/experiments/_sweep_task.py) gets one target location and one start; a
scripted steering user of the chosen noise level (the LEVELS of `experiment intent`) drives a
unicycle chair at the joystick rate straight to it, with no perception, planner or assistance: the
locations are known exactly and the chair goes where the stick says. The belief watches. Each
layout is driven twice with the same seed: once straight to the target, and once with a change of
mind to another location of the layout (drawn at random), which comes 1 s after the first
episode's commitment to the target (`experiment intent`'s CHANGE_AFTER_COMMIT_S), but no later
than halfway from that commitment to the arrival. Times are simulated seconds.

What this measures is the inference: how often it ends on the right place, how often it commits
to a wrong one on the way, and how fast a change of mind reaches the top of the belief and the
commitment. The closed loop with perception, the planner and the blend is `experiment intent`.
"""

from __future__ import annotations

import time
from concurrent.futures import ProcessPoolExecutor

from assist.experiments._args import count_arg, seed_arg
from assist.experiments._intent_setup import FOLLOW_WITHIN_S, LEVEL_NAMES, configs, episode_seed, parse_settings
from assist.experiments._tables import stats
from assist.outputs import report

LAYOUTS_MAX = 100_000       # a layout is two short drives per setting and user; this many take hours
JOBS_MAX = 64               # more worker processes than that only add start-up time on any machine this runs on


def summarise(rows: list[dict]) -> dict:
    ok = [r for r in rows if "skipped" not in r]
    n = len(ok)
    if not n:
        return {"episodes": 0}
    frac = lambda key: sum(1 for r in ok if r[key]) / n  # noqa: E731
    cc = [r["correct_commit_s"] for r in ok if r["correct_commit_s"] is not None]
    ch = [r["change"] for r in ok if r["change"] is not None]
    top = [c["top_after_s"] for c in ch if c["top_after_s"] is not None]
    com = [c["commit_after_s"] for c in ch if c["commit_after_s"] is not None]
    return {"episodes": n, "skipped": len(rows) - n, "arrived": frac("arrived"), "top_at_arrival": frac("top_at_arrival"),
            "committed_at_arrival": frac("committed_at_arrival"), "uncommitted_at_arrival": frac("uncommitted_at_arrival"),
            "wrong_commitment": frac("wrong_commitment"),
            "correct_commit_s": stats(cc, "median", "p90"),
            "change_top_after_s": stats(top, "median", "p90"),
            "change_commit_after_s": stats(com, "median", "p90"),
            "changes": len(ch),
            "change_followed_within": sum(1 for c in com if c <= FOLLOW_WITHIN_S) / len(ch) if ch else None,
            "change_kept": sum(1 for c in ch if c["kept"]) / len(ch) if ch else None,
            "change_committed_at_arrival": sum(1 for c in ch if c["committed_at_arrival"]) / len(ch) if ch else None}


def _fmt(x, pct=False):
    if x is None:
        return "-"
    return f"{100 * x:.0f} %" if pct else f"{x:.2f}"


def print_report(doc: dict, out) -> None:
    print(f"intent sweep, seed {doc['seed']}: {doc['layouts']} layouts per setting and user, {doc['wall_s']:.0f} s wall",
          file=out)
    head = (f"{'user':9s} {'eps':>4s} {'top@arr':>7s} {'com@arr':>7s} {'uncom':>6s} {'wrong':>6s} "
            f"{'commit med/p90':>14s} {'chg':>4s} {'change top med/p90':>18s} {'commit med/p90':>14s} {'<=2s':>5s} {'kept':>5s}")
    print(head + "\n" + "-" * len(head), file=out)
    shown = None
    for cell in doc["cells"]:
        s = cell["summary"]
        name = ", ".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}" for k, v in cell["config"].items())
        if name != shown:
            print(f"{name or 'config/intent.yaml'}:", file=out)
            shown = name
        if not s["episodes"]:
            print(f"{cell['level']:9s}    0", file=out)
            continue
        c, t, m = s["correct_commit_s"], s["change_top_after_s"], s["change_commit_after_s"]
        print(f"{cell['level']:9s} {s['episodes']:4d} {_fmt(s['top_at_arrival'], 1):>7s} "
              f"{_fmt(s['committed_at_arrival'], 1):>7s} {_fmt(s['uncommitted_at_arrival'], 1):>6s} "
              f"{_fmt(s['wrong_commitment'], 1):>6s} {_fmt(c['median']) + ' / ' + _fmt(c['p90']):>14s} {s['changes']:4d} "
              f"{_fmt(t['median']) + ' / ' + _fmt(t['p90']):>18s} {_fmt(m['median']) + ' / ' + _fmt(m['p90']):>14s} "
              f"{_fmt(s['change_followed_within'], 1):>5s} {_fmt(s['change_kept'], 1):>5s}", file=out)
    print("top@arr / com@arr: the intended location on top of the belief / committed when the user stopped; uncom: "
          "nothing committed then; wrong: episodes that committed to another location on the way; commit: from the first "
          "input to the correct commitment (s); chg: episodes with a commitment to undo (the change of mind comes 1 s after it, at most halfway to the arrival; the others have none); change: after the change of mind, until the new location topped the belief "
          "/ was committed (s, from the change instant, the user's reaction included); <=2s: episodes whose commitment "
          "followed within 2 s; kept: ... and stayed on it", file=out)


def register(sub):
    p = sub.add_parser("intent-sweep", help="the intent belief alone over many random layouts, to compare its settings",
                       description=__doc__.split("\n\n")[0])
    p.add_argument("--layouts", type=count_arg("--layouts", 1, LAYOUTS_MAX, "per setting and user; more run for days"),
                   default=150, help="random layouts per setting and user (default 150)")
    p.add_argument("--seed", type=seed_arg(), default=0,
                   help="base seed (default 0); layout i uses the same draws in every setting")
    p.add_argument("--noise", nargs="+", metavar="LEVEL", choices=LEVEL_NAMES, default=["moderate"],
                   help=f"user noise levels, of {', '.join(LEVEL_NAMES)} (default moderate)")
    p.add_argument("--set", nargs="+", metavar="FIELD=VALUE", dest="fixed",
                   help="replace belief fields of config/intent.yaml, e.g. --set switch_dwell_s=0.3")
    p.add_argument("--grid", nargs="+", metavar="FIELD=V1,V2",
                   help="run every combination of these values, e.g. --grid max_log_odds=3,4 switch_margin=0.3,0.45")
    p.add_argument("--jobs", type=count_arg("--jobs", 1, JOBS_MAX, "worker processes; more only add start-up time"),
                   default=2, help="worker processes (default 2); results do not depend on it")
    p.add_argument("--json", action="store_true", help="print one JSON document on stdout")
    p.set_defaults(func=run)


def run(args) -> int:
    settings = configs(parse_settings(args.fixed, False), parse_settings(args.grid, True))
    # The drives load the whole docking stack (OpenCV among it): imported when the sweep runs, so --help stays fast.
    from assist.experiments._sweep_task import Task, run_task

    tasks = [Task(c, lv, i, episode_seed(args.seed, "sweep", str(i))) for c in settings for lv in args.noise
             for i in range(args.layouts)]
    t0 = time.perf_counter()
    if args.jobs == 1:
        rows = [run_task(t) for t in tasks]
    else:
        with ProcessPoolExecutor(args.jobs) as pool:
            rows = list(pool.map(run_task, tasks, chunksize=4))
    cells = []
    for c in settings:
        for lv in args.noise:
            mine = [r for r in rows if r["config"] == c and r["level"] == lv]
            cells.append({"config": c, "level": lv, "summary": summarise(mine)})
    doc = {"experiment": "intent-sweep", "seed": args.seed, "layouts": args.layouts, "follow_within_s": FOLLOW_WITHIN_S,
           "wall_s": time.perf_counter() - t0, "cells": cells, "episodes": rows}
    report(doc, args.json, print_report)
    return 0
