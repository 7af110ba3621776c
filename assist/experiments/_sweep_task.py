"""One task of `dockassist experiment intent-sweep` (assist/experiments/intent_sweep.py), run in a
worker process: a random layout, a scripted steering user driving a unicycle chair straight to its
target at the joystick rate, and again with a change of mind; the belief watches both drives."""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass

import numpy as np

from assist.experiments._intent_setup import CHANGE_AFTER_COMMIT_S, level_named, level_user
from assist.experiments._sweep_layouts import random_layout, random_start
from assist.intent.belief import initial_belief
from assist.intent.config import load_intent_config
from assist.intent.joystick import is_input, to_velocity, unicycle_step
from assist.stack import load_stack
from assist.users.scripted import SteeringUser
from assist.users.specs import TargetChange, TargetSpec

TIMEOUT_S = 40.0


@dataclass(frozen=True)
class Task:
    config: dict          # IntentConfig fields replaced, as given on the command line
    level: str
    layout: int
    seed: int


def drive(places, start, spec, cfg, joystick, rng: np.random.Generator) -> list[tuple]:
    """One unassisted approach: [(t_s, top, committed, input)] at every joystick sample until the
    user is finished (or TIMEOUT_S)."""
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
    stack = load_stack()
    return load_intent_config(), stack.chair, stack.perception.box_width_m


def run_task(task: Task) -> dict:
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
    level = level_named(task.level)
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
