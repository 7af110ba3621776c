"""Where results go: the one JSON document of a `--json` run, and files or folders checked before any
work is done, so that a bad name fails in a second with a message, not after a long run with a traceback."""

from __future__ import annotations

import contextlib
import csv
import json
import sys
from pathlib import Path

import numpy as np

from common.errors import InputError


def emit_json(doc) -> None:
    """The one JSON document a `--json` run prints on stdout."""
    json.dump(doc, sys.stdout, indent=2, allow_nan=False, default=_json_default)
    sys.stdout.write("\n")
    sys.stdout.flush()


def report(doc, as_json: bool, print_text) -> None:
    """An experiment's text report `print_text(doc, file)` on stdout, or with `--json` on stderr
    beside the JSON document on stdout."""
    print_text(doc, sys.stderr if as_json else sys.stdout)
    if as_json:
        emit_json(doc)


def _json_default(o):
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if hasattr(o, "to_dict"):
        return o.to_dict()
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def output_file(path, suffix: str, what: str) -> Path:
    """`path` as a file to write as `suffix` (".png", ".gif"), its folder created."""
    out = Path(path)
    if out.suffix.lower() != suffix:
        raise InputError(f"{what} {out}: the file is written as {suffix[1:].upper()}; name it *{suffix}")
    if out.is_dir():
        raise InputError(f"{what} {out}: is a folder; give a file name such as {out / ('episode' + suffix)}")
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise InputError(f"{what} {out}: cannot create its folder ({e.strerror or e})") from None
    return out


def output_folder(path, what: str = "--out") -> Path:
    """`path` as a folder to write into, created when missing, and tried with an empty file."""
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise InputError(f"{what} {out}: is a file; give a folder (it is created when missing)")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise InputError(f"{what} {out}: cannot create the folder ({e.strerror or e})") from None
    probe = out / ".dockassist-write-test"
    try:
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as e:
        raise InputError(f"{what} {out}: cannot write there ({e.strerror or e}); give another folder with {what}") from None
    return out


def optional_folder(path, what: str = "--out") -> Path | None:
    """`output_folder(path)`, or None when no folder was asked for."""
    return None if not path else output_folder(path, what)


@contextlib.contextmanager
def writing_into(folder: Path, what: str = "--out"):
    """Turn a failed write of a result file in `folder` into one line naming the option."""
    try:
        yield folder
    except OSError as e:
        raise InputError(f"{what} {folder}: cannot write ({e.strerror or e})") from None


def write_csv(rows: list[dict], path: Path, columns: list[str] | None = None) -> Path:
    """`rows` as a CSV file with a header; the columns default to the first row's keys."""
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]) if columns is None and rows else list(columns or ()))
        w.writeheader()
        w.writerows(rows)
    return path


def save_figure(fig, out: Path, what: str, dpi: int) -> Path:
    """Write a matplotlib figure to `out` (checked by `output_file`); a failed write is one line naming it."""
    try:
        fig.savefig(out, dpi=dpi)
    except OSError as e:
        raise InputError(f"{what} {out}: cannot write it ({e.strerror or e})") from None
    return out
