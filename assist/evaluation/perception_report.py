"""The text report of one perception result (`dockassist perceive`), and of its score against the
ground truth on a scene view (`perceive --scene`)."""

from __future__ import annotations

import numpy as np


def print_result(result) -> None:
    """The frame, the structures, every location with its dock pose, the refusals and the timings."""
    f = result.frame
    print(f"frame: {f.description}")
    if f.camera_height_m is not None:
        print(f"camera: {f.camera_height_m:.3f} m above the floor, pitched {f.camera_pitch_deg:.1f} deg down")
    for s in result.structures:
        where = (f"centre ({s.center_xy[0]:.3f}, {s.center_xy[1]:.3f}) radius {s.radius_m:.3f} m"
                 if s.shape == "circular" else
                 "corners " + " ".join(f"({x:.3f}, {y:.3f})" for x, y in s.corners))
        print(f"structure {s.id}: {s.shape}, top at {s.height_m:.3f} m, {s.n_points} points, {where}")
    for i, c in enumerate(result.candidates):
        loc, dock = c.location, c.dock_pose
        floor = {True: "clear", False: "blocked", None: "unseen"}[c.floor_clear]
        print(f"location {i}: structure {c.structure_id} edge {c.edge_index} at ({loc.x_m:.3f}, {loc.y_m:.3f}) "
              f"heading {np.degrees(loc.yaw_rad):.1f} deg, {c.method}, {c.status}, confidence {c.confidence:.2f}, "
              f"floor space {floor}; dock pose ({dock.x_m:.3f}, {dock.y_m:.3f}, {np.degrees(dock.yaw_rad):.1f} deg)")
    for r in result.refusals:
        print(f"refusal [{r.code}]: {r.message}")
    print("time (ms): " + ", ".join(f"{k} {v:.1f}" for k, v in result.timings_ms.items()))


def print_score(judged, diag: dict) -> None:
    """The counts of `judged` (assist.evaluation.perceive_scene.Judged), each location's verdict and
    why each observed seat was missed (`diag`: assist.evaluation.scene_diagnosis.diagnosis)."""
    s = judged.score
    p = "-" if s.precision is None else f"{s.precision:.3f}"
    r = "-" if s.recall is None else f"{s.recall:.3f}"
    print(f"score: {s.safe_locations} safe location(s) seen of {s.seats} seat(s); TP {s.tp}, TN {s.tn}, FP {s.fp}, "
          f"FN {s.fn}, duplicates {s.duplicates}, unobserved detections {s.unobserved_detections}; "
          f"precision {p}, recall {r}")
    for l in s.labels:
        print(f"  location {l.index}: {l.verdict} ({l.reason})" + (f" on {l.where}" if l.where else ""))
    for m in diag["missed_seats"]:
        print(f"  missed seat {m['seat']}: {m['reason']} (box {100 * m['observed_fraction']:.0f}% seen, "
              f"edge {100 * m['edge_in_view']:.0f}% in view)")
