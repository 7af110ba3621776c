"""The figure of `dockassist perceive --scene --png`: what perception found, judged against the truth.

Left, from above: the scene's furniture and ground truth (free and blocked box-centre stretches,
seat boxes), the noisy cloud, the perceived tops with their edges (solid where confirmed), every
detected box coloured by its verdict, and a cross on every seat that was missed. Right: the depth
image with the seat boxes (white) and the detected boxes (verdict colours) projected into it.
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch, Polygon

from assist.evaluation.scene_diagnosis import detection_box
from common.geometry import oriented_box_corners
from sim.camera import TINY_PIXEL_OFFSET_U, TINY_PIXEL_OFFSET_V
from sim.draw_scene import (draw_depth, draw_frustum, draw_furniture, draw_truth, draw_wheelchair, legend_handles, topdown_axes,
                            project_box_edges, scene_limits, seat_box_corners, wheelchair_outline)

VERDICT_COLOURS = {"tp": "#00a651", "fp": "#e41a1c", "duplicate": "#984ea3", "unobserved": "#ff7f00"}
MISSED_COLOUR = "#000000"
PERCEIVED_COLOUR = "#1f4e9c"
FLOOR_BLOCKED_COLOUR = "#7f7f7f"
_MAX_POINTS = 40000
_PIXEL_OFFSET = (TINY_PIXEL_OFFSET_U, TINY_PIXEL_OFFSET_V)


def _edge_polyline(st, e) -> list[np.ndarray]:
    """(whole edge, [confirmed stretches]) as (N,2) polylines in the result frame."""
    def along(a, b):
        t = np.linspace(a, b, max(2, int(math.ceil(abs(b - a) / 0.02)) + 1))
        if e.kind == "circle":
            c, r = np.array(st.center_xy), st.radius_m
            return np.column_stack([c[0] + r * np.cos(t / r), c[1] + r * np.sin(t / r)])
        p0, p1 = np.array(e.start_xy), np.array(e.end_xy)
        u = (p1 - p0) / max(e.length_m, 1e-9)
        return p0 + t[:, None] * u
    return [along(0.0, e.length_m)] + [along(a, b) for a, b in e.observed_intervals]


def draw_perceived(ax, result) -> None:
    """Perceived tops (hull), their edges (dashed; solid where confirmed) and corners."""
    for st in result.structures:
        hull = np.array(st.hull_xy)
        if len(hull) >= 3:
            ax.add_patch(Polygon(hull, closed=True, facecolor="none", edgecolor=PERCEIVED_COLOUR, lw=0.8, ls=":",
                                 zorder=7))
        for e in st.edges:
            whole, *seen = _edge_polyline(st, e)
            ax.plot(whole[:, 0], whole[:, 1], "--", color=PERCEIVED_COLOUR, lw=0.9, zorder=7)
            for xy in seen:
                ax.plot(xy[:, 0], xy[:, 1], "-", color=PERCEIVED_COLOUR, lw=2.0, zorder=7)
        if st.corners:
            c = np.array(st.corners)
            ax.plot(c[:, 0], c[:, 1], "s", color=PERCEIVED_COLOUR, ms=4, zorder=7)


def floor_space(location, truth) -> np.ndarray:
    """(4,2) footprint of the ADA clear floor space in front of a location (the oracle's size)."""
    cfg = truth.config
    out = location.advanced(-cfg.clear_floor_depth_m / 2)
    return oriented_box_corners(out.xy, location.yaw_rad, cfg.clear_floor_depth_m, cfg.clear_floor_width_m)


def draw_detections(ax, judged, truth) -> None:
    cands = judged.result.candidates
    for lab in judged.score.labels:
        c = cands[lab.index]
        colour = VERDICT_COLOURS[lab.verdict]
        blocked = c.floor_clear is False   # reported, but the chair cannot stand in front of it
        ax.add_patch(Polygon(detection_box(c.location, truth), closed=True, facecolor="none", edgecolor=colour,
                             lw=1.6, ls="--" if blocked else "-", zorder=10))
        if blocked:
            ax.add_patch(Polygon(floor_space(c.location, truth), closed=True, facecolor=FLOOR_BLOCKED_COLOUR,
                                 alpha=0.15, edgecolor=FLOOR_BLOCKED_COLOUR, lw=0.8, hatch="//", zorder=9))
        h = c.location.heading
        ax.annotate("", xy=c.location.xy + 0.25 * h, xytext=c.location.xy - 0.15 * h,
                    arrowprops=dict(arrowstyle="-|>", color=colour, lw=1.4), zorder=11)
        ax.plot([c.location.x_m], [c.location.y_m], "o", ms=5, color=colour, mec="black" if c.method == "object"
                else colour, zorder=11)
        ax.text(c.location.x_m - 0.28 * h[0], c.location.y_m - 0.28 * h[1], str(lab.index), color=colour,
                fontsize=7, ha="center", va="center", zorder=11)
    for s in truth.seats:
        if s.observed_fraction != 0.0 and s.id not in judged.matches:
            ax.plot([s.location.x_m], [s.location.y_m], "x", ms=11, mew=2.2, color=MISSED_COLOUR, zorder=12)


def scored_figure(view, judged, frame, chair, title: str):
    """The two-panel figure for `view` (assist.evaluation.perceive_scene.SceneView), `judged` the scored
    perception of the noisy `frame`."""
    scene, truth, camera, base = view.scene, view.truth, view.camera, view.pose
    fig = Figure(figsize=(14.0, 6.2), layout="constrained")
    ax, axd = fig.subplots(1, 2, width_ratios=[1.0, 1.05])
    draw_furniture(ax, scene)
    draw_truth(ax, truth, annotate=False)
    draw_wheelchair(ax, chair, base)
    draw_frustum(ax, frame.T_world_camera, camera)
    P = frame.world_points()
    if len(P):
        P = P[:: max(1, len(P) // _MAX_POINTS)]
        ax.scatter(P[:, 0], P[:, 1], s=0.2, c="#555555", alpha=0.25, linewidths=0, zorder=1.5)
    draw_perceived(ax, judged.result)
    draw_detections(ax, judged, truth)
    topdown_axes(ax, scene_limits(scene, [wheelchair_outline(chair, base)]))
    s = judged.score
    ax.set_title(f"{title}\n{s.safe_locations} safe location(s) seen: TP {s.tp}, TN {s.tn}, FP {s.fp}, FN {s.fn}, "
                 f"duplicates {s.duplicates}, unobserved {s.unobserved_detections}", fontsize=9)

    im = draw_depth(axd, frame.depth_m, camera.max_range_m)
    H, W = frame.depth_m.shape
    cfg = truth.config
    for seat in truth.seats:
        for seg in project_box_edges(seat_box_corners(seat, cfg), frame.T_world_camera, frame.intrinsics,
                                     _PIXEL_OFFSET):
            axd.plot(seg[:, 0], seg[:, 1], color="white", lw=0.8, alpha=0.9)
    cands = judged.result.candidates
    for lab in s.labels:
        for seg in project_box_edges(seat_box_corners(cands[lab.index], cfg), frame.T_world_camera, frame.intrinsics,
                                     _PIXEL_OFFSET):
            axd.plot(seg[:, 0], seg[:, 1], color=VERDICT_COLOURS[lab.verdict], lw=1.1)
    axd.set_xlim(-0.5, W - 0.5)
    axd.set_ylim(H - 0.5, -0.5)
    axd.set_title(f"depth image {W} x {H} (as perceived); white: seat boxes, colour: detections", fontsize=9)
    fig.colorbar(im, ax=axd, shrink=0.85, pad=0.02).set_label("depth along the optical axis (m)")
    handles = legend_handles(scene) + [Line2D([], [], color=PERCEIVED_COLOUR, lw=2.0, label="perceived edge (dashed: unconfirmed)")]
    handles += [Patch(facecolor="none", edgecolor=c, lw=1.6, label=f"detection: {v}") for v, c in VERDICT_COLOURS.items()]
    handles.append(Patch(facecolor=FLOOR_BLOCKED_COLOUR, alpha=0.3, edgecolor=FLOOR_BLOCKED_COLOUR, hatch="//",
                         label="floor space blocked (dashed box)"))
    handles.append(Line2D([], [], color=MISSED_COLOUR, marker="x", lw=0, ms=8, mew=2, label="missed seat"))
    fig.legend(handles=handles, loc="outside lower center", ncol=min(8, len(handles)), fontsize=7, frameon=False)
    return fig
