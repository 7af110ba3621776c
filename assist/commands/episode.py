"""`dockassist episode`: one closed-loop docking episode in simulation.

The chair starts at a viewpoint of the scene (or its wheelchair start), perceives the tables with
its depth camera (or takes the exact seats with --perception oracle), chooses a docking location
(the nearest free one, or the oracle seat --to INDEX), plans, drives there re-perceiving on the
way, and docks. A progress line per state goes to stderr; the result is a short summary on stdout
or one JSON document (--json). --png draws the episode, --gif animates it.

With --user NAME|FILE a scripted user (config/users/, docs/users.md) drives with the joystick
instead: intent inference works out which perceived location they head for and shared control
blends the planner's command in (assist/shared_control/loop.py); --unassisted lets the user drive
alone. --to INDEX then aims a steering user at that oracle seat; --png draws the belief over time.
Exit status: 0 docked without touching anything, 1 any other outcome, 2 bad input.
"""

from __future__ import annotations

import sys
from pathlib import Path

from assist.cli import emit_json
from common.errors import InputError


def register(sub):
    p = sub.add_parser("episode", help="run one closed-loop docking episode in simulation",
                       description=" ".join(__doc__.split("\n\n")[1:]).replace("\n", " "))
    p.add_argument("--scene", required=True, metavar="NAME|PATH", help="a shipped scene name or a scene YAML file")
    p.add_argument("--view", metavar="V", help="start at the scene's viewpoint V (default: its wheelchair_start)")
    p.add_argument("--seed", type=int, default=0, metavar="N", help="seed of the sensor noise and of perception (default 0)")
    p.add_argument("--perception", choices=("perceived", "oracle"),
                   help="perceived: the perception pipeline on the simulated camera; oracle: the exact seats and "
                        "furniture (default: config/episode.yaml)")
    p.add_argument("--to", metavar="INDEX", help="dock at the oracle seat INDEX (0, 1, ...; `dockassist scene NAME --json` "
                   "lists them) instead of the nearest free location")
    p.add_argument("--json", action="store_true", help="print the result as one JSON document")
    p.add_argument("--png", metavar="FILE", help="draw the episode: top-down view, speed and phases, error to the dock")
    p.add_argument("--gif", metavar="FILE", help="write an animated top-down GIF of the episode")
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    p.add_argument("--user", metavar="NAME|FILE", help="a scripted joystick user (config/users/NAME.yaml or a YAML "
                   "file) drives, with shared control; --png then draws the belief over time")
    p.add_argument("--unassisted", action="store_true", help="with --user: the user drives alone (no blending)")
    p.set_defaults(func=run)


def check_outputs(png: str | None, gif: str | None) -> None:
    """Refuse badly named picture files before spending time on the episode."""
    for what, path, suffix in (("--png", png, ".png"), ("--gif", gif, ".gif")):
        if path is not None and Path(path).suffix.lower() != suffix:
            raise InputError(f"{what} {path}: the file is written as {suffix[1:].upper()}; name it *{suffix}")
        if path is not None and Path(path).is_dir():
            raise InputError(f"{what} {path}: is a folder; give a file name such as {Path(path) / ('episode' + suffix)}")


def check_seed(seed: int) -> int:
    if seed < 0:
        raise InputError(f"--seed {seed}: the seed must be a whole number >= 0")
    return seed


def seat_index(text: str, truth, scene_name: str):
    """The oracle seat named by --to INDEX."""
    seats = truth.seats
    k = text.strip()
    if not k.isdigit():
        raise InputError(f"--to {text!r}: expected a seat index 0..{len(seats) - 1}; `dockassist scene {scene_name} "
                         "--json` lists the seats")
    if not seats:
        raise InputError(f"--to {text}: the scene {scene_name!r} has no seats at all")
    if int(k) >= len(seats):
        raise InputError(f"--to {text}: the scene {scene_name!r} has {len(seats)} seat(s) (indices 0..{len(seats) - 1}); "
                         f"`dockassist scene {scene_name} --json` lists them")
    return seats[int(k)]


def _say(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def start_of(scene, view: str | None):
    """(label, pose) of the start: the viewpoint (ConfigError naming the file when unknown) or the wheelchair start."""
    if view is not None:
        return f"view {view}", scene.viewpoint(view).pose
    return "wheelchair start", scene.wheelchair_start.pose


def summary_lines(result, scene, where: str, perception: str, seed: int) -> list[str]:
    cm = lambda v: "n/a" if v is None else f"{v * 100:+.1f} cm"  # noqa: E731
    deg = "n/a" if result.heading_error_deg is None else f"{result.heading_error_deg:+.1f} deg"
    verdict = "success" if result.success else ("FAILED: touched something" if result.outcome == "docked" else "failed")
    lines = [f"{scene.name}, {where}, {perception} perception, seed {seed}",
             f"  outcome      {result.outcome} ({verdict})" + ("" if result.outcome == "docked" else f": {result.reason}"),
             f"  seat         {result.seat or 'none'}" + (f" (location {result.chosen})" if result.chosen else ""),
             f"  final error  lateral {cm(result.lateral_error_m)}, longitudinal {cm(result.longitudinal_error_m)}, "
             f"heading {deg}  (true pose vs the seat's exact dock pose)"]
    if result.collisions:
        hits = sorted({f"{c.chair_part} with {c.other_owner} {c.other_part}" for c in result.collisions})
        lines.append(f"  collisions   {len(result.collisions)}: " + "; ".join(hits[:4]) + (" ..." if len(hits) > 4 else ""))
    else:
        lines.append("  collisions   none")
    clear = "" if result.min_clearance_m is None else f", min clearance {result.min_clearance_m * 100:.0f} cm"
    lines.append(f"  path         {result.path_length_m:.2f} m driven ({result.reverse_m:.2f} m in reverse, "
                 f"{result.cusps} gear change(s)){clear}")
    ms = lambda v: "n/a" if v is None else f"{v:.0f} ms"  # noqa: E731
    lines.append(f"  time         {result.duration_s:.1f} s simulated, {result.wall_s:.1f} s wall; {result.replans} "
                 f"replan(s), {result.tries} tr{'y' if result.tries == 1 else 'ies'}; median perception "
                 f"{ms(result.perception_ms_median)}, planning {ms(result.planning_ms_median)}")
    return lines


def write_pictures(result, scene, truth, chair, png: str | None, gif: str | None, subtitle: str) -> list[str]:
    from assist.draw.episode import draw_episode, write_episode_gif
    written = []
    if png:
        written.append(str(draw_episode(result, scene, truth, chair, png, subtitle=subtitle)))
    if gif:
        written.append(str(write_episode_gif(result, scene, chair, gif, truth=truth, subtitle=subtitle)))
    return written


def run_one(scene_ref: str, view: str | None, seed: int, perception: str | None, to: str | None, quiet: bool):
    """Load everything, check the inputs, run the episode. Returns (result, scene, truth, stack, where, perception)."""
    from assist.runner import run_episode
    from assist.stack import load_stack
    from sim.oracle import ground_truth, wheelchair_blockers
    from sim.scene import load_scene

    check_seed(seed)
    scene = load_scene(scene_ref)
    where, pose = start_of(scene, view)
    stack = load_stack()
    truth = ground_truth(scene, stack.chair)
    target = None
    if to is not None:
        seat = seat_index(to, truth, scene.name)
        target = seat.location
        if not seat.dock_free:
            _say(f"dockassist episode: warning: seat {seat.id}: the chair at its dock pose would touch "
                 f"{', '.join(seat.dock_blockers) or 'something'}; it is no docking location")
    hits = wheelchair_blockers(scene.solids(), stack.chair, pose)
    if hits:
        _say(f"dockassist episode: warning: the wheelchair at the {where} touches {', '.join(hits)}")
    perception = perception or stack.episode.perception
    result = run_episode(scene, start=pose, seed=seed, stack=stack, perception=perception, target=target,
                         progress=None if quiet else _say)
    return result, scene, truth, stack, where, perception


def run(args) -> int:
    if args.user is not None or args.unassisted:
        return run_user(args)
    check_outputs(args.png, args.gif)
    result, scene, truth, stack, where, perception = run_one(args.scene, args.view, args.seed, args.perception,
                                                             args.to, args.quiet)
    written = write_pictures(result, scene, truth, stack.chair, args.png, args.gif,
                             subtitle=f"{where}, {perception}, seed {args.seed}")
    for path in written:
        _say(f"dockassist episode: wrote {path}")
    if args.json:
        emit_json({"scene": scene.name, "start": where, "seed": args.seed, "perception": perception,
                   "target_seat": None if args.to is None else truth.seats[int(args.to)].id,
                   **result.to_dict(), "files": written})
    else:
        print("\n".join(summary_lines(result, scene, where, perception, args.seed)))
    return 0 if result.success else 1


# ----------------------------------------------------------------------------- --user: shared control
def check_user_options(args) -> None:
    """Refuse option mixes the shared-control episode does not run, before any work."""
    if args.user is None:
        raise InputError("--unassisted needs --user NAME|FILE: it names the scripted user who drives alone")
    if args.perception == "oracle":
        raise InputError("--perception oracle cannot go with --user: the shared-control episode runs perception in "
                         "the loop (the belief is over perceived locations); drop --perception")
    if args.gif is not None:
        raise InputError("--gif cannot go with --user: the animation draws the autonomous episode; use --png for the "
                         "belief over time")


def aim_user(spec, seat):
    """A steering user aimed at the oracle seat `seat` (--to); other kinds have no target."""
    import dataclasses

    from assist.users.scripted import SteeringUserSpec, TargetSpec
    if not isinstance(spec, SteeringUserSpec):
        raise InputError(f"--to with --user: a {spec.kind!r} user has no target to aim; --to needs a `kind: steer` user")
    return dataclasses.replace(spec, target=TargetSpec(near_xy_m=(seat.location.x_m, seat.location.y_m)))


def user_summary_lines(r, scene, where: str, user: str, seed: int) -> list[str]:
    cm = "n/a" if r.lateral_error_m is None else f"{r.lateral_error_m * 100:+.1f} cm"
    deg = "n/a" if r.heading_error_deg is None else f"{r.heading_error_deg:+.1f} deg"
    ok = {True: "yes", False: "NO", None: "no commitment"}[r.inferred_correct]
    t = "never" if r.time_to_correct_commit_s is None else f"{r.time_to_correct_commit_s:.1f} s after the first input"
    lines = [f"{scene.name}, {where}, user {user}, {'assisted' if r.assisted else 'unassisted'}, seed {seed}",
             f"  outcome      {r.outcome} ({'success' if r.success else 'not docked within 3 cm / 2 deg without contact'})",
             f"  seats        intended {r.intended_seat or 'none'}, final {r.final_seat or 'none'}",
             f"  intent       inferred correctly: {ok}; correct commitment {t}; {r.commitments} commitment(s), "
             f"{r.wrong_commitments} wrong",
             f"  input        effort {r.input_effort:.2f} (integral of stick deflection, s), {r.input_time_s:.1f} s out of "
             f"the dead zone",
             f"  final error  lateral {cm}, heading {deg}  (true pose vs the final seat's exact dock pose)"]
    if r.change_at_s is not None:
        f = lambda v: "never" if v is None else f"{v:.1f} s"  # noqa: E731
        lines.append(f"  change       of mind at {r.change_at_s:.1f} s: belief's top followed after {f(r.change_top_after_s)}, "
                     f"commitment after {f(r.change_commit_after_s)}")
    if r.collisions:
        hits = sorted({f"{c.chair_part} with {c.other_owner} {c.other_part}" for c in r.collisions})
        lines.append(f"  collisions   {len(r.collisions)}: " + "; ".join(hits[:4]) + (" ..." if len(hits) > 4 else ""))
    else:
        lines.append("  collisions   none")
    lines.append(f"  time         {r.duration_s:.1f} s simulated, {r.wall_s:.1f} s wall; {r.plans} plan(s)")
    return lines


def run_user(args) -> int:
    from assist.draw.belief import draw_belief
    from assist.shared_control.loop import run_shared_episode
    from assist.stack import load_stack
    from assist.users.scripted import load_user
    from sim.oracle import ground_truth
    from sim.scene import load_scene

    check_user_options(args)
    check_outputs(args.png, None)
    check_seed(args.seed)
    spec = load_user(args.user)  # ConfigError (file: field: problem) for an unknown name or a bad file
    scene = load_scene(args.scene)
    where, pose = start_of(scene, args.view)
    stack = load_stack()
    target = None
    if args.to is not None:
        target = seat_index(args.to, ground_truth(scene, stack.chair), scene.name)
        spec = aim_user(spec, target)
    assisted = not args.unassisted
    r = run_shared_episode(scene, spec, start=pose, seed=args.seed, assisted=assisted, stack=stack,
                           progress=None if args.quiet else _say)
    written = []
    if args.png:
        title = f"{scene.name}, {where}, user {args.user}, {'assisted' if assisted else 'unassisted'}, seed {args.seed}"
        written.append(str(draw_belief(r, args.png, title=title)))
        _say(f"dockassist episode: wrote {written[-1]}")
    if args.json:
        emit_json({"scene": scene.name, "start": where, "seed": args.seed, "user": args.user,
                   "target_seat": None if target is None else target.id, **r.to_dict(), "files": written})
    else:
        print("\n".join(user_summary_lines(r, scene, where, args.user, args.seed)))
    return 0 if r.success else 1
