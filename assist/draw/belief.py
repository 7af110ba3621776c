"""Pictures of intent inference: the belief over time of one shared-control episode (each seat's
posterior, the seat the user intends and the one the belief commits to, the change-of-mind
instant), and the summary figure of `dockassist experiment intent`.

The traces come from `assist.evaluation.shared_metrics.SharedResult`: `belief_trace` rows
`(t_s, committed_seat, top_seat, ((seat, posterior), ...))` every 0.1 s and `intended_trace`
`(t_s, seat)` at each change of the user's target. Locations that lie on no true seat
("none@x,y") are drawn summed as one "no true seat" line; several locations on one seat are summed.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from assist.outputs import output_file, save_figure

NO_SEAT = "no true seat"
NO_SEAT_COLOUR = "#7f7f7f"
ASSISTED_COLOUR = "#2e86c1"
ALONE_COLOUR = "#e67e22"


def _seat_name(label: str | None) -> str | None:
    return None if label is None else (NO_SEAT if label.startswith("none@") else label)


def intended_at(intended_trace, t_s: float) -> str | None:
    """The seat the user intended at time t_s (None before their first target)."""
    seat = None
    for t, s in intended_trace:
        if t <= t_s + 1e-9:
            seat = s
    return seat


def belief_series(result) -> dict:
    """Arrays for plotting: t (n,), seats (intended ones first), posterior {seat: (n,) with NaN
    where the seat was not among the belief's locations}, committed and intended (n,) lists."""
    trace = result.belief_trace
    t = np.array([row[0] for row in trace], float)
    found: dict[str, None] = {}
    for _, _, _, post in trace:
        for s, _ in post:
            found.setdefault(_seat_name(s))
    wanted = list(dict.fromkeys(s for _, s in result.intended_trace))
    seats = wanted + sorted(s for s in found if s not in wanted and s != NO_SEAT) + ([NO_SEAT] if NO_SEAT in found else [])
    post = {s: np.full(len(trace), np.nan) for s in seats}
    for k, (_, _, _, ps) in enumerate(trace):
        for s, q in ps:
            name = _seat_name(s)
            post[name][k] = q if np.isnan(post[name][k]) else post[name][k] + q
    committed = [_seat_name(row[1]) for row in trace]
    intended = [intended_at(result.intended_trace, ti) for ti in t]
    return {"t": t, "seats": seats, "posterior": post, "committed": committed, "intended": intended}


def _colours(seats) -> dict:
    palette = ["#c0392b", "#27ae60", "#8e44ad", "#2980b9", "#d35400", "#16a085", "#f1c40f", "#2c3e50"]
    out, k = {}, 0
    for s in seats:
        if s == NO_SEAT:
            out[s] = NO_SEAT_COLOUR
        else:
            out[s] = palette[k % len(palette)]
            k += 1
    return out


def _runs(t: np.ndarray, labels: list, dt: float):
    """(start, width, label) of each run of one non-None label."""
    out, k = [], 0
    while k < len(labels):
        j = k
        while j + 1 < len(labels) and labels[j + 1] == labels[k]:
            j += 1
        if labels[k] is not None:
            out.append((t[k], t[j] - t[k] + dt, labels[k]))
        k = j + 1
    return out


_FROM_RESULT = object()


def draw_belief_axes(ax, strip, result, title: str | None = None, change_at_s=_FROM_RESULT) -> None:
    """The posterior of each seat over time on `ax`; intended and committed seat as bars on `strip`.
    The change-of-mind mark is at `change_at_s` (None: no mark; default: the result's own)."""
    change = result.change_at_s if change_at_s is _FROM_RESULT else change_at_s
    ser = belief_series(result)
    t, seats = ser["t"], ser["seats"]
    col = _colours(seats)
    since = {}
    for t0, s in result.intended_trace:
        since.setdefault(s, t0)
    wanted = set(since)
    if len(t) == 0:
        ax.text(0.5, 0.5, f"no belief: {result.outcome}", ha="center", va="center", transform=ax.transAxes)
    for s in seats:
        mine = s in wanted
        ax.plot(t, ser["posterior"][s], color=col[s], lw=2.6 if mine else 1.1, ls="-" if mine else "--",
                label=s + (f"  (intended from {since[s]:.1f} s)" if mine else ""), zorder=3 if mine else 2)
    # The first correct commitment: the belief commits to the seat intended at that moment.
    hit = next((k for k in range(len(t)) if ser["committed"][k] is not None
                and ser["committed"][k] == ser["intended"][k]), None)
    if hit is not None:
        s = ser["committed"][hit]
        y = ser["posterior"][s][hit]
        ax.plot([t[hit]], [0.5 if np.isnan(y) else y], marker="*", ms=13, color=col[s], mec="black", mew=0.7, zorder=5,
                label=f"first correct commitment (at {t[hit]:.1f} s)", ls="none")
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 0.1
    for row, labels in ((1, ser["intended"]), (0, ser["committed"])):
        for x0, w, s in _runs(t, labels, dt):
            strip.broken_barh([(x0, w)], (row - 0.38, 0.76), facecolors=col.get(s, NO_SEAT_COLOUR), edgecolor="none")
    strip.set_yticks([0, 1], ["committed", "intended"], fontsize=8)
    strip.set_ylim(-0.6, 1.6)
    if change is not None:
        for a in (ax, strip):
            a.axvline(change, color="black", ls=":", lw=1.4, zorder=4)
        ax.text(change, 0.03, f" change of mind ({change:.1f} s)", fontsize=8, va="bottom",
                ha="left", transform=ax.get_xaxis_transform(), bbox=dict(fc="white", ec="none", alpha=0.8))
    ax.set_ylim(-0.02, 1.02)
    ax.set_ylabel("posterior", fontsize=9)
    ax.grid(alpha=0.3)
    ax.tick_params(labelsize=8, labelbottom=False)
    strip.tick_params(axis="x", labelsize=8)
    strip.set_xlabel("time (s)", fontsize=9)
    strip.grid(axis="x", alpha=0.3)
    end = max(float(t[-1]) + dt if len(t) else 1.0, result.duration_s)
    ax.set_xlim(0.0, end)
    strip.set_xlim(0.0, end)
    ax.legend(fontsize=7.5, loc="center right", framealpha=0.9)
    if title:
        ax.set_title(title, fontsize=9.5)


def episode_caption(result) -> str:
    t = result.time_to_correct_commit_s
    ok = {True: "yes", False: "NO", None: "no commitment"}[result.inferred_correct]
    return (f"{'assisted' if result.assisted else 'unassisted'}, {result.outcome}"
            f"{' (success)' if result.success else ''}; inferred: {ok}; correct commitment "
            f"{'never' if t is None else f'{t:.1f} s after the first input'}; {result.wrong_commitments} wrong; "
            f"effort {result.input_effort:.2f}")


_WHAT = "belief figure"


def _writable(path) -> Path:
    return output_file(path, ".png", _WHAT)


def _save(fig: Figure, out: Path, dpi: int) -> Path:
    return save_figure(fig, out, _WHAT, dpi)


def draw_belief(result, path, title: str | None = None, dpi: int = 130) -> Path:
    """One episode's belief over time, written to `path` (PNG)."""
    out = _writable(path)
    fig = Figure(figsize=(10.0, 4.8), layout="constrained")
    ax, strip = fig.subplots(2, 1, sharex=True, height_ratios=[4, 1])
    draw_belief_axes(ax, strip, result, (f"{title}\n" if title else "") + episode_caption(result))
    return _save(fig, out, dpi)


def draw_belief_examples(examples, path, dpi: int = 110) -> Path:
    """Several episodes' beliefs, one panel each: `examples` is [(title, SharedResult, change_at_s), ...]
    (change_at_s as in `draw_belief_axes`: None for no mark)."""
    out = _writable(path)
    n = max(1, len(examples))
    fig = Figure(figsize=(10.0, 3.9 * n), layout="constrained")
    subs = fig.subfigures(n, 1, squeeze=False)[:, 0]
    for sub, (title, result, change_at_s) in zip(subs, examples):
        ax, strip = sub.subplots(2, 1, sharex=True, height_ratios=[4, 1])
        draw_belief_axes(ax, strip, result, f"{title}\n{episode_caption(result)}", change_at_s)
    if not examples:
        subs[0].text(0.5, 0.5, "no episode ran", ha="center", va="center")
    return _save(fig, out, dpi)


def draw_intent_summary(doc: dict, path, dpi: int = 110) -> Path:
    """Assisted vs unassisted per user kind: success rate, inferred-correct rate, median time to a
    correct commitment, median input effort."""
    out = _writable(path)
    kinds = list(doc["summary"])
    fig = Figure(figsize=(11.0, 7.5), layout="constrained")
    axes = fig.subplots(2, 2).ravel()
    panels = (("docking success rate", lambda c: c.get("success_rate"), (0.0, 1.05)),
              ("inferred == intended (last commitment)", lambda c: c.get("inferred_correct_rate"), (0.0, 1.05)),
              ("median time to a correct commitment (s)",
               lambda c: c.get("time_to_correct_commit_s", {}).get("median"), None),
              ("median input effort (s of full deflection)", lambda c: c.get("input_effort", {}).get("median"), None))
    x = np.arange(len(kinds))
    for ax, (name, get, ylim) in zip(axes, panels):
        for k, (mode, colour) in enumerate((("assisted", ASSISTED_COLOUR), ("unassisted", ALONE_COLOUR))):
            vals = [get(doc["summary"][kd][mode]) if doc["summary"][kd][mode].get("episodes") else None for kd in kinds]
            ys = [np.nan if v is None else v for v in vals]
            bars = ax.bar(x + (k - 0.5) * 0.38, ys, 0.38, color=colour, label=mode)
            for b, v in zip(bars, vals):
                ax.text(b.get_x() + b.get_width() / 2, 0 if v is None else v, "n/a" if v is None else
                        (f"{100 * v:.0f}%" if ylim else f"{v:.1f}"), ha="center", va="bottom", fontsize=7.5)
        ax.set_title(name, fontsize=10)
        ax.set_xticks(x, [f"{kd}\n(n = {doc['summary'][kd]['assisted'].get('episodes', 0)} + "
                          f"{doc['summary'][kd]['unassisted'].get('episodes', 0)})" for kd in kinds], fontsize=8.5)
        if ylim:
            ax.set_ylim(*ylim)
        else:
            ax.set_ylim(0.0, max([1.0] + [b.get_height() * 1.2 for b in ax.patches if np.isfinite(b.get_height())]))
        ax.grid(axis="y", alpha=0.3)
    fig.legend(handles=[Line2D([], [], color=ASSISTED_COLOUR, lw=8, label="assisted (shared control)"),
                        Line2D([], [], color=ALONE_COLOUR, lw=8, label="unassisted (the user alone)")],
               fontsize=9, loc="outside lower center", ncol=2, frameon=False)
    fig.suptitle(f"dockassist experiment intent, seed {doc['seed']}: {len(doc['episodes'])} episodes", fontsize=11)
    return _save(fig, out, dpi)
