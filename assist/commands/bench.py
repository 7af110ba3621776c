"""`dockassist bench`: speed and memory benchmarks of every stage.

Each stage contributes a module `assist/commands/_bench_<stage>.py` with a function
`bench_<stage>(quick: bool) -> dict`; this command runs them and reports medians. Speed targets
live here, not in timed tests that would flake on a noisy machine.
"""

from __future__ import annotations

import importlib
import os
import pkgutil
import platform
import resource
import sys
import time

import assist.commands
from assist.outputs import emit_json
from common.errors import InputError


def _stages() -> dict[str, str]:
    out = {}
    for m in pkgutil.iter_modules(assist.commands.__path__):
        if m.name.startswith("_bench_"):
            out[m.name[len("_bench_"):]] = f"assist.commands.{m.name}"
    return dict(sorted(out.items()))


def register(sub):
    p = sub.add_parser("bench", help="measure the speed of each stage (medians on this machine)",
                       description=__doc__.splitlines()[0])
    p.add_argument("--only", action="append", metavar="STAGE",
                   help="run only this stage (repeatable); stages: " + ", ".join(_stages()))
    p.add_argument("--quick", action="store_true", help="fewer repetitions (a rough figure in seconds)")
    p.add_argument("--json", action="store_true", help="print one JSON document")
    p.set_defaults(func=run)


def _print_table(name: str, result: dict, indent: str = "  "):
    for k, v in result.items():
        if isinstance(v, dict):
            print(f"{indent}{k}:")
            _print_table(name, v, indent + "  ")
        elif isinstance(v, float):
            print(f"{indent}{k}: {v:.3f}")
        else:
            print(f"{indent}{k}: {v}")


def run(args) -> int:
    stages = _stages()
    chosen = args.only or list(stages)
    unknown = [s for s in chosen if s not in stages]
    if unknown:
        raise InputError(f"unknown bench stage {unknown[0]!r}; choose from: {', '.join(stages)}")
    doc = {"machine": {"python": platform.python_version(), "processor": platform.processor() or platform.machine(),
                       "cpus": os.cpu_count()}, "stages": {}}
    for s in chosen:
        t0 = time.perf_counter()
        print(f"[bench] {s} ...", file=sys.stderr, flush=True)
        fn = getattr(importlib.import_module(stages[s]), f"bench_{s}")
        res = fn(args.quick)
        res["bench_wall_s"] = round(time.perf_counter() - t0, 2)
        doc["stages"][s] = res
    doc["max_rss_mb"] = round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0, 1)
    if args.json:
        emit_json(doc)
    else:
        for s, res in doc["stages"].items():
            print(f"{s}:")
            _print_table(s, res)
        print(f"peak memory: {doc['max_rss_mb']} MB")
    return 0
