"""Perceived frames of scene views as the perception experiments judge and record them
(`experiment paper-table2`, `experiment perception-scenes`): every noisy frame of a viewpoint,
perceived with each setting, and one row of counts per frame and setting."""

from __future__ import annotations

import math

from assist.evaluation.perceive_scene import judged_frame, noisy_frames
from assist.evaluation.scoring import floor_agreement


def judged_frames(scene, name: str, truth, runs: int, seed: int, configs: dict, chair, camera):
    """(run, seed key, setting name, judged, only-free judged, diagnosis) of every run of the view
    `name` and every perception setting of `configs` ({name: PerceptionConfig}); run k is the frame
    of `dockassist perceive --scene NAME --view V --seed seed+k`."""
    pose = scene.viewpoint(name).pose  # ConfigError naming the scene file when the view is missing
    for k, key, view, frame in noisy_frames(scene, name, pose, truth, runs, seed, chair, camera):
        for m, cfg in configs.items():
            yield (k, key, m, *judged_frame(frame, view, cfg, chair, key))


def frame_row(scene, view, run, seed, method, judged, free, diag, pcfg) -> dict:
    """The counts of one perceived frame (a CSV row), with its reasons and every detected location."""
    s, res, f = judged.score, judged.result, free.score
    out_of_view = sum(1 for m in diag["missed_seats"] if m["edge_in_view"] < pcfg.min_edge_support)
    floor = floor_agreement(res.candidates, s.labels)
    return {"scene": scene, "view": view, "run": run, "seed": seed, "method": method,
            "seats": s.seats, "safe": s.safe_locations, "tp": s.tp, "tn": s.tn, "fp": s.fp, "fn": s.fn,
            "duplicates": s.duplicates, "unobserved_seats": s.unobserved_seats,
            "unobserved_detections": s.unobserved_detections, "detections": len(res.candidates),
            "structures": len(res.structures), "shapes": ";".join(st.shape for st in res.structures),
            "perceive_ms": round(1000.0 * judged.perceive_s, 2),
            "fp_reasons": ";".join(f["reason"] for f in diag["false_positives"]),
            "fn_reasons": ";".join(m["reason"] for m in diag["missed_seats"]),
            "fn_edge_out_of_view": out_of_view,
            "free_tp": f.tp, "free_tn": f.tn, "free_fp": f.fp, "free_fn": f.fn,
            **{f"floor_{k}": v for k, v in floor.items()},
            "refusals": ";".join(res.refusal_codes),
            "locations": locations_text(res.candidates, s.labels)}


def locations_text(candidates, labels) -> str:
    """Every detected location as "x_m y_m yaw_deg verdict" (millimetres, tenths of a degree), ";"-separated."""
    return ";".join(f"{c.location.x_m:.3f} {c.location.y_m:.3f} {math.degrees(c.location.yaw_rad):.1f} {l.verdict}"
                    for c, l in zip(candidates, labels))
