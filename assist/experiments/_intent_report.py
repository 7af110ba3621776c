"""Summary arithmetic and the printed table of `dockassist experiment intent` (assist/experiments/intent.py).

Rates are over all episodes of a (user kind, assisted) cell: an episode without any commitment
counts as not inferred, one without a correct commitment has no time to it (the count of those
that have one is given beside the median). Times are seconds of simulated time.
"""

from __future__ import annotations

import math

import numpy as np

from assist.experiments._tables import stats

EPISODE_COLUMNS = ["episode", "kind", "scene", "start", "seed", "target_seat", "second_seat", "change_planned_s",
                   "assisted", "outcome", "success", "intended_seat", "final_seat", "inferred_correct",
                   "time_to_correct_commit_s", "wrong_commitments", "commitments", "lateral_error_m",
                   "heading_error_deg", "collisions", "collision_parts", "input_effort", "input_time_s",
                   "duration_s", "wall_s", "change_at_s", "change_top_after_s", "change_commit_after_s", "switched_at_s",
                   "second_top_after_s", "second_commit_after_s", "plans",
                   "perceived_seats"]
BELIEF_COLUMNS = ["episode", "t_s", "seat", "posterior", "committed", "top"]
MODES = ("assisted", "unassisted")


def _censored_stats(values) -> dict:
    """{median, max, n, never} of times in which None means "never": the median ranks a never as
    slower than any time (None when the middle falls on a never); max is over the times."""
    t = [float(x) for x in values if x is not None]
    never = len(values) - len(t)
    v = np.array(t + [np.inf] * never, float)
    med = float(np.median(v)) if v.size else None
    return {"median": med if med is not None and math.isfinite(med) else None, "max": max(t) if t else None,
            "n": len(t), "never": never}


def summarise(rows: list[dict]) -> dict:
    """One (user kind, assisted) cell of the report."""
    n = len(rows)
    if n == 0:
        return {"episodes": 0}
    return {"episodes": n,
            "inferred_correct_rate": sum(1 for r in rows if r["inferred_correct"] is True) / n,
            "no_commitment": sum(1 for r in rows if r["inferred_correct"] is None),
            "time_to_correct_commit_s": stats([r["time_to_correct_commit_s"] for r in rows], "median", "p90"),
            "wrong_commitments_per_episode": sum(r["wrong_commitments"] for r in rows) / n,
            "success_rate": sum(1 for r in rows if r["success"]) / n,
            "episodes_with_collision": sum(1 for r in rows if r["collisions"]),
            "collisions": sum(r["collisions"] for r in rows),
            "input_effort": stats([r["input_effort"] for r in rows], "median"),
            "input_time_s": stats([r["input_time_s"] for r in rows], "median"),
            "outcomes": {o: sum(1 for r in rows if r["outcome"] == o) for o in sorted({r["outcome"] for r in rows})}}


def summarise_change(rows: list[dict], within_s: float) -> dict:
    """The change-of-mind columns: how fast the belief's top and the commitment followed the new seat
    after the user's target became it (`switched_at_s`). An episode in which the user never found
    the second seat among the perceived locations has no change to follow and is counted apart;
    one whose belief never reached (committed to) it counts against "followed", and in the median
    as slower than any that did."""
    changed = [r for r in rows if r["switched_at_s"] is not None]
    return {"episodes": len(rows), "changes": len(changed),
            "user_did_not_find_second_seat": sum(1 for r in rows if r["change_planned_s"] is not None
                                                 and r["switched_at_s"] is None),
            "change_top_after_s": _censored_stats([r["second_top_after_s"] for r in changed]),
            "change_commit_after_s": _censored_stats([r["second_commit_after_s"] for r in changed]),
            "followed_within": sum(1 for r in changed if r["second_commit_after_s"] is not None
                                   and r["second_commit_after_s"] <= within_s),
            "never_committed_to_new": sum(1 for r in changed if r["second_commit_after_s"] is None)}


def summarise_all(rows: list[dict], kinds: list[str], within_s: float) -> dict:
    """{"summary": {kind: {mode: cell}}, "change_of_mind": {mode: change cell}} (the latter only
    when a change-of-mind user ran)."""
    out = {"summary": {k: {m: summarise([r for r in rows if r["kind"] == k and r["assisted"] == (m == "assisted")])
                           for m in MODES} for k in kinds}}
    ch = [r for r in rows if r["kind"] == "change_mind"]
    if ch:
        out["change_of_mind"] = {m: summarise_change([r for r in ch if r["assisted"] == (m == "assisted")], within_s)
                                 for m in MODES}
    return out


def pick_examples(rows: list[dict], kinds: list[str]) -> list[tuple[str, int]]:
    """(kind, row index) of one assisted episode per user kind for the belief plot: the first whose
    first frame showed a choice of seats (and, for a change of mind, in which the change happened)."""
    out = []
    for k in kinds:
        mine = [i for i, r in enumerate(rows) if r["kind"] == k and r["assisted"]]
        good = [i for i in mine if ";" in (rows[i]["perceived_seats"] or "")
                and (k != "change_mind" or rows[i]["switched_at_s"] is not None)]
        if good or mine:
            out.append((k, (good or mine)[0]))
    return out


def _pct(x) -> str:
    return "-" if x is None else f"{100 * x:.0f} %"


def _s(x) -> str:
    return "-" if x is None else f"{x:.1f}"


def print_report(doc: dict, file) -> None:
    summ = doc["summary"]
    head = (f"{'user':11s} {'mode':10s} {'eps':>4s} {'inferred':>8s} {'commit med/p90 s':>17s} {'wrong/ep':>8s} "
            f"{'success':>7s} {'coll':>5s} {'effort':>6s} {'input s':>7s}")
    print(f"intent experiment, seed {doc['seed']}: {len(doc['episodes'])} episodes, {doc['wall_s']:.0f} s wall", file=file)
    print(head, file=file)
    print("-" * len(head), file=file)
    for kind, cells in summ.items():
        for mode, c in cells.items():
            if not c["episodes"]:
                continue
            t = c["time_to_correct_commit_s"]
            tt = f"{_s(t['median'])} / {_s(t['p90'])} ({t['n']})"
            print(f"{kind:11s} {mode:10s} {c['episodes']:4d} {_pct(c['inferred_correct_rate']):>8s} {tt:>17s} "
                  f"{c['wrong_commitments_per_episode']:8.2f} {_pct(c['success_rate']):>7s} "
                  f"{c['episodes_with_collision']:5d} {_s(c['input_effort']['median']):>6s} "
                  f"{_s(c['input_time_s']['median']):>7s}", file=file)
    print("inferred: last commitment = intended seat; commit: from the first input to a correct commitment, "
          "(n) episodes that had one; coll: episodes with a collision; effort: median integral of stick deflection (s); "
          "input s: median time out of the dead zone", file=file)
    ch = doc.get("change_of_mind")
    if ch:
        w = doc["follow_within_s"]
        print(f"\nchange of mind {'mode':10s} {'eps':>4s} {'changed':>7s} {'top after med/max s':>20s} "
              f"{'commit after med/max s':>23s} {f'followed <= {w:g} s':>16s}", file=file)
        for mode, c in ch.items():
            top, com = c["change_top_after_s"], c["change_commit_after_s"]
            print(f"{'':14s} {mode:10s} {c['episodes']:4d} {c['changes']:7d} {_s(top['median']) + ' / ' + _s(top['max']):>20s} "
                  f"{_s(com['median']) + ' / ' + _s(com['max']):>23s} {c['followed_within']:>9d} of {c['changes']:<3d}",
                  file=file)
        print("changed: episodes in which the user's target became the second seat (the others never saw it among "
              "the perceived locations); after: from that instant", file=file)
