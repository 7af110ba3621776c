"""What both intent experiments share (`experiment intent`, `experiment intent-sweep`): the steering
users of increasing noise, when the change of mind comes, the per-episode seeds, and the belief
settings given with `--set FIELD=VALUE` and `--grid FIELD=V1,V2`."""

from __future__ import annotations

import dataclasses
import itertools
import zlib
from dataclasses import dataclass

import numpy as np

from assist.experiments._args import setting
from assist.intent.config import IntentConfig, load_intent_config
from assist.users.specs import load_user
from common.config import from_dict, to_dict
from common.errors import ConfigError, InputError


@dataclass(frozen=True)
class NoiseLevel:
    name: str
    base_user: str      # config/users/<base_user>.yaml
    overrides: tuple    # (field, value) pairs replaced in the base spec
    doc: str


# Users of increasing noise, each a shipped user with a few fields changed. The tremor user keeps
# its 0.5 s reaction and 5 Hz tremor (config/users/steer_tremor.yaml); "high" also rests between
# bursts of input as config/users/steer_intermittent.yaml does (mean cycle 4 s), on 70 % of the time.
LEVELS = (
    NoiseLevel("steady", "steer_steady", (), "steer_steady: noise 0.05, reaction 0.3 s"),
    NoiseLevel("moderate", "steer_tremor", (("noise_std", 0.15), ("tremor_amplitude", 0.1)),
               "steer_tremor with noise 0.15, 5 Hz tremor 0.1, reaction 0.5 s"),
    NoiseLevel("high", "steer_tremor", (("noise_std", 0.3), ("tremor_amplitude", 0.2), ("duty", 0.7),
                                        ("input_period_s", 4.0)),
               "steer_tremor with noise 0.3, 5 Hz tremor 0.2, reaction 0.5 s, input 70 % of the time in bursts"),
)
LEVEL_NAMES = tuple(lv.name for lv in LEVELS)
# The change of mind comes this long after the system committed to the first seat: the user has
# seen the assistance take over (a 0.3 s reaction, docs/users.md, and a moment to decide), and the
# chair is still far enough out that the camera sees both seats (close to the table it sees only
# the seat ahead, and the belief holds perceived locations only).
CHANGE_AFTER_COMMIT_S = 1.0
# "A change of mind followed within 2 s" (issue #6, targets).
FOLLOW_WITHIN_S = 2.0


def episode_seed(base: int, *keys: str) -> int:
    """A seed for one (scene, user kind, ...) from the base seed, stable across runs and machines."""
    words = [base] + [zlib.crc32(k.encode()) for k in keys]
    return int(np.random.SeedSequence(words).generate_state(1)[0])


def level_user(level: NoiseLevel):
    spec = load_user(level.base_user)
    return dataclasses.replace(spec, description=level.doc, **dict(level.overrides))


def level_named(name: str) -> NoiseLevel:
    return next(lv for lv in LEVELS if lv.name == name)


# ----------------------------------------------------------------------------- belief settings
def parse_settings(items: list[str] | None, grid: bool) -> list[tuple[str, list]]:
    """[(field, [values])] from `field=v` (`--set`) or `field=v1,v2,...` (`--grid`) words."""
    names = {f.name for f in dataclasses.fields(IntentConfig)}
    return [setting(item, "--grid" if grid else "--set", names, many=grid) for item in items or ()]


def configs(fixed: list[tuple[str, list]], grid: list[tuple[str, list]]) -> list[dict]:
    """Every setting to run: the fixed fields with each combination of the grid's values, each
    validated now against the fields' limits (a bad value is reported by its field before anything runs)."""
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


def belief_overrides(items: list[str] | None) -> dict:
    """{field: value} of `--set FIELD=VALUE` words, each checked against the belief config."""
    return configs(parse_settings(items, grid=False), [])[0]


def belief_settings(items: list[str] | None, over: dict | None = None):
    """config/intent.yaml with the `--set FIELD=VALUE` belief fields replaced (`over`: those
    fields already parsed by `belief_overrides`), validated."""
    stage = load_intent_config()
    over = belief_overrides(items) if over is None else over
    return dataclasses.replace(stage, belief=from_dict(IntentConfig, to_dict(stage.belief) | over)) if over else stage
