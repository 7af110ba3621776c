"""One docking episode for `dockassist episode` and `dockassist demo`: the start, the seat asked for,
the run, the summary lines and the pictures (this module registers no subcommand)."""

from __future__ import annotations

import sys

from assist.experiments._args import seat_index
from sim.scene import load_scene


def say(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def start_of(scene, view: str | None):
    """(label, pose) of the start: the viewpoint (ConfigError naming the file when unknown) or the wheelchair start."""
    return ("wheelchair start" if view is None else f"view {view}"), scene.start_pose(view)


def _cm(v) -> str:
    return "n/a" if v is None else f"{v * 100:+.1f} cm"


def _deg(v) -> str:
    return "n/a" if v is None else f"{v:+.1f} deg"


def contacts_line(collisions) -> str:
    """The summary's collisions line: how many, and the first four distinct (chair part, other part) pairs."""
    if not collisions:
        return "  collisions   none"
    hits = sorted({f"{c.chair_part} with {c.other_owner} {c.other_part}" for c in collisions})
    return f"  collisions   {len(collisions)}: " + "; ".join(hits[:4]) + (" ..." if len(hits) > 4 else "")


def summary_lines(result, scene, where: str, perception: str, seed: int) -> list[str]:
    verdict = "success" if result.success else ("FAILED: touched something" if result.outcome == "docked" else "failed")
    lines = [f"{scene.name}, {where}, {perception} perception, seed {seed}",
             f"  outcome      {result.outcome} ({verdict})" + ("" if result.outcome == "docked" else f": {result.reason}"),
             f"  seat         {result.seat or 'none'}" + (f" (location {result.chosen})" if result.chosen else ""),
             f"  final error  lateral {_cm(result.lateral_error_m)}, longitudinal {_cm(result.longitudinal_error_m)}, "
             f"heading {_deg(result.heading_error_deg)}  (true pose vs the seat's exact dock pose)",
             contacts_line(result.collisions)]
    clear = "" if result.min_clearance_m is None else f", min clearance {result.min_clearance_m * 100:.0f} cm"
    lines.append(f"  path         {result.path_length_m:.2f} m driven ({result.reverse_m:.2f} m in reverse, "
                 f"{result.cusps} gear change(s)){clear}")
    ms = lambda v: "n/a" if v is None else f"{v:.0f} ms"  # noqa: E731
    lines.append(f"  time         {result.duration_s:.1f} s simulated, {result.wall_s:.1f} s wall; {result.replans} "
                 f"replan(s), {result.tries} tr{'y' if result.tries == 1 else 'ies'}; median perception "
                 f"{ms(result.perception_ms_median)}, planning {ms(result.planning_ms_median)}")
    return lines


def user_summary_lines(r, scene, where: str, user: str, seed: int) -> list[str]:
    ok = {True: "yes", False: "NO", None: "no commitment"}[r.inferred_correct]
    t = "never" if r.time_to_correct_commit_s is None else f"{r.time_to_correct_commit_s:.1f} s after the first input"
    lines = [f"{scene.name}, {where}, user {user}, {'assisted' if r.assisted else 'unassisted'}, seed {seed}",
             f"  outcome      {r.outcome} ({'success' if r.success else 'not docked within 3 cm / 2 deg without contact'})",
             f"  seats        intended {r.intended_seat or 'none'}, final {r.final_seat or 'none'}",
             f"  intent       inferred correctly: {ok}; correct commitment {t}; {r.commitments} commitment(s), "
             f"{r.wrong_commitments} wrong",
             f"  input        effort {r.input_effort:.2f} (integral of stick deflection, s), {r.input_time_s:.1f} s out of "
             f"the dead zone",
             f"  final error  lateral {_cm(r.lateral_error_m)}, heading {_deg(r.heading_error_deg)}  (true pose vs the "
             f"final seat's exact dock pose)"]
    if r.change_at_s is not None:
        f = lambda v: "never" if v is None else f"{v:.1f} s"  # noqa: E731
        lines.append(f"  change       of mind at {r.change_at_s:.1f} s: belief's top followed after {f(r.change_top_after_s)}, "
                     f"commitment after {f(r.change_commit_after_s)}")
    lines.append(contacts_line(r.collisions))
    lines.append(f"  time         {r.duration_s:.1f} s simulated, {r.wall_s:.1f} s wall; {r.plans} plan(s)")
    return lines


def write_pictures(result, scene, truth, chair, png: str | None, gif: str | None, subtitle: str) -> list[str]:
    written = []
    if png:
        from assist.draw.episode import draw_episode  # matplotlib is imported only when a picture is asked for
        written.append(str(draw_episode(result, scene, truth, chair, png, subtitle=subtitle)))
    if gif:
        from assist.draw.episode_gif import write_episode_gif  # matplotlib, only for a picture
        written.append(str(write_episode_gif(result, scene, chair, gif, truth=truth, subtitle=subtitle)))
    return written


def run_one(scene_ref: str, view: str | None, seed: int, perception: str | None, to: str | None, quiet: bool):
    """Load everything, check the inputs, run the episode. Returns (result, scene, truth, stack, where, perception)."""
    # The simulator and the docking stack are imported when an episode runs: pybullet prints a banner, and
    # both would slow `dockassist --help`.
    from assist.runner import run_episode
    from assist.stack import load_stack  # the docking stack: slow to import, not needed for --help
    from sim.oracle import ground_truth, wheelchair_blockers  # pybullet, as above

    scene = load_scene(scene_ref)
    where, pose = start_of(scene, view)
    stack = load_stack()
    truth = ground_truth(scene, stack.chair)
    target = None
    if to is not None:
        seat = seat_index(to, truth, scene.name)
        target = seat.location
        if not seat.dock_free:
            say(f"dockassist episode: warning: seat {seat.id}: the chair at its dock pose would touch "
                f"{', '.join(seat.dock_blockers) or 'something'}; it is no docking location")
    hits = wheelchair_blockers(scene.solids(), stack.chair, pose)
    if hits:
        say(f"dockassist episode: warning: the wheelchair at the {where} touches {', '.join(hits)}")
    perception = perception or stack.episode.perception
    result = run_episode(scene, start=pose, seed=seed, stack=stack, perception=perception, target=target,
                         progress=None if quiet else say)
    return result, scene, truth, stack, where, perception
