"""Command-line values, checked once for every command and experiment (issue #16: input that cannot hurt).
It lives here because commands may import experiments and experiments may not import commands
(tests/test_architecture.py).

Each `*_arg(option, ...)` makes an argparse `type=`: it turns the word into a value or raises
`InputError` naming the option and what is wrong. argparse prints its usage only for the ValueError
and TypeError it catches; an InputError leaves `parse_args`, and `assist.cli.main` prints it as one
line with exit status 2, like every other user error. The plain functions under them check values
that only a command can interpret (`--to INDEX` against the scene's seats, `--set FIELD=VALUE`).

Every number has a sane range and the refusal says why: past it a run takes days, overflows, or
measures nothing.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from common.errors import InputError
from common.geometry import Pose2D

SEED_MAX = 2**32 - 1
SEED_WHY = "a seed is a 32-bit word"
POSE_LIMIT_M = 1e4            # 10 km, far past any room (the map's size limit then refuses it in one line)
HEADING_LIMIT_DEG = 360.0
SETTING_LIMIT = 1e4           # no config setting means anything larger (seconds, metres, nats)
LIST_ITEMS_MAX = 20           # values of one swept option: every combination runs every start


def _why(why: str) -> str:
    return f" ({why})" if why else ""


def whole_number(text: str, option: str, lo: int, hi: int, why: str = "") -> int:
    """`text` as a whole number from `lo` to `hi`."""
    try:
        v = int(text)
    except ValueError:
        raise InputError(f"{option} {text}: expected a whole number from {lo} to {hi}") from None
    if not lo <= v <= hi:
        raise InputError(f"{option} {text}: must be a whole number from {lo} to {hi}{_why(why)}")
    return v


def number(text: str, option: str, lo: float, hi: float, why: str = "", *, above_lo: bool = False) -> float:
    """`text` as a finite number from `lo` to `hi` (more than `lo` with `above_lo`)."""
    try:
        v = float(text)
    except ValueError:
        raise InputError(f"{option} {text}: expected a number") from None
    low_ok = v > lo if above_lo else v >= lo
    if not (math.isfinite(v) and low_ok and v <= hi):
        bound = f"more than {lo:g}" if above_lo else f"at least {lo:g}"
        raise InputError(f"{option} {text}: must be a finite number, {bound} and at most {hi:g}{_why(why)}")
    return v


def numbers(text: str, option: str, lo: float, hi: float, why: str = "") -> list[float]:
    """Comma-separated numbers from `lo` to `hi`, none of them left empty, at most LIST_ITEMS_MAX."""
    items = text.split(",")
    if any(not s.strip() for s in items):
        raise InputError(f"{option} {text!r}: an item is empty; write comma-separated numbers, e.g. 0,0.05,0.1")
    if len(items) > LIST_ITEMS_MAX:
        raise InputError(f"{option} {text!r}: {len(items)} values; give at most {LIST_ITEMS_MAX} (each one runs "
                         "every scene and start again)")
    return [number(s.strip(), option, lo, hi, why) for s in items]


def pose(text: str, option: str) -> Pose2D:
    """`x,y,yaw` (metres, metres, degrees) as a Pose2D; finite, within ±POSE_LIMIT_M and one turn."""
    try:
        x, y, yaw = (float(v) for v in text.split(","))
    except ValueError:
        raise InputError(f"{option} {text!r}: expected x,y,yaw (metres, metres, degrees), e.g. 1.2,-0.5,90") from None
    if not all(math.isfinite(v) for v in (x, y, yaw)):
        raise InputError(f"{option} {text!r}: values must be finite numbers")
    if max(abs(x), abs(y)) > POSE_LIMIT_M:
        raise InputError(f"{option} {text!r}: x and y must lie within ±{POSE_LIMIT_M:g} m (far past any room)")
    if abs(yaw) > HEADING_LIMIT_DEG:
        raise InputError(f"{option} {text!r}: the heading must lie within ±{HEADING_LIMIT_DEG:g} degrees")
    return Pose2D(x, y, math.radians(yaw))


def seat_index(text: str, truth, scene_name: str, option: str = "--to"):
    """The oracle seat (sim.oracle.GroundTruth.seats) named by `--to INDEX`."""
    seats = truth.seats
    k = text.strip()
    if not k.isdigit():
        raise InputError(f"{option} {text!r}: expected a seat index 0..{len(seats) - 1}; `dockassist scene {scene_name} "
                         "--json` lists the seats")
    if not seats:
        raise InputError(f"{option} {text}: the scene {scene_name!r} has no seats at all")
    if int(k) >= len(seats):
        raise InputError(f"{option} {text}: the scene {scene_name!r} has {len(seats)} seat(s) (indices "
                         f"0..{len(seats) - 1}); `dockassist scene {scene_name} --json` lists them")
    return seats[int(k)]


def setting(item: str, option: str, fields, many: bool) -> tuple[str, list]:
    """(field, [values]) of one `FIELD=VALUE` (`many`: `FIELD=V1,V2,...`) word. Numbers are finite and
    within ±SETTING_LIMIT; each field's own limits are the config's to check (`common.config.from_dict`)."""
    key, sep, rest = item.partition("=")
    if not sep or not rest:
        raise InputError(f"{option} {item!r}: write FIELD=VALUE{',VALUE...' if many else ''}, e.g. switch_dwell_s=0.3")
    if key not in fields:
        raise InputError(f"{option} {item!r}: no belief field {key!r}; the fields are {', '.join(sorted(fields))}")
    words = rest.split(",") if many else [rest]
    if any(not w.strip() for w in words):
        raise InputError(f"{option} {item!r}: a value is empty; write FIELD=V1,V2,..., e.g. switch_dwell_s=0.2,0.5")
    return key, [_setting_value(w, item, option) for w in words]


def _setting_value(text: str, item: str, option: str):
    try:
        v = float(text)
    except ValueError:
        return text               # a word: the config checks it against the field's choices
    if not math.isfinite(v) or abs(v) > SETTING_LIMIT:
        raise InputError(f"{option} {item!r}: {text} must be a finite number within ±{SETTING_LIMIT:g} (no setting "
                         "means anything larger; edit the config file to go past it)")
    return v


# ----------------------------------------------------------------------------- argparse types and options
def seed_arg(option: str = "--seed") -> Callable[[str], int]:
    return lambda text: whole_number(text, option, 0, SEED_MAX, SEED_WHY)


def count_arg(option: str, lo: int, hi: int, why: str) -> Callable[[str], int]:
    return lambda text: whole_number(text, option, lo, hi, why)


def number_arg(option: str, lo: float, hi: float, why: str = "", *, above_lo: bool = False) -> Callable[[str], float]:
    return lambda text: number(text, option, lo, hi, why, above_lo=above_lo)


def numbers_arg(option: str, lo: float, hi: float, why: str = "") -> Callable[[str], list[float]]:
    return lambda text: numbers(text, option, lo, hi, why)


def pose_arg(option: str) -> Callable[[str], Pose2D]:
    return lambda text: pose(text, option)


FRAME_RUNS_MAX = 1000         # noisy frames per view: the paper used 10; a thousand of every view take days


def add_frame_runs(p, runs_help: str) -> None:
    """`--runs` and `--seed` of an experiment that perceives noisy frames: run k of a view is the frame of
    `dockassist perceive --scene NAME --view V --seed S+k`."""
    p.add_argument("--runs", type=count_arg("--runs", 1, FRAME_RUNS_MAX, "noisy frames per view; more run for days"),
                   default=10, help=runs_help)
    p.add_argument("--seed", type=seed_arg(), default=0, help="base seed: run k uses seed + k (default 0)")
