"""`dockassist experiment intent-sweep`: the intent belief alone, over many random layouts, fast
enough to compare settings of config/intent.yaml (`--set`, `--grid`).

Each layout (assist/experiments/_sweep_layouts.py) gets one target location and one start; a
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

import dataclasses
import functools
import itertools
import math
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass

import numpy as np

from common.errors import InputError

TIMEOUT_S = 40.0
FOLLOW_WITHIN_S = 2.0


@dataclass(frozen=True)
class Task:
    config: dict          # IntentConfig fields replaced, as given on the command line
    level: str
    layout: int
    seed: int


def _parse_value(text: str):
    try:
        return float(text)
    except ValueError:
        return text


def parse_settings(items: list[str] | None, grid: bool) -> list[tuple[str, list]]:
    """[(field, [values])] from `field=v` (`--set`) or `field=v1,v2,...` (`--grid`) words."""
    from assist.intent.config import IntentConfig
    names = {f.name for f in dataclasses.fields(IntentConfig)}
    out = []
    for item in items or ():
        key, sep, rest = item.partition("=")
        flag = "--grid" if grid else "--set"
        if not sep or not rest:
            raise InputError(f"{flag} {item!r}: write FIELD=VALUE{',VALUE...' if grid else ''}, e.g. switch_dwell_s=0.3")
        if key not in names:
            raise InputError(f"{flag} {item!r}: no belief field {key!r}; the fields are {', '.join(sorted(names))}")
        values = [_parse_value(v) for v in rest.split(",")] if grid else [_parse_value(rest)]
        out.append((key, values))
    return out


def configs(fixed: list[tuple[str, list]], grid: list[tuple[str, list]]) -> list[dict]:
    """Every setting to run: the fixed fields with each combination of the grid's values, each
    validated now (a bad value is reported by its field before anything runs)."""
    from assist.intent.config import IntentConfig, load_intent_config
    from common.config import from_dict, to_dict
    from common.errors import ConfigError
    base = to_dict(load_intent_config().belief)
    keys = [k for k, _ in grid]
    out = []
    for combo in itertools.product(*[v for _, v in grid]) if grid else [()]:
        over = {k: v[0] for k, v in fixed} | dict(zip(keys, combo))
        try:
            from_dict(IntentConfig, base | over, source="--set/--grid")
        except ConfigError as e:
            raise InputError(str(e)) from None
        out.append(over)
    return out


def drive(places, start, spec, cfg, joystick, rng: np.random.Generator) -> list[tuple]:
    """One unassisted approach: [(t_s, top, committed, input)] at every joystick sample until the
    user is finished (or TIMEOUT_S)."""
    from assist.intent.belief import initial_belief
    from assist.intent.joystick import is_input, to_velocity, unicycle_step
    from assist.users.scripted import SteeringUser
    user, b, pose, dt = SteeringUser(spec), initial_belief(places, cfg, joystick), start, 1.0 / joystick.rate_hz
    trace = []
    for k in range(int(round(TIMEOUT_S / dt))):
        t = k * dt
        s = user.command(t, pose, places, rng)
        b = b.update(pose, s, dt)
        trace.append((t, b.top, b.committed, is_input(s, joystick)))
        if user.finished(t):
            break
        pose = unicycle_step(pose, to_velocity(s, joystick), dt)
    return trace


def _first(trace, pred, after_s: float = 0.0):
    return next((row[0] for row in trace if row[0] >= after_s - 1e-9 and pred(row)), None)


def straight_metrics(trace, want: int) -> dict:
    t_end = trace[-1][0]
    first_input = _first(trace, lambda r: r[3])
    t_commit = _first(trace, lambda r: r[2] == want)
    commits = [c for i, (_, _, c, _) in enumerate(trace) if c is not None and (i == 0 or trace[i - 1][2] != c)]
    return {"arrived": t_end < TIMEOUT_S - 1.0, "duration_s": t_end,
            "top_at_arrival": trace[-1][1] == want, "committed_at_arrival": trace[-1][2] == want,
            "uncommitted_at_arrival": trace[-1][2] is None,
            "wrong_commitment": any(c != want for c in commits), "commitments": len(commits),
            "correct_commit_s": None if t_commit is None or first_input is None else t_commit - first_input,
            "t_commit": t_commit}


def change_instant(t_commit: float, t_end: float, after_commit_s: float) -> float:
    return min(t_commit + after_commit_s, 0.5 * (t_commit + t_end))


def change_metrics(trace, second: int, at_s: float) -> dict:
    top = _first(trace, lambda r: r[1] == second, at_s)
    commit = _first(trace, lambda r: r[2] == second, at_s)
    later = [r[2] for r in trace if commit is not None and r[0] >= commit]
    return {"change_at_s": at_s, "top_after_s": None if top is None else top - at_s,
            "commit_after_s": None if commit is None else commit - at_s,
            "kept": bool(later) and all(c == second for c in later),
            "committed_at_arrival": trace[-1][2] == second}


@functools.lru_cache(maxsize=1)
def _shipped():
    """(intent stage config, wheelchair config, perception's box width), read once per worker process."""
    from assist.intent.config import load_intent_config
    from assist.stack import load_stack
    stack = load_stack()
    return load_intent_config(), stack.chair, stack.perception.box_width_m


def run_task(task: Task) -> dict:
    from assist.experiments._sweep_layouts import random_layout, random_start
    from assist.experiments.intent import CHANGE_AFTER_COMMIT_S, LEVELS, level_user
    from assist.users.scripted import TargetChange, TargetSpec
    stage, chair, box_width_m = _shipped()
    cfg = dataclasses.replace(stage.belief, **task.config)
    rng = np.random.default_rng(task.seed)
    layout = random_layout(rng, chair, box_width_m)
    want = int(rng.integers(len(layout.places)))
    start = random_start(rng, layout, layout.places[want])
    second = int(rng.choice([i for i in range(len(layout.places)) if i != want]))
    row = {"layout": task.layout, "level": task.level, "config": task.config, "locations": len(layout.places),
           "structures": len(layout.tables), "same_structure": layout.places[want].structure_id
           == layout.places[second].structure_id}
    if start is None:
        return row | {"skipped": "no start clear of the tables"}
    level = next(lv for lv in LEVELS if lv.name == task.level)
    # The sweep measures inference up to the arrival: no retries after a misaligned stop.
    spec = dataclasses.replace(level_user(level), retries=0, target=TargetSpec(index=want))
    user_seed = int(rng.integers(2**63))
    trace = drive(layout.places, start, spec, cfg, stage.joystick, np.random.default_rng(user_seed))
    straight = straight_metrics(trace, want)
    if straight["t_commit"] is None or straight["t_commit"] >= trace[-1][0]:
        return row | straight | {"change": None}
    at_s = round(change_instant(straight["t_commit"], trace[-1][0], CHANGE_AFTER_COMMIT_S), 2)
    changing = dataclasses.replace(spec, changes=(TargetChange(at_s=at_s, target=TargetSpec(index=second)),))
    trace2 = drive(layout.places, start, changing, cfg, stage.joystick, np.random.default_rng(user_seed))
    p, q = layout.places[want].location, layout.places[second].location
    return row | straight | {"change": change_metrics(trace2, second, at_s),
                             "second_distance_m": float(np.hypot(*(p.xy - q.xy)))}


def summarise(rows: list[dict]) -> dict:
    ok = [r for r in rows if "skipped" not in r]
    n = len(ok)
    if not n:
        return {"episodes": 0}
    frac = lambda key: sum(1 for r in ok if r[key]) / n  # noqa: E731
    med = lambda v: float(np.median(v)) if v else None  # noqa: E731
    p90 = lambda v: float(np.percentile(v, 90)) if v else None  # noqa: E731
    cc = [r["correct_commit_s"] for r in ok if r["correct_commit_s"] is not None]
    ch = [r["change"] for r in ok if r["change"] is not None]
    top = [c["top_after_s"] for c in ch if c["top_after_s"] is not None]
    com = [c["commit_after_s"] for c in ch if c["commit_after_s"] is not None]
    return {"episodes": n, "skipped": len(rows) - n, "arrived": frac("arrived"), "top_at_arrival": frac("top_at_arrival"),
            "committed_at_arrival": frac("committed_at_arrival"), "uncommitted_at_arrival": frac("uncommitted_at_arrival"),
            "wrong_commitment": frac("wrong_commitment"),
            "correct_commit_s": {"median": med(cc), "p90": p90(cc), "n": len(cc)},
            "change_top_after_s": {"median": med(top), "p90": p90(top), "n": len(top)},
            "change_commit_after_s": {"median": med(com), "p90": p90(com), "n": len(com)},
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
    from assist.experiments.intent import LEVEL_NAMES
    p = sub.add_parser("intent-sweep", help="the intent belief alone over many random layouts, to compare its settings",
                       description=__doc__.split("\n\n")[0])
    p.add_argument("--layouts", type=int, default=150, help="random layouts per setting and user (default 150)")
    p.add_argument("--seed", type=int, default=0, help="base seed (default 0); layout i uses the same draws in every setting")
    p.add_argument("--noise", nargs="+", metavar="LEVEL", choices=LEVEL_NAMES, default=["moderate"],
                   help=f"user noise levels, of {', '.join(LEVEL_NAMES)} (default moderate)")
    p.add_argument("--set", nargs="+", metavar="FIELD=VALUE", dest="fixed",
                   help="replace belief fields of config/intent.yaml, e.g. --set switch_dwell_s=0.3")
    p.add_argument("--grid", nargs="+", metavar="FIELD=V1,V2",
                   help="run every combination of these values, e.g. --grid max_log_odds=3,4 switch_margin=0.3,0.45")
    p.add_argument("--jobs", type=int, default=2, help="worker processes (default 2); results do not depend on it")
    p.add_argument("--json", action="store_true", help="print one JSON document on stdout")
    p.set_defaults(func=run)


def run(args) -> int:
    from assist.cli import emit_json
    from assist.experiments.intent import episode_seed
    if args.layouts < 1 or args.layouts > 100000:
        raise InputError(f"--layouts {args.layouts}: give a number of layouts from 1 to 100000")
    if args.seed < 0:
        raise InputError(f"--seed {args.seed}: the seed must be a whole number >= 0")
    if args.jobs < 1:
        raise InputError(f"--jobs {args.jobs}: give at least 1 worker")
    settings = configs(parse_settings(args.fixed, False), parse_settings(args.grid, True))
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
    print_report(doc, sys.stderr if args.json else sys.stdout)
    if args.json:
        emit_json(doc)
    return 0
