"""`dockassist experiment perception-scenes`: perception scored against the ground-truth oracle on
every shipped scene from every one of its viewpoints, beyond the paper's eight configurations.

Each (scene, viewpoint) is rendered `--runs` times with independent Kinect noise, run k being the
frame of `dockassist perceive --scene NAME --view V --seed S+k` (the same frames as paper-table2 for
the views they share), and perceived once with the given settings. This is the measurement behind
the numbers in config/perception.yaml that say "the 12 shipped scenes, every viewpoint": compare two
settings by running it with `--config` on each.
"""

from __future__ import annotations

import sys
import time
from collections import Counter

from assist.experiments._args import add_frame_runs
from assist.experiments._table2_report import precision_recall, print_counts
from assist.experiments._tables import stats
from assist.outputs import optional_folder, report, write_csv, writing_into
from common.config import load_stage
from common.robot import CameraConfig, WheelchairConfig
from perception.config import load_perception_config
from sim.scene import load_scene, shipped_scenes

_SUMMED = ("seats", "tp", "fp", "fn", "tn", "duplicates", "unobserved_seats", "unobserved_detections")


def register(sub):
    p = sub.add_parser("perception-scenes", help="perception scored on every shipped scene and viewpoint",
                       description=__doc__.split("\n\n")[0])
    add_frame_runs(p, "noisy frames per (scene, viewpoint) (default 10)")
    p.add_argument("--scenes", nargs="+", metavar="NAME", choices=shipped_scenes(),
                   help="only these shipped scenes (default all)")
    p.add_argument("--config", metavar="YAML", default=None, help="perception settings (default config/perception.yaml)")
    p.add_argument("--out", metavar="DIR", help="write frames.csv (every scene, viewpoint and run) here")
    p.add_argument("--json", action="store_true", help="print one JSON document on stdout")
    p.set_defaults(func=run)


def _judge_scenes(args, pcfg, chair, camera) -> tuple[list[dict], Counter, Counter]:
    """(a row per frame, false-positive reasons, false-negative reasons) of every scene and viewpoint."""
    # The simulator is imported when frames are rendered: pybullet prints a banner and would slow --help.
    from assist.experiments._frames import frame_row, judged_frames
    from sim.oracle import ground_truth  # pybullet, as above

    frames, fp_reasons, fn_reasons = [], Counter(), Counter()
    for name in args.scenes or shipped_scenes():
        scene = load_scene(name)
        truth = ground_truth(scene, chair)
        views = [v.name for v in scene.viewpoints]
        if not views:
            print(f"[perception-scenes] {name}: no viewpoints, skipped", file=sys.stderr)
        for v in views:
            for k, key, method, judged, free, diag in judged_frames(scene, v, truth, args.runs, args.seed,
                                                                    {pcfg.surface_method: pcfg}, chair, camera):
                row = frame_row(name, v, k, key[0], method, judged, free, diag, pcfg)
                frames.append(row)
                fp_reasons.update(f"{name} {v}: {f['reason']}" for f in diag["false_positives"])
                fn_reasons.update(f"{name} {v}: {m['reason']}" for m in diag["missed_seats"])
                print(f"[perception-scenes] {name:32s} view {v:>6s} run {k:2d} seats {row['seats']} TP {row['tp']} "
                      f"FP {row['fp']} FN {row['fn']} dup {row['duplicates']} {row['perceive_ms']:.0f} ms",
                      file=sys.stderr, flush=True)
    return frames, fp_reasons, fn_reasons


def run(args) -> int:
    pcfg = load_perception_config(args.config)
    chair = load_stage(WheelchairConfig, "wheelchair")
    camera = load_stage(CameraConfig, "camera")
    out_dir = optional_folder(args.out)

    t0 = time.perf_counter()
    frames, fp_reasons, fn_reasons = _judge_scenes(args, pcfg, chair, camera)
    rows = []
    for key in dict.fromkeys((f["scene"], f["view"]) for f in frames):
        fs = [f for f in frames if (f["scene"], f["view"]) == key]
        rows.append({"scene": key[0], "view": key[1], "runs": len(fs), **{c: sum(f[c] for f in fs) for c in _SUMMED}})
    tot = {c: sum(r[c] for r in rows) for c in _SUMMED}
    doc = {"experiment": "perception-scenes", "runs": args.runs, "seed": args.seed,
           "config": args.config or "config/perception.yaml", "frames_total": len(frames),
           "rows": rows, "total": {**tot, **precision_recall(tot["tp"], tot["fp"], tot["fn"])},
           "perceive_ms_median": stats([f["perceive_ms"] for f in frames], "median", count=False)["median"],
           "fp_reasons": dict(fp_reasons.most_common()), "fn_reasons": dict(fn_reasons.most_common()),
           "wall_s": time.perf_counter() - t0, "frames": frames}
    if out_dir is not None:
        with writing_into(out_dir):
            write_csv(frames, out_dir / "frames.csv")
        print(f"[perception-scenes] wrote {out_dir / 'frames.csv'}", file=sys.stderr)
    report(doc, args.json, _print)
    return 0


def _print(doc: dict, f) -> None:
    cols = _SUMMED
    heads = ("seats", "TP", "FP", "FN", "TN", "dup", "unobs seats", "unobs dets")
    print(f"Perception on every shipped scene and viewpoint: {doc['runs']} noisy frame(s) each, "
          f"{doc['frames_total']} frames, settings {doc['config']}", file=f)
    print(f"{'scene':32s} {'view':>6s} " + " ".join(f"{h:>11s}" for h in heads), file=f)
    for r in doc["rows"]:
        print(f"{r['scene']:32s} {r['view']:>6s} " + " ".join(f"{r[c]:>11d}" for c in cols), file=f)
    t = doc["total"]
    print(f"{'total':32s} {'':>6s} " + " ".join(f"{t[c]:>11d}" for c in cols), file=f)

    def fmt(x):
        return "-" if x is None else f"{x:.3f}"
    print(f"precision {fmt(t['precision'])}, recall {fmt(t['recall'])} (unobserved seats and detections apart); "
          f"perceive median {doc['perceive_ms_median']:.0f} ms", file=f)
    for title, reasons in (("false positives", doc["fp_reasons"]), ("false negatives", doc["fn_reasons"])):
        if reasons:
            print_counts(f"{title} by scene, view and reason:", reasons, f)
