"""`dockassist` command line. Each subcommand lives in its own module in `assist/commands/`
with `register(subparsers)`; this file only finds them and turns user errors into exit status 2."""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys

import assist.commands
from common.errors import DockassistError


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="dockassist",
        description="Docking assistance for powered wheelchairs: perceive safe docking locations, "
                    "infer the user's choice, plan and drive there in simulation.")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for info in sorted(pkgutil.iter_modules(assist.commands.__path__), key=lambda m: m.name):
        if info.name.startswith("_"):
            continue
        module = importlib.import_module(f"assist.commands.{info.name}")
        module.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    # The subcommand's name lands in `args` before its options are read, so that a value refused
    # while parsing (assist/experiments/_args.py raises InputError there) is reported under its name.
    args = argparse.Namespace(command=None)
    try:
        parser.parse_args(argv, namespace=args)
        code = args.func(args)
    except DockassistError as e:
        print(f"dockassist {args.command}: error: {e}", file=sys.stderr)
        return e.exit_code
    except KeyboardInterrupt:
        print(f"dockassist {args.command}: interrupted", file=sys.stderr)
        return 130
    return int(code or 0)


if __name__ == "__main__":
    sys.exit(main())
