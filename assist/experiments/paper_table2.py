"""`dockassist experiment paper-table2`: the paper's Table II on its eight configurations, scored
against the ground-truth oracle.

Each configuration is seen from the paper's offset angles (0, 45 and -45 degrees for rectangular
structures, one view of a round table) for `--runs` frames with independent Kinect noise (seed
S + run, mixed with the scene and the view, so every (scene, view, run) has its own noise; run k
is the frame of `dockassist perceive --scene NAME --view V --seed S+k`), and
each frame is perceived once per surface method. Counts are summed over runs, as the paper did.
The noise-free render of each view, made once, decides which seats and detected boxes the camera
saw at all (unobserved ones are counted apart).
"""

from __future__ import annotations

import dataclasses
import math
import sys
import time
from collections import Counter

from assist.experiments._args import add_frame_runs
from assist.experiments._table2_report import (PAPER_TABLE2, paper_summary, precision_recall, print_summary,
                                               print_table, write_chart)
from assist.experiments._tables import stats
from assist.outputs import optional_folder, report, write_csv, writing_into
from common.config import load_stage
from common.robot import CameraConfig, WheelchairConfig
from perception.config import load_perception_config
from sim.scene import load_scene

METHODS = ("vertical_histogram", "ransac")
# Clear floor space of the true positives (assist.evaluation.scoring.floor_agreement), beside the headline counts.
FLOOR_COUNTS = ("tp_floor_blocked_truth", "tp_floor_blocked", "agree", "missed_block", "extra_block", "unseen")
_SUMMED = ("seats", "safe", "tp", "tn", "fp", "fn", "duplicates", "unobserved_seats", "unobserved_detections",
           "detections", "fn_edge_out_of_view", "free_tp", "free_tn", "free_fp", "free_fn",
           *(f"floor_{k}" for k in FLOOR_COUNTS))
_EXAMPLES_PER_REASON = 3


def register(sub):
    p = sub.add_parser("paper-table2", help="the paper's Table II (safe docking locations at offset angles), scored",
                       description=__doc__.split("\n\n")[0])
    add_frame_runs(p, "noisy frames per (configuration, view) (default 10, as the paper)")
    p.add_argument("--method", choices=[*METHODS, "both"], default="both",
                   help="surface method of perception (default both: vertical_histogram, and ransac as in the paper)")
    p.add_argument("--scenes", nargs="+", metavar="NAME", choices=[r.scene for r in PAPER_TABLE2],
                   help="only these configurations (default all eight)")
    p.add_argument("--config", metavar="YAML", default=None, help="perception settings (default config/perception.yaml)")
    p.add_argument("--out", metavar="DIR", help="write frames.csv (every scene, view, run, method) and summary.png here")
    p.add_argument("--json", action="store_true", help="print one JSON document on stdout")
    p.set_defaults(func=run)


def _category(reason: str) -> str:
    return "blocked" if reason.startswith("blocked by") else reason


def _summarise(method, frames, details, min_support: float) -> dict:
    mine = [f for f in frames if f["method"] == method]
    rows = []
    for paper in PAPER_TABLE2:
        for v in paper.views:
            fs = [f for f in mine if f["scene"] == paper.scene and f["view"] == v]
            if fs:
                row = {"scene": paper.scene, "label": paper.label, "view": v, "angle_group": paper.angle_group(v),
                       "runs": len(fs)}
                for c in _SUMMED:
                    row[c] = sum(f[c] for f in fs)
                row["paper"] = paper.at(v)
                rows.append(row)
    summary = {}
    for g in ("all", "0", "45", "-45", "round"):
        rs = [r for r in rows if g == "all" or r["angle_group"] == g]
        if rs:
            tot = {c: sum(r[c] for r in rs) for c in _SUMMED}
            summary[g] = precision_recall(tot["tp"], tot["fp"], tot["fn"])
            summary[g].update({c: tot[c] for c in ("tn", "duplicates", "safe", "fn_edge_out_of_view")})
            summary[g]["floor"] = {k: tot[f"floor_{k}"] for k in FLOOR_COUNTS}
            # Diagnostics beside the headline (not instead of it): scoring only the locations
            # perception called free, and recall over the seats whose edge the camera saw.
            summary[g]["only_free"] = precision_recall(tot["free_tp"], tot["free_fp"], tot["free_fn"])
            seen = tot["tp"] + tot["fn"] - tot["fn_edge_out_of_view"]
            summary[g]["recall_edge_in_view"] = tot["tp"] / seen if seen else None
    det = [d for d in details if d["method"] == method]
    fp_reasons = Counter(fp["reason"] for d in det for fp in d["false_positives"])
    fn_reasons = Counter(f"{m['reason']} [edge {'in' if m['edge_in_view'] >= min_support else 'out of'} view]"
                         for d in det for m in d["missed_seats"])
    by_status, by_cand_method = {}, {}
    for d in det:
        for status, cmethod, verdict in d["verdicts"]:
            by_status.setdefault(status, Counter())[verdict] += 1
            by_cand_method.setdefault(cmethod, Counter())[verdict] += 1
    examples = {"fp": {}, "fn": {}}
    for d in det:
        where = {"scene": d["scene"], "view": d["view"], "run": d["run"]}
        for fp in d["false_positives"]:
            ex = examples["fp"].setdefault(fp["reason"], [])
            if len(ex) < _EXAMPLES_PER_REASON:
                ex.append({**where, **fp})
        for m in d["missed_seats"]:
            ex = examples["fn"].setdefault(m["reason"], [])
            if len(ex) < _EXAMPLES_PER_REASON:
                ex.append({**where, **m, "detections": d["detections"]})
    return {"rows": rows, "summary": summary,
            "perceive_ms": stats([f["perceive_ms"] for f in mine], "median", "p95", "max", count=False),
            "fp_reasons": dict(fp_reasons.most_common()),
            "fp_categories": dict(Counter(_category(r) for r in fp_reasons.elements()).most_common()),
            "fn_reasons": dict(fn_reasons.most_common()),
            "verdicts_by_status": {k: dict(v) for k, v in sorted(by_status.items())},
            "verdicts_by_candidate_method": {k: dict(v) for k, v in sorted(by_cand_method.items())},
            "examples": examples}


def _detail(paper, name: str, k: int, m: str, judged, diag: dict) -> dict:
    """What `_summarise` reads of one frame besides its row: the diagnosis, each detection and its verdict."""
    cands, labels = judged.result.candidates, judged.score.labels
    return {"scene": paper.scene, "view": name, "run": k, "method": m, **diag,
            "detections": [{"x_m": c.location.x_m, "y_m": c.location.y_m, "yaw_deg": math.degrees(c.location.yaw_rad),
                            "status": c.status, "verdict": l.verdict, "reason": l.reason} for c, l in zip(cands, labels)],
            "verdicts": [(cands[l.index].status, cands[l.index].method, l.verdict) for l in labels]}


def run(args) -> int:
    # The simulator is imported when frames are rendered: pybullet prints a banner and would slow --help.
    from assist.experiments._frames import frame_row, judged_frames
    from sim.oracle import ground_truth  # pybullet, as above

    methods = METHODS if args.method == "both" else (args.method,)
    base_cfg = load_perception_config(args.config)
    configs = {m: dataclasses.replace(base_cfg, surface_method=m) for m in methods}
    chair = load_stage(WheelchairConfig, "wheelchair")
    camera = load_stage(CameraConfig, "camera")
    wanted = set(args.scenes or [r.scene for r in PAPER_TABLE2])
    out_dir = optional_folder(args.out)

    t0 = time.perf_counter()
    frames, details = [], []
    for paper in (r for r in PAPER_TABLE2 if r.scene in wanted):
        scene = load_scene(paper.scene)
        truth = ground_truth(scene, chair)
        for name in paper.views:
            for k, key, m, judged, free, diag in judged_frames(scene, name, truth, args.runs, args.seed, configs,
                                                               chair, camera):
                row = frame_row(paper.scene, name, k, key[0], m, judged, free, diag, base_cfg)
                frames.append(row)
                details.append(_detail(paper, name, k, m, judged, diag))
                print(f"[paper-table2] {paper.scene:32s} view {name:>3s} run {k:2d} {m:18s} safe {row['safe']} "
                      f"TP {row['tp']} TN {row['tn']} FP {row['fp']} FN {row['fn']} dup {row['duplicates']} "
                      f"{row['perceive_ms']:.0f} ms" + (f"  FP: {row['fp_reasons']}" if row["fp"] else ""),
                      file=sys.stderr, flush=True)
    doc = {"experiment": "paper-table2", "runs": args.runs, "seed": args.seed, "methods": list(methods),
           "scoring": "assist.evaluation.scoring (docs/architecture.md, Perception: what is reported, and how it is scored): TP "
                      "within 0.10 m of a true edge, heading within 10 deg, box free; unobserved seats and detections "
                      "counted apart; the clear floor space of the TPs judged beside the counts (summary 'floor')",
           "perception": {"floor_blocked": base_cfg.floor_blocked, "min_edge_support": base_cfg.min_edge_support},
           "paper": {"runs": 10, "rows": [dataclasses.asdict(r) for r in PAPER_TABLE2 if r.scene in wanted],
                     "summary": paper_summary()},
           "results": {m: _summarise(m, frames, details, base_cfg.min_edge_support) for m in methods},
           "wall_s": time.perf_counter() - t0, "frames": frames}
    if out_dir is not None:
        with writing_into(out_dir):
            write_csv(frames, out_dir / "frames.csv")
            write_chart(doc, out_dir / "summary.png")
        print(f"[paper-table2] wrote {out_dir / 'frames.csv'} and {out_dir / 'summary.png'}", file=sys.stderr)
    report(doc, args.json, _print)
    return 0


def _print(doc: dict, out) -> None:
    for m in doc["methods"]:
        print_table(m, doc["results"][m]["rows"], doc["runs"], out)
    print_summary(doc, out)
