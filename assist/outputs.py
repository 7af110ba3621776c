"""Where results are written: a file of a given kind, or a folder, checked before any work is done
so that a bad name fails in a second with a message, not after a long run with a traceback."""

from __future__ import annotations

from pathlib import Path

from common.errors import InputError


def output_file(path, suffix: str, what: str) -> Path:
    """`path` as a file to write as `suffix` (".png", ".gif"), its folder created."""
    out = Path(path)
    if out.suffix.lower() != suffix:
        raise InputError(f"{what} {out}: the file is written as {suffix[1:].upper()}; name it *{suffix}")
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise InputError(f"{what} {out}: cannot create its folder ({e.strerror or e})") from None
    return out


def output_folder(path, what: str = "--out") -> Path:
    """`path` as a folder to write into, created when missing."""
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise InputError(f"{what} {out}: is a file; give a folder (it is created when missing)")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise InputError(f"{what} {out}: cannot create the folder ({e.strerror or e})") from None
    return out
