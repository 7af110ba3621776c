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

import dataclasses

from assist.experiments._args import seat_index, seed_arg
from assist.commands._episode import run_one, say, start_of, summary_lines, user_summary_lines, write_pictures
from assist.outputs import emit_json, output_file
from assist.users.specs import SteeringUserSpec, TargetSpec, load_user
from common.errors import InputError
from sim.scene import load_scene


def register(sub):
    p = sub.add_parser("episode", help="run one closed-loop docking episode in simulation",
                       description=" ".join(__doc__.split("\n\n")[1:]).replace("\n", " "))
    p.add_argument("--scene", required=True, metavar="NAME|PATH", help="a shipped scene name or a scene YAML file")
    p.add_argument("--view", metavar="V", help="start at the scene's viewpoint V (default: its wheelchair_start)")
    p.add_argument("--seed", type=seed_arg(), default=0, metavar="N",
                   help="seed of the sensor noise and of perception (default 0)")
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


def check_pictures(png: str | None, gif: str | None) -> None:
    """Refuse badly named picture files before spending time on the episode."""
    if png is not None:
        output_file(png, ".png", "--png")
    if gif is not None:
        output_file(gif, ".gif", "--gif")


def run(args) -> int:
    if args.user is not None or args.unassisted:
        return run_user(args)
    check_pictures(args.png, args.gif)
    result, scene, truth, stack, where, perception = run_one(args.scene, args.view, args.seed, args.perception,
                                                             args.to, args.quiet)
    written = write_pictures(result, scene, truth, stack.chair, args.png, args.gif,
                             subtitle=f"{where}, {perception}, seed {args.seed}")
    for path in written:
        say(f"dockassist episode: wrote {path}")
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
    if not isinstance(spec, SteeringUserSpec):
        raise InputError(f"--to with --user: a {spec.kind!r} user has no target to aim; --to needs a `kind: steer` user")
    return dataclasses.replace(spec, target=TargetSpec(near_xy_m=(seat.location.x_m, seat.location.y_m)))


def run_user(args) -> int:
    # The simulator and the docking stack are imported when an episode runs: pybullet prints a banner, and
    # both would slow `dockassist --help`.
    from assist.runner import run_shared_episode
    from assist.stack import load_stack  # the docking stack: slow to import, not needed for --help
    from sim.oracle import ground_truth  # pybullet, as above

    check_user_options(args)
    check_pictures(args.png, None)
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
                           progress=None if args.quiet else say)
    written = []
    if args.png:
        from assist.draw.belief import draw_belief  # matplotlib is imported only when a picture is asked for
        title = f"{scene.name}, {where}, user {args.user}, {'assisted' if assisted else 'unassisted'}, seed {args.seed}"
        written.append(str(draw_belief(r, args.png, title=title)))
        say(f"dockassist episode: wrote {written[-1]}")
    if args.json:
        emit_json({"scene": scene.name, "start": where, "seed": args.seed, "user": args.user,
                   "target_seat": None if target is None else target.id, **r.to_dict(), "files": written})
    else:
        print("\n".join(user_summary_lines(r, scene, where, args.user, args.seed)))
    return 0 if r.success else 1
