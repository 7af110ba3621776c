"""The paper's Table II as data, and the printed table and chart of `experiment paper-table2`.

Jain & Argall, "Automated Perception of Safe Docking Locations with Alignment Information for
Assistive Wheelchairs", Table II ("Performance evaluation at varying offset angles on different
docking structures and configurations"): counts summed over 10 runs per (configuration, offset
angle); "-" (no true negatives counted) is None here. Rectangular structures were seen at 0, 45
and -45 degrees offset, circular ones from one view.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

COUNTS = ("safe", "tp", "tn", "fp", "fn")
ANGLE_GROUPS = ("0", "45", "-45", "round")


@dataclass(frozen=True)
class PaperRow:
    scene: str                 # the shipped scene of this configuration
    label: str                 # the paper's "Structure & Configuration"
    views: tuple[str, ...]     # offset angles (the scene's viewpoint names)
    safe: tuple[int, ...]      # "# Safe locations", per view, summed over 10 runs
    tp: tuple[int, ...]
    tn: tuple[int | None, ...]
    fp: tuple[int, ...]
    fn: tuple[int, ...]

    @property
    def round(self) -> bool:
        return len(self.views) == 1

    def angle_group(self, view: str) -> str:
        return "round" if self.round else view

    def at(self, view: str) -> dict:
        k = self.views.index(view)
        return {c: getattr(self, c)[k] for c in COUNTS}


_RECT = ("0", "45", "-45")
_NO_TN = (None, None, None)
PAPER_RUNS = 10
PAPER_TABLE2 = (
    PaperRow("table_4_chairs", "Table - 4 chairs", _RECT, (40, 40, 40), (37, 32, 36), (20, 30, 10), (0, 5, 2), (3, 8, 4)),
    PaperRow("desk", "Desk", _RECT, (10, 10, 10), (10, 10, 9), _NO_TN, (0, 0, 1), (0, 0, 1)),
    PaperRow("desk_2_objects", "Desk - 2 objects", _RECT, (10, 10, 10), (9, 8, 8), (10, 10, 10), (0, 0, 0), (1, 2, 2)),
    PaperRow("workbench", "Workbench", _RECT, (20, 20, 20), (19, 17, 18), _NO_TN, (0, 2, 0), (1, 3, 2)),
    PaperRow("workbench_2_objects", "Workbench - 2 objects", _RECT, (20, 20, 20), (17, 17, 16), _NO_TN, (0, 0, 0),
             (3, 3, 4)),
    PaperRow("workbench_1_object_1_chair", "Workbench - 1 object, 1 chair", _RECT, (10, 10, 10), (9, 8, 8),
             (10, 10, 10), (0, 0, 0), (1, 2, 2)),
    PaperRow("round_table_3_chairs", "Circular table - 3 chairs", ("0",), (10,), (9,), (20,), (0,), (1,)),
    PaperRow("round_table_2_objects_3_chairs", "Circular table - 2 objects, 3 chairs", ("0",), (10,), (8,), (10,), (0,),
             (2,)),
)
PAPER_BY_SCENE = {r.scene: r for r in PAPER_TABLE2}


def precision_recall(tp: int, fp: int, fn: int) -> dict:
    return {"tp": tp, "fp": fp, "fn": fn, "precision": tp / (tp + fp) if tp + fp else None,
            "recall": tp / (tp + fn) if tp + fn else None}


def paper_summary() -> dict:
    """The paper's overall and per-angle precision and recall, from its table."""
    groups: dict[str, list[int]] = {}
    for r in PAPER_TABLE2:
        for v in r.views:
            c = r.at(v)
            for g in ("all", r.angle_group(v)):
                acc = groups.setdefault(g, [0, 0, 0])
                acc[0] += c["tp"]
                acc[1] += c["fp"]
                acc[2] += c["fn"]
    return {g: precision_recall(*groups[g]) for g in ("all", *ANGLE_GROUPS) if g in groups}


# ---------------------------------------------------------------- printing

def _fmt(values) -> str:
    return "/".join("-" if v is None else str(v) for v in values)


def _ratio(v) -> str:
    return "  -  " if v is None else f"{v:.3f}"


def print_table(method: str, rows: list[dict], runs: int, out) -> None:
    """One method's Table II in the paper's layout, each cell "ours [paper]"."""
    print(f"\nTable II, surface method {method}: {runs} run(s) per view, counts summed over runs; "
          f"[paper, {PAPER_RUNS} runs]", file=out)
    head = (f"{'Structure & Configuration':38s} {'Offset angle':13s} {'# Safe locations':22s} {'True Positives':22s} "
            f"{'True Negatives':22s} {'False Positives':19s} {'False Negatives':19s} {'Duplicates':11s} "
            f"{'Unobserved seats/dets'}")
    print(head, file=out)
    print("-" * len(head), file=out)
    for paper in PAPER_TABLE2:
        mine = [r for r in rows if r["scene"] == paper.scene]
        if not mine:
            continue
        by_view = {r["view"]: r for r in mine}
        views = [v for v in paper.views if v in by_view]
        angle = "-" if paper.round else " / ".join(views)

        def cell(c, width):
            ours = _fmt(by_view[v][c] for v in views)
            theirs = _fmt(paper.at(v)[c] for v in views)
            return f"{ours + ' [' + theirs + ']':{width}s}"
        print(f"{paper.label:38s} {angle:13s} {cell('safe', 22)} {cell('tp', 22)} {cell('tn', 22)} {cell('fp', 19)} "
              f"{cell('fn', 19)} {_fmt(by_view[v]['duplicates'] for v in views):11s} "
              f"{_fmt(by_view[v]['unobserved_seats'] for v in views)} / "
              f"{_fmt(by_view[v]['unobserved_detections'] for v in views)}", file=out)


def print_counts(heading: str, counts: dict, out) -> None:
    """`heading`, then one line per (reason, count)."""
    print(heading, file=out)
    for reason, n in counts.items():
        print(f"  {n:5d}  {reason}", file=out)


def _groups(doc: dict):
    """(method, named on its first row only; angle group; its summary; the method's results) of every row."""
    for m, res in doc["results"].items():
        for g, s in res["summary"].items():
            yield (m if g == "all" else ""), g, s, res


def print_summary(doc: dict, out) -> None:
    paper = doc["paper"]["summary"]
    print("\nPrecision and recall, ours [paper]:", file=out)
    print(f"{'method':20s} {'angle':6s} {'TP':>5s} {'FP':>5s} {'FN':>5s}   {'precision':17s} {'recall':17s} "
          f"{'perceive ms (median)'}", file=out)
    for m, g, s, res in _groups(doc):
        p = paper.get(g, {})
        ms = f"{res['perceive_ms']['median']:.0f}" if g == "all" and res["perceive_ms"]["median"] is not None else ""
        print(f"{m:20s} {g:6s} {s['tp']:5d} {s['fp']:5d} {s['fn']:5d}   "
              f"{_ratio(s['precision'])} [{_ratio(p.get('precision'))}]   "
              f"{_ratio(s['recall'])} [{_ratio(p.get('recall'))}]   {ms}", file=out)
    print("\nDiagnostics beside the headline: precision / recall scoring only the locations perception called "
          "free (not those it called unobserved); recall over the seats whose edge the noise-free frame saw:", file=out)
    for m, g, s, _ in _groups(doc):
        f = s["only_free"]
        print(f"{m:20s} {g:6s} only free: TP {f['tp']:4d} FP {f['fp']:4d} FN {f['fn']:4d}  "
              f"precision {_ratio(f['precision'])} recall {_ratio(f['recall'])};  missed with edge out of view "
              f"{s['fn_edge_out_of_view']:4d}, recall with edge in view {_ratio(s['recall_edge_in_view'])}", file=out)
    print("\nClear floor space (ADA 30 x 48 in) in front of the true positives, not part of the counts above "
          "(a seat is its box): blocked in the true geometry (oracle, below the knee height) / reported blocked by "
          "perception (floor_clear false, up to the seated user's head); perception against the oracle at the same "
          "locations: agree, perception clear where the oracle is blocked, perception blocked where the oracle is "
          "clear, floor not seen by perception:", file=out)
    for m, g, s, _ in _groups(doc):
        f = s["floor"]
        print(f"{m:20s} {g:6s} TP {s['tp']:4d}: blocked {f['tp_floor_blocked_truth']:3d} true / "
              f"{f['tp_floor_blocked']:3d} perceived;  agree {f['agree']:4d}, perceived clear but blocked "
              f"{f['missed_block']:3d}, perceived blocked but clear {f['extra_block']:3d}, not seen {f['unseen']:3d}",
              file=out)
    for m, res in doc["results"].items():
        for title, key in (("false positives by reason", "fp_reasons"), ("false negatives by reason", "fn_reasons")):
            if res[key]:
                print_counts(f"\n{m}: {title}:", res[key], out)
        st = res["verdicts_by_status"]
        if st:
            print(f"\n{m}: verdicts by perception status: "
                  + "; ".join(f"{k}: " + ", ".join(f"{v} {n}" for v, n in d.items()) for k, d in st.items()), file=out)


# ---------------------------------------------------------------- files

def write_chart(doc: dict, path: Path) -> None:
    """Recall and precision per (configuration, angle) for each method beside the paper's, and
    per offset angle overall."""
    from matplotlib.figure import Figure  # matplotlib is imported only when --out asks for the chart

    methods = list(doc["results"])
    keys = [(r["scene"], r["view"]) for r in doc["results"][methods[0]]["rows"]]
    names = [f"{PAPER_BY_SCENE[s].label}, {'-' if PAPER_BY_SCENE[s].round else v}" for s, v in keys]
    fig = Figure(figsize=(max(10.0, 0.5 * len(keys) + 4.0), 13.0), layout="constrained")
    ax_r, ax_p, ax_a = fig.subplots(3, 1)
    x = np.arange(len(keys))
    wid = 0.8 / (len(methods) + 1)

    def pr(c, which):
        den = c["tp"] + (c["fn"] if which == "recall" else c["fp"])
        return c["tp"] / den if den else np.nan

    for ax, which in ((ax_r, "recall"), (ax_p, "precision")):
        paper = [pr(PAPER_BY_SCENE[s].at(v), which) for s, v in keys]
        ax.bar(x - 0.4 + wid / 2, paper, wid, color="#999999", label="paper")
        for k, m in enumerate(methods):
            ours = [pr(r, which) for r in doc["results"][m]["rows"]]
            ax.bar(x - 0.4 + wid * (k + 1.5), ours, wid, label=m)
        ax.set_ylabel(which)
        ax.set_ylim(0.0, 1.05)
        ax.set_xticks(x, names, fontsize=7, rotation=35, ha="right", rotation_mode="anchor")
        ax.grid(axis="y", alpha=0.3)
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    groups = [g for g in ("all", *ANGLE_GROUPS) if g in doc["paper"]["summary"]]
    xa = np.arange(len(groups))
    wa = 0.8 / (2 * (len(methods) + 1))
    series = [("paper", doc["paper"]["summary"])] + [(m, doc["results"][m]["summary"]) for m in methods]
    for k, (name, summ) in enumerate(series):
        for j, which in enumerate(("precision", "recall")):
            vals = [summ.get(g, {}).get(which) for g in groups]
            vals = [np.nan if v is None else v for v in vals]
            ax_a.bar(xa - 0.4 + wa * (2 * k + j + 0.5), vals, wa, label=f"{name} {which}",
                     hatch="//" if which == "recall" else None, color=f"C{k - 1}" if k else "#999999", alpha=0.9)
    ax_a.set_xticks(xa, [f"angle {g}" if g not in ("all", "round") else g for g in groups])
    ax_a.set_ylim(0.0, 1.05)
    ax_a.set_ylabel("precision / recall (hatched)")
    ax_a.grid(axis="y", alpha=0.3)
    ax_a.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    fig.suptitle(f"Table II reproduction: {doc['runs']} run(s) per view, seed {doc['seed']}", fontsize=10)
    fig.savefig(path, dpi=130)
