"""`dockassist experiment NAME`: the project's reproducible studies (one module each in assist/experiments/)."""

from __future__ import annotations

import importlib
import pkgutil

import assist.experiments


def register(sub):
    p = sub.add_parser("experiment", help="run a reproducible study (paper-table2, docking, intent, ...)",
                       description=__doc__)
    inner = p.add_subparsers(dest="experiment", metavar="NAME")
    inner.required = True
    for m in sorted(pkgutil.iter_modules(assist.experiments.__path__), key=lambda m: m.name):
        if not m.name.startswith("_"):
            importlib.import_module(f"assist.experiments.{m.name}").register(inner)
