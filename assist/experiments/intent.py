"""`dockassist experiment intent`: simulated steering users of increasing noise drive to a seat in
every shipped scene, with shared control and alone, in the real PyBullet loop (perception in the
loop, intent inference, OMPL planner, blend); plus a user who changes their mind on the way.

Design (one start and one target per scene, the same for every user):
- The start is the scene's viewpoint (in order, then its wheelchair start) from which the first
  perception frame shows the most distinct true seats: intent only has work to do where there
  is a choice. The target is a seat of that frame, drawn with a generator seeded from --seed and
  the scene name; users aim at it with `near_xy_m`, robust to perception's ordering.
- Each user kind (the LEVELS table) runs assisted and unassisted with the same seed, so both
  see the same sensor noise and the same joystick noise draws.
- Change of mind (scenes whose first frame shows at least two seats): `config/users/change_mind.yaml`
  heads for the target, then for the seat of the frame nearest it; `--change-runs N` times per
  scene, the first with the scene's target and each further run with a target and noise of its
  own. The change instant is tied to the system's own timing: a pilot run of the same user
  without the change (same seed, assisted) shows when the belief committed to the first seat and
  when the chair came to rest; the change comes CHANGE_AFTER_COMMIT_S after that commitment (at
  most halfway to rest), so the system has to undo a commitment while the chair is still on its
  way (the file's 5 s lies after the end of most approaches). The pilot is not counted.
Per-episode seeds are derived from --seed, the scene and the user kind.
"""

from __future__ import annotations

import dataclasses
import functools
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from assist.experiments._args import count_arg, seed_arg
from assist.evaluation.views import starts
from assist.experiments._intent_report import (BELIEF_COLUMNS, EPISODE_COLUMNS, pick_examples, print_report,
                                               summarise_all)
from assist.experiments._intent_setup import (CHANGE_AFTER_COMMIT_S, FOLLOW_WITHIN_S, LEVEL_NAMES, LEVELS,
                                              belief_overrides, belief_settings, episode_seed, level_named, level_user)
from assist.experiments._tables import contact_names
from assist.outputs import optional_folder, report, write_csv, writing_into
from assist.users.specs import NoInputUserSpec, TargetChange, TargetSpec, load_user
from common.config import to_dict
from common.errors import InputError
from sim.scene import load_scene, shipped_scenes


CHANGE_USER = "change_mind"
CHANGE_KIND = "change_mind"
# Change-of-mind episodes per scene: one per scene left the median to 5 or 6 episodes.
CHANGE_RUNS = 3
# At most this many change-of-mind episodes per scene: each is a pilot and two episodes of a minute or so.
CHANGE_RUNS_MAX = 100
# --quick: one scene with two seats in view and the moderate user, the change of mind included.
QUICK_SCENES = ("table_rotated",)
QUICK_LEVELS = ("moderate",)


def register(sub):
    p = sub.add_parser("intent", help="intent inference and shared control with simulated users of increasing noise",
                       description=__doc__.split("\n\n")[0])
    p.add_argument("--scenes", nargs="+", metavar="NAME", help="scene names (default: every shipped scene)")
    p.add_argument("--noise", nargs="*", metavar="LEVEL", choices=LEVEL_NAMES,
                   help=f"user noise levels to run, of {', '.join(LEVEL_NAMES)} (default all; --quick: moderate; "
                        "no level: the change-of-mind user alone)")
    p.add_argument("--no-change-of-mind", dest="change_of_mind", action="store_false",
                   help="skip the change-of-mind user")
    p.add_argument("--change-noise", metavar="LEVEL", choices=LEVEL_NAMES,
                   help=f"the change-of-mind user steers with this level's noise, tremor and reaction, of "
                        f"{', '.join(LEVEL_NAMES)} (default: config/users/{CHANGE_USER}.yaml as it is)")
    p.add_argument("--change-runs", metavar="N",
                   type=count_arg("--change-runs", 0, CHANGE_RUNS_MAX, "per scene; each is three simulated episodes"),
                   help=f"change-of-mind episodes per scene, each with its own target and noise (default {CHANGE_RUNS}; "
                        "--quick: 1)")
    p.add_argument("--set", nargs="+", metavar="FIELD=VALUE", dest="belief_set",
                   help="replace belief fields of config/intent.yaml, e.g. --set turn_toward_nats_per_s=2.5")
    p.add_argument("--seed", type=seed_arg(), default=0, help="base seed of every episode (default 0)")
    p.add_argument("--quick", action="store_true",
                   help=f"a handful of episodes: scene {', '.join(QUICK_SCENES)} unless --scenes, level moderate unless --noise")
    p.add_argument("--out", metavar="DIR", help="write episodes.csv, beliefs.csv and PNG plots here")
    p.add_argument("--json", action="store_true", help="print one JSON document on stdout")
    p.set_defaults(func=run)


def change_user(level_name: str | None):
    """config/users/change_mind.yaml, or the steering user of a noise level, who then changes their mind
    (the targets and the change instant are set per episode)."""
    return load_user(CHANGE_USER) if level_name is None else level_user(level_named(level_name))


def aimed_at(spec, seat):
    return dataclasses.replace(spec, target=TargetSpec(near_xy_m=(seat.location.x_m, seat.location.y_m)))


def changing_user(spec, first, second, at_s: float | None):
    """`spec` aimed at `first`, changing to `second` at `at_s` (never when None)."""
    changes = () if at_s is None else (
        TargetChange(at_s=at_s, target=TargetSpec(near_xy_m=(second.location.x_m, second.location.y_m))),)
    return dataclasses.replace(aimed_at(spec, first), changes=changes)


def seen_seats(labels) -> list[str]:
    """Distinct true seats among a frame's location labels (locations on no seat are "none@...")."""
    return sorted({x for x in labels if x and not x.startswith("none@")})


def choose_start(scene, truth, episode, seed: int):
    """(start name, pose, seats seen) of the start whose first frame shows the most seats;
    `episode`: assist.runner.run_shared_episode with the stack bound."""
    usable = {s.id for s in truth.seats if s.dock_free and s.floor_clear}
    best = None
    for name, pose in starts(scene):
        # A zero-length episode: the world, the first full perception frame and its seat labels only.
        r = episode(scene, NoInputUserSpec(), start=pose, seed=seed, timeout_s=0.0)
        seats = seen_seats(r.labels)
        if best is None or len(seats) > len(best[2]):
            best = (name, pose, seats)
        if usable and usable <= set(seats):
            break
    return best


def neighbour(truth, seat, others: list[str]):
    """The seat of `others` nearest `seat`. A change of mind to a neighbouring place stays in the
    camera's view on the way; a seat across the table drops out of view as the chair nears the
    table top, and the belief (and the simulated user) can only hold perceived locations."""
    return min((truth.seat(s) for s in others),
               key=lambda o: (float(np.hypot(*(o.location.xy - seat.location.xy))), o.id))


def change_instant(trace, first_seat: str, duration_s: float, outcome: str) -> float:
    """CHANGE_AFTER_COMMIT_S after the pilot's first commitment to `first_seat`, but no later than
    halfway from that commitment (or the start, when it never came) to the moment the chair came
    to rest (an episode that stops has been still for its last second); to 0.1 s."""
    t_rest = duration_s - 1.0 if outcome in ("docked", "stopped") else duration_s
    t_commit = next((t for t, committed, *_ in trace if committed == first_seat), None)
    t0 = 0.0 if t_commit is None or t_commit >= t_rest else t_commit
    return round(min(t0 + CHANGE_AFTER_COMMIT_S, 0.5 * (t0 + t_rest)), 1)


def change_follow(result, at_s: float | None, second_seat: str | None) -> tuple:
    """(switched_s, top_after_s, commit_after_s) of a planned change of mind, from the traces:
    when the user's target became `second_seat` (None: they never found it among the perceived
    locations), and how long after that the belief's top and its commitment were that seat."""
    if at_s is None or second_seat is None:
        return None, None, None
    switched = next((t for t, seat in result.intended_trace if t >= at_s - 0.05 and seat == second_seat), None)
    if switched is None:
        return None, None, None
    after = lambda k: next((round(row[0] - switched, 3) for row in result.belief_trace  # noqa: E731
                            if row[0] >= switched - 1e-9 and row[k] == second_seat), None)
    return switched, after(2), after(1)


def episode_row(episode: int, kind: str, meta: dict, result) -> dict:
    """Every scalar of one episode (the CSV row and the JSON entry)."""
    r = result
    switched, top_after, commit_after = change_follow(r, meta.get("change_planned_s"), meta.get("second_seat"))
    return {"episode": episode, "kind": kind, **meta, "assisted": r.assisted, "outcome": r.outcome,
            "success": r.success, "intended_seat": r.intended_seat, "final_seat": r.final_seat,
            "inferred_correct": r.inferred_correct, "time_to_correct_commit_s": r.time_to_correct_commit_s,
            "wrong_commitments": r.wrong_commitments, "commitments": r.commitments,
            "lateral_error_m": r.lateral_error_m, "heading_error_deg": r.heading_error_deg,
            "collisions": len(r.collisions), "collision_parts": ";".join(sorted(set(contact_names(r.collisions)))),
            "input_effort": r.input_effort, "input_time_s": r.input_time_s, "duration_s": r.duration_s,
            "wall_s": r.wall_s, "change_at_s": r.change_at_s, "change_top_after_s": r.change_top_after_s,
            "change_commit_after_s": r.change_commit_after_s, "switched_at_s": switched,
            "second_top_after_s": top_after, "second_commit_after_s": commit_after, "plans": r.plans,
            "perceived_seats": ";".join(seen_seats(r.labels))}


def belief_rows(episode: int, result) -> list[dict]:
    """The belief trace in long format; several locations on one seat are summed."""
    out = []
    for t, committed, top, post in result.belief_trace:
        by_seat: dict[str, float] = {}
        for seat, q in post:
            by_seat[seat] = by_seat.get(seat, 0.0) + q
        out.extend({"episode": episode, "t_s": t, "seat": s, "posterior": round(q, 4), "committed": committed,
                    "top": top} for s, q in by_seat.items())
    return out


def _say(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def _progress(kind: str, row: dict) -> None:
    t = row["time_to_correct_commit_s"]
    ch = row["second_commit_after_s"]
    _say(f"[intent] {row['scene']:30s} {row['start']:5s} {kind:11s} {'assisted' if row['assisted'] else 'alone':8s} "
         f"{row['outcome']:11s} want {row['intended_seat'] or '-':14s} got {row['final_seat'] or '-':14s} "
         f"inferred {'-' if row['inferred_correct'] is None else ('yes' if row['inferred_correct'] else 'NO '):3s} "
         f"commit {'-' if t is None else f'{t:.1f} s':>6s} effort {row['input_effort']:5.2f}"
         + ("" if row["change_planned_s"] is None else
            f" change@{row['change_planned_s']:.1f}s " + ("user did not find the second seat" if row["switched_at_s"] is None
                                                         else f"commit+{'-' if ch is None else f'{ch:.1f}'}"))
         + (f" COLLISION {row['collision_parts']}" if row["collisions"] else "") + f"  {row['wall_s']:.1f} s wall")


# ----------------------------------------------------------------------------- the run, step by step
@dataclass(frozen=True)
class _Setup:
    """Everything the episodes need, checked and loaded before the first one runs."""

    seed: int
    change_runs: int
    belief_set: dict
    intent: object          # assist.intent.config.IntentStageConfig with --set applied
    out_dir: Path | None
    scenes: list
    levels: list            # NoiseLevel
    users: dict             # level name -> user spec
    change_spec: object     # the change-of-mind user, or None


@dataclass(frozen=True)
class _Log:
    """What the episodes recorded, in order."""

    rows: list = field(default_factory=list)
    beliefs: list = field(default_factory=list)
    setups: list = field(default_factory=list)
    results: list = field(default_factory=list)

    def record(self, kind: str, meta: dict, result) -> None:
        row = episode_row(len(self.rows), kind, meta, result)
        self.rows.append(row)
        self.beliefs.extend(belief_rows(row["episode"], result))
        self.results.append(result)
        _progress(kind, row)


def _setup(args) -> _Setup:
    """Check and load everything the episodes need, before the simulator starts."""
    change_runs = (1 if args.quick else CHANGE_RUNS) if args.change_runs is None else args.change_runs
    belief_set = belief_overrides(args.belief_set)
    intent = belief_settings(None, belief_set)
    out_dir = optional_folder(args.out)
    names = args.scenes or (list(QUICK_SCENES) if args.quick else shipped_scenes())
    scenes = [load_scene(n) for n in names]  # a bad name fails here, before any episode
    wanted = args.noise if args.noise is not None else (list(QUICK_LEVELS) if args.quick else list(LEVEL_NAMES))
    levels = [lv for lv in LEVELS if lv.name in wanted]
    return _Setup(args.seed, change_runs, belief_set, intent, out_dir, scenes, levels,
                  {lv.name: level_user(lv) for lv in levels},
                  change_user(args.change_noise) if args.change_of_mind else None)


def _scene_episodes(scene, truth, s: _Setup, episode, log: _Log) -> None:
    """Every user level at the scene's target, assisted and alone, then the change-of-mind runs;
    `episode`: assist.runner.run_shared_episode with the stack bound."""
    start, pose, seen = choose_start(scene, truth, episode, episode_seed(s.seed, scene.name, "probe"))
    setup = {"scene": scene.name, "start": start, "seen_seats": seen, "target_seat": None, "second_seat": None,
             "change_at_s": None}
    log.setups.append(setup)
    if not seen:
        _say(f"[intent] {scene.name}: no seat in view from any start; skipped")
        return
    rng = np.random.default_rng(episode_seed(s.seed, scene.name, "target"))
    target = truth.seat(str(rng.choice(seen)))
    setup["target_seat"] = target.id
    for lv in s.levels:
        seed = episode_seed(s.seed, scene.name, lv.name)
        meta = {"scene": scene.name, "start": start, "seed": seed, "target_seat": target.id, "second_seat": None,
                "change_planned_s": None}
        for assisted in (True, False):
            log.record(lv.name, meta, episode(scene, aimed_at(s.users[lv.name], target), start=pose, seed=seed,
                                              assisted=assisted, intent=s.intent))
    if s.change_spec is None or len(seen) < 2:
        return
    setup["changes"] = []
    for run_k in range(s.change_runs):
        _change_episodes(scene, truth, (start, pose, seen), target, run_k, setup, s, episode, log)


def _change_episodes(scene, truth, where, target, run_k: int, setup: dict, s: _Setup, episode, log: _Log) -> None:
    """Run `run_k` of the change of mind: a pilot without the change times it, then assisted and alone."""
    start, pose, seen = where
    # The first run keeps the scene's target and seed as they were before runs were counted.
    extra = () if run_k == 0 else (str(run_k),)
    first = target if run_k == 0 else truth.seat(str(np.random.default_rng(
        episode_seed(s.seed, scene.name, "target", *extra)).choice(seen)))
    second = neighbour(truth, first, [x for x in seen if x != first.id])
    seed = episode_seed(s.seed, scene.name, CHANGE_KIND, *extra)
    pilot = episode(scene, changing_user(s.change_spec, first, second, None), start=pose, seed=seed,
                    assisted=True, intent=s.intent)
    at_s = change_instant(pilot.belief_trace, first.id, pilot.duration_s, pilot.outcome)
    if run_k == 0:
        setup.update(second_seat=second.id, change_at_s=at_s, pilot=dict(outcome=pilot.outcome,
                     duration_s=pilot.duration_s, wall_s=pilot.wall_s))
    setup["changes"].append({"target_seat": first.id, "second_seat": second.id, "change_at_s": at_s, "seed": seed,
                             "pilot": {"outcome": pilot.outcome, "duration_s": pilot.duration_s,
                                       "wall_s": pilot.wall_s}})
    _say(f"[intent] {scene.name:30s} pilot without the change: {pilot.outcome}, rest at {pilot.duration_s:.1f} s; "
         f"change of mind {first.id} -> {second.id} at {at_s:.1f} s")
    meta = {"scene": scene.name, "start": start, "seed": seed, "target_seat": first.id, "second_seat": second.id,
            "change_planned_s": at_s}
    for assisted in (True, False):
        log.record(CHANGE_KIND, meta, episode(scene, changing_user(s.change_spec, first, second, at_s), start=pose,
                                              seed=seed, assisted=assisted, intent=s.intent))


def _document(args, s: _Setup, log: _Log, wall_s: float) -> dict:
    kinds = [lv.name for lv in s.levels] + ([CHANGE_KIND] if any(r["kind"] == CHANGE_KIND for r in log.rows) else [])
    change = {}
    if s.change_spec is not None:
        who = f"config/users/{CHANGE_USER}.yaml" if args.change_noise is None else f"the {args.change_noise} user"
        change = {CHANGE_KIND: {"doc": who + ", retargeted; change halfway through the approach (see setups)",
                                "spec": to_dict(s.change_spec)}}
    return {"experiment": "intent", "seed": s.seed, "quick": args.quick, "change_runs": s.change_runs,
            "belief_set": s.belief_set, "change_noise": args.change_noise,
            "users": {**{lv.name: {"doc": lv.doc, "spec": to_dict(s.users[lv.name])} for lv in s.levels}, **change},
            "follow_within_s": FOLLOW_WITHIN_S, "setups": log.setups,
            **summarise_all(log.rows, kinds, FOLLOW_WITHIN_S),
            "wall_s": wall_s, "episodes": log.rows, "files": []}


def _write_files(out_dir: Path, log: _Log, doc: dict) -> list[str]:
    # matplotlib is imported only when --out asks for the pictures.
    from assist.draw.belief import draw_belief_examples, draw_intent_summary
    rows = log.rows
    with writing_into(out_dir):
        write_csv(rows, out_dir / "episodes.csv", EPISODE_COLUMNS)
        write_csv(log.beliefs, out_dir / "beliefs.csv", BELIEF_COLUMNS)
    kinds = list(doc["summary"])
    examples = [(f"{kind}: {rows[i]['scene']}, start {rows[i]['start']}, assisted, seed {rows[i]['seed']}", log.results[i],
                 rows[i]["switched_at_s"] if rows[i]["switched_at_s"] is not None else rows[i]["change_planned_s"])
                for kind, i in pick_examples(rows, kinds)]
    written = [out_dir / "episodes.csv", out_dir / "beliefs.csv",
               draw_belief_examples(examples, out_dir / "belief_examples.png"),
               draw_intent_summary(doc, out_dir / "summary.png")]
    files = [str(p) for p in written]
    _say(f"[intent] wrote {', '.join(files)}")
    return files


def run(args) -> int:
    s = _setup(args)  # every input checked before the simulator starts
    # The simulator and the docking stack are imported when episodes run: pybullet prints a banner, and
    # both would slow `dockassist --help`.
    from assist.runner import run_shared_episode
    from assist.stack import load_stack  # the docking stack: slow to import, not needed for --help
    from sim.oracle import ground_truth  # pybullet, as above

    stack = load_stack()
    episode = functools.partial(run_shared_episode, stack=stack)
    t0 = time.perf_counter()
    log = _Log()
    for scene in s.scenes:
        _scene_episodes(scene, ground_truth(scene, stack.chair), s, episode, log)
    if not log.rows:
        raise InputError("no episode ran: no scene showed a seat from any of its starts")
    doc = _document(args, s, log, time.perf_counter() - t0)
    if s.out_dir is not None:
        doc["files"] = _write_files(s.out_dir, log, doc)
    report(doc, args.json, print_report)
    return 0
