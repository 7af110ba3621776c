"""Pictures of one docking episode: a top-down figure with the speed profile and the state
machine's phases (PNG); the animated top-down GIF of the chair driving is assist/draw/episode_gif.py.

Everything is drawn in the world frame. Planned paths live in the chair's odometry frame; each is
moved into the world with the odometry-to-world transform recorded when it was planned
(`Track.planned_at`). The odometry track is drawn as the chair believed it (odometry starts at
the true start pose, so the gap to the true track is the accumulated drift).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import FancyArrow, Patch, Polygon

from assist.draw.episode_track import (footprint_indices, odom_poses, phase_runs, planned_world, signed_speeds,
                                       split_by_gear, start_pose, true_poses)
from assist.outputs import output_file, save_figure
from common.geometry import Pose2D, oriented_box_corners, transform_points_2d
from common.robot import WheelchairConfig
from sim.draw_scene import (CHAIR_COLOUR, DOCK_COLOUR, SEAT_COLOUR, draw_furniture, scene_limits, topdown_axes,
                             wheelchair_outline)
from sim.scene import Scene

TRUE_COLOUR = "#1f4e79"
REVERSE_COLOUR = "#e67e22"
ODOM_COLOUR = "#8e44ad"
PLAN_COLOUR = "#16a085"
CHOSEN_COLOUR = "#c0392b"
CANDIDATE_COLOURS = {"free": "#2980b9", "unobserved": "#95a5a6"}
CONTACT_COLOUR = "#e31a1c"
ADDED_COLOUR = "#6c3483"
PHASE_COLOURS = {"drive": "#d6eaf8", "brake": "#fadbd8", "retreat": "#fdebd0", "end": "#eaeded"}
OTHER_PHASE_COLOUR = "#e8daef"


# ----------------------------------------------------------------------------- top-down layers
def _seat_box(location: Pose2D, width_m: float, depth_m: float) -> np.ndarray:
    return oriented_box_corners(location.advanced(depth_m / 2).xy, location.yaw_rad, depth_m, width_m)


def draw_oracle_seats(ax, truth) -> None:
    """Every true seat, faint: its box outline and its dock pose."""
    if truth is None:
        return
    cfg = truth.config
    for seat in truth.seats:
        ax.add_patch(Polygon(_seat_box(seat.location, cfg.box_width_m, cfg.box_depth_m), closed=True,
                             facecolor=SEAT_COLOUR, alpha=0.08, edgecolor=SEAT_COLOUR, lw=0.8, ls="--", zorder=5))
        d = seat.dock
        ax.plot([d.x_m], [d.y_m], marker="+", ms=6, color=SEAT_COLOUR, alpha=0.6, zorder=5)
        # The seat's name (without the structure id) along the left side of its box, where neither
        # the chosen ring nor a docked chair covers it.
        p = seat.location.compose(Pose2D(0.0, cfg.box_width_m / 2 + 0.05, 0.0))
        ax.text(p.x_m, p.y_m, seat.id.split(".", 1)[-1], fontsize=6, color=SEAT_COLOUR, ha="center", va="center",
                rotation=(math.degrees(seat.location.yaw_rad) + 90.0) % 180.0 - 90.0, zorder=5)


def draw_candidates(ax, result, truth=None) -> None:
    """The locations the first perception offered (arrows along the approach heading), the chosen one
    ringed, with its box, and the true dock pose of the seat it refers to."""
    for c in result.candidates_world:
        loc, col = c.location, CANDIDATE_COLOURS.get(c.status, "#7f8c8d")
        ax.add_patch(FancyArrow(loc.x_m, loc.y_m, 0.22 * math.cos(loc.yaw_rad), 0.22 * math.sin(loc.yaw_rad),
                                width=0.018, head_width=0.07, head_length=0.07, length_includes_head=True,
                                color=col, zorder=9))
        ax.plot([loc.x_m], [loc.y_m], "o", ms=4, color=col, zorder=9)
    ch = result.chosen_location_world
    if ch is not None:
        if truth is not None:
            cfg = truth.config
            ax.add_patch(Polygon(_seat_box(ch, cfg.box_width_m, cfg.box_depth_m), closed=True, facecolor="none",
                                 edgecolor=CHOSEN_COLOUR, lw=1.6, zorder=8))
        ax.plot([ch.x_m], [ch.y_m], "o", ms=11, mfc="none", mec=CHOSEN_COLOUR, mew=2.0, zorder=10)
    if truth is not None and result.seat is not None:
        d = truth.seat(result.seat).dock
        ax.add_patch(FancyArrow(d.x_m, d.y_m, 0.35 * math.cos(d.yaw_rad), 0.35 * math.sin(d.yaw_rad), width=0.02,
                                head_width=0.08, head_length=0.08, length_includes_head=True, color=DOCK_COLOUR,
                                alpha=0.8, zorder=8))


def draw_added_solids(ax, solids) -> None:
    for s in solids:
        ax.add_patch(Polygon(s.footprint(), closed=True, facecolor=ADDED_COLOUR, alpha=0.35, hatch="//",
                             edgecolor=ADDED_COLOUR, lw=1.0, zorder=4))


def draw_plans(ax, result) -> None:
    """Every plan in the world: superseded ones thin and faint, the last one solid."""
    plans = planned_world(result)
    for i, (_, W) in enumerate(plans):
        last = i == len(plans) - 1
        ax.plot(W[:, 0], W[:, 1], color=PLAN_COLOUR, lw=1.6 if last else 0.9, ls="--",
                alpha=0.95 if last else 0.45, zorder=10)


def draw_chair(ax, chair: WheelchairConfig, pose, colour: str, alpha: float, lw: float, zorder: int = 11,
               arrow: bool = False):
    base = Pose2D(*pose)
    ax.add_patch(Polygon(wheelchair_outline(chair, base), closed=True, facecolor=colour, alpha=alpha,
                         edgecolor=colour, lw=lw, zorder=zorder))
    if arrow:
        ax.add_patch(FancyArrow(base.x_m, base.y_m, 0.4 * math.cos(base.yaw_rad), 0.4 * math.sin(base.yaw_rad),
                                width=0.02, head_width=0.08, head_length=0.08, length_includes_head=True,
                                color=colour, zorder=zorder + 1))


def draw_tracks(ax, result, chair: WheelchairConfig) -> None:
    """Driven path (forward dark, reverse orange), odometry, outlines every half metre, contacts."""
    P, O = true_poses(result), odom_poses(result)
    if len(P) == 0:
        return
    for i in footprint_indices(P)[1:]:
        ax.add_patch(Polygon(wheelchair_outline(chair, Pose2D(*P[i])), closed=True, facecolor="none",
                             edgecolor=CHAIR_COLOUR, alpha=0.35, lw=0.6, zorder=10))
    if len(O):
        ax.plot(O[:, 0], O[:, 1], color=ODOM_COLOUR, lw=1.0, ls=":", zorder=12)
    for forward, seg in split_by_gear(P):
        ax.plot(seg[:, 0], seg[:, 1], color=TRUE_COLOUR if forward else REVERSE_COLOUR, lw=1.8,
                solid_capstyle="round", zorder=12)
    draw_chair(ax, chair, P[-1], CHAIR_COLOUR, 0.30, 1.5, zorder=13, arrow=True)
    for c in result.collisions:
        ax.plot([c.position_m[0]], [c.position_m[1]], "X", ms=9, color=CONTACT_COLOUR, mec="white", zorder=15)


def topdown_limits(result, scene: Scene, truth, chair: WheelchairConfig, extra_solids=()) -> tuple:
    pts = [P[:, :2] for P in (true_poses(result), odom_poses(result)) if len(P)]
    pts += [W[:, :2] for _, W in planned_world(result)]
    pts += [wheelchair_outline(chair, Pose2D(*p)) for p in (start_pose(result),) if p is not None]
    pts += [c.location.xy[None] for c in result.candidates_world]
    if truth is not None:
        pts += [np.array([s.staging.xy]) for s in truth.seats]
    pts += [s.footprint() for s in extra_solids]
    return scene_limits(scene, pts, margin_m=0.45)


def draw_topdown(ax, result, scene: Scene, truth, chair: WheelchairConfig, extra_solids=(), tracks: bool = True):
    """The whole top-down view; `tracks=False` leaves out what moves (the GIF draws it per frame)."""
    draw_furniture(ax, scene)
    draw_added_solids(ax, extra_solids)
    draw_oracle_seats(ax, truth)
    draw_candidates(ax, result, truth)
    draw_plans(ax, result)
    s0 = start_pose(result)
    if s0 is not None:
        draw_chair(ax, chair, s0, "#7f8c8d", 0.12, 0.9, zorder=9)
        ax.annotate("start", s0[:2], xytext=(0, -12), textcoords="offset points", ha="center", fontsize=7,
                    color="#555555", zorder=9)
    if tracks:
        draw_tracks(ax, result, chair)
    topdown_axes(ax, topdown_limits(result, scene, truth, chair, extra_solids))


def legend_handles(result, truth, with_tracks: bool = True, added: bool = False) -> list:
    h = []
    if added:
        h.append(Patch(facecolor=ADDED_COLOUR, alpha=0.35, hatch="//", edgecolor=ADDED_COLOUR, label="added obstacle"))
    if truth is not None:
        h.append(Patch(facecolor=SEAT_COLOUR, alpha=0.15, edgecolor=SEAT_COLOUR, ls="--", label="true seats (+: dock)"))
    if result.candidates_world:
        h.append(Line2D([], [], color=CANDIDATE_COLOURS["free"], marker="o", ms=4, lw=1.5, label="perceived locations"))
        if any(c.status != "free" for c in result.candidates_world):
            h.append(Line2D([], [], color=CANDIDATE_COLOURS["unobserved"], marker="o", ms=4, lw=1.5,
                            label="perceived, knee space unseen"))
    if result.chosen_location_world is not None:
        h.append(Line2D([], [], color=CHOSEN_COLOUR, marker="o", ms=8, mfc="none", lw=0, mew=2, label="chosen"))
    if result.seat is not None and truth is not None:
        h.append(Line2D([], [], color=DOCK_COLOUR, marker=">", lw=1.5, label="its true dock pose"))
    if result.track is not None and result.track.planned:
        h.append(Line2D([], [], color=PLAN_COLOUR, ls="--", lw=1.5, label="planned (last solid)"))
    if with_tracks:
        h += [Line2D([], [], color=TRUE_COLOUR, lw=1.8, label="driven (true)"),
              Line2D([], [], color=REVERSE_COLOUR, lw=1.8, label="driven in reverse"),
              Line2D([], [], color=ODOM_COLOUR, lw=1.0, ls=":", label="odometry"),
              Patch(facecolor="none", edgecolor=CHAIR_COLOUR, alpha=0.6, label="chair every 0.5 m / final")]
        if result.collisions:
            h.append(Line2D([], [], color=CONTACT_COLOUR, marker="X", lw=0, ms=8, label="contact"))
    return h


# ----------------------------------------------------------------------------- titles
def _fmt(v, scale=1.0, unit="", digits=1) -> str:
    return "n/a" if v is None else f"{v * scale:+.{digits}f}{unit}"


def summary_title(result, scene: Scene, subtitle: str | None = None) -> str:
    where = f"seat {result.seat}" if result.seat else (f"location {result.chosen}" if result.chosen else "no location")
    head = f"{scene.name}: {result.outcome.replace('_', ' ')} ({where})" + (f" — {subtitle}" if subtitle else "")
    errs = (f"final error: lateral {_fmt(result.lateral_error_m, 100, ' cm')}, "
            f"longitudinal {_fmt(result.longitudinal_error_m, 100, ' cm')}, heading {_fmt(result.heading_error_deg, 1, '°')}")
    clear = "n/a" if result.min_clearance_m is None else f"{result.min_clearance_m * 100:.0f} cm"
    rest = (f"{len(result.collisions)} contact(s), min clearance {clear}; driven {result.path_length_m:.2f} m, "
            f"{result.reverse_m:.2f} m of it in reverse, {result.cusps} gear change(s); {result.duration_s:.1f} s simulated, "
            f"{result.replans} replan(s), {result.tries} tr{'y' if result.tries == 1 else 'ies'}")
    if result.outcome != "docked":
        rest += f"\n{result.reason}"
    return f"{head}\n{errs}\n{rest}"


# ----------------------------------------------------------------------------- the PNG
def _draw_speed(ax, result) -> None:
    t = result.track
    t_end = max(result.duration_s, 0.1)
    for phase, t0, t1 in phase_runs(result):
        if phase == "end":
            continue
        ax.axvspan(t0, t1, color=PHASE_COLOURS.get(phase, OTHER_PHASE_COLOUR), lw=0, zorder=0)
    if t is not None and t.t_s:
        ts = np.asarray(t.t_s)
        cmd = np.asarray(t.cmd, float).reshape(-1, 2)
        ax.plot(ts, cmd[:, 0], color=TRUE_COLOUR, lw=1.3, label="v commanded", zorder=3)
        ax.plot(ts, signed_speeds(result), color="#5dade2", lw=1.0, ls="--", label="v driven (true)", zorder=3)
        ax2 = ax.twinx()
        ax2.plot(ts, np.degrees(cmd[:, 1]), color=REVERSE_COLOUR, lw=1.0, alpha=0.8, zorder=2)
        ax2.set_ylabel("turn rate commanded (deg/s)", color=REVERSE_COLOUR, fontsize=8)
        ax2.tick_params(axis="y", labelsize=7, colors=REVERSE_COLOUR)
        lim = max(5.0, float(np.abs(np.degrees(cmd[:, 1])).max()) * 1.15)
        ax2.set_ylim(-lim, lim)
    ax.axhline(0.0, color="#888888", lw=0.5, zorder=1)
    # State-machine events after the start (everything up to the first drive happens at t = 0).
    for t_s, state, _ in result.log:
        if t_s > 0.0:
            right = t_s > 0.9 * t_end  # near the end the label goes left of its line
            ax.axvline(t_s, color="#555555", lw=0.6, ls=":", zorder=2)
            ax.annotate(state, (t_s, 1.0), xycoords=("data", "axes fraction"), xytext=(-2 if right else 2, -3),
                        textcoords="offset points", fontsize=6.5, va="top", ha="right" if right else "left",
                        rotation=90, color="#333333")
    ax.set_xlim(0.0, t_end)
    ax.set_xlabel("simulated time (s)")
    ax.set_ylabel("forward speed (m/s)", fontsize=8)
    ax.tick_params(labelsize=7)
    ax.set_title("commands and driver phase (bands); state-machine events (dotted)", fontsize=9)
    phases = sorted({p for p, _, _ in phase_runs(result)} - {"end"})
    h = ax.get_legend_handles_labels()[0] + [Line2D([], [], color=REVERSE_COLOUR, lw=1.0, label="turn rate")]
    h += [Patch(facecolor=PHASE_COLOURS.get(p, OTHER_PHASE_COLOUR), label=p) for p in phases]
    ax.legend(handles=h, fontsize=6.5, loc="lower right", ncol=2, framealpha=0.85)


def _draw_errors(ax, result, truth) -> None:
    """Position and heading of the true track relative to the chosen seat's exact dock pose."""
    P = true_poses(result)
    ax.set_xlabel("simulated time (s)")
    ax.tick_params(labelsize=7)
    ax.set_xlim(0.0, max(result.duration_s, 0.1))
    ax.set_title("error to the seat's true dock pose", fontsize=9)
    if truth is None or result.seat is None or len(P) == 0:
        why = ("no location was chosen" if result.chosen_location_world is None else
               "the chosen location lies near no true seat (0.3 m, 20 deg)") if truth is not None else "no ground truth"
        ax.text(0.5, 0.5, why, transform=ax.transAxes, ha="center", va="center", fontsize=8)
        ax.set_yticks([])
        return
    dock = truth.seat(result.seat).dock
    ts = np.asarray(result.track.t_s)
    rel = transform_points_2d(P[:, :2] - dock.xy, 0.0, 0.0, -dock.yaw_rad)
    head = np.degrees(np.angle(np.exp(1j * (P[:, 2] - dock.yaw_rad))))
    head[1:][np.abs(np.diff(head)) > 180.0] = np.nan  # break the line where it wraps past +-180 deg
    ax.plot(ts, np.hypot(rel[:, 0], rel[:, 1]), color="#7f8c8d", lw=1.0, label="distance (m)")
    ax.plot(ts, rel[:, 1], color=TRUE_COLOUR, lw=1.3, label="lateral (m)")
    ax.axhline(0.0, color="#888888", lw=0.5)
    ax.set_ylabel("position error (m)", fontsize=8)
    ax2 = ax.twinx()
    ax2.plot(ts, head, color=REVERSE_COLOUR, lw=1.0, label="heading (deg)")
    ax2.set_ylabel("heading (deg)", color=REVERSE_COLOUR, fontsize=8)
    ax2.tick_params(axis="y", labelsize=7, colors=REVERSE_COLOUR)
    h = ax.get_legend_handles_labels()[0] + ax2.get_legend_handles_labels()[0]
    ax.legend(handles=h, fontsize=6.5, loc="upper right", framealpha=0.85)


def episode_figure(result, scene: Scene, truth, chair: WheelchairConfig, extra_solids=(), subtitle=None) -> Figure:
    fig = Figure(figsize=(13.0, 7.0), layout="constrained")
    gs = fig.add_gridspec(2, 2, width_ratios=[1.45, 1.0])
    ax = fig.add_subplot(gs[:, 0])
    draw_topdown(ax, result, scene, truth, chair, extra_solids)
    # Below the x label (borderaxespad is in font sizes), clear of the drawing.
    ax.legend(handles=legend_handles(result, truth, added=bool(extra_solids)), fontsize=7, loc="upper center", bbox_to_anchor=(0.5, 0.0),
              borderaxespad=4.0, ncol=4, frameon=False)
    _draw_speed(fig.add_subplot(gs[0, 1]), result)
    _draw_errors(fig.add_subplot(gs[1, 1]), result, truth)
    fig.suptitle(summary_title(result, scene, subtitle), fontsize=9.5)
    return fig


def draw_episode(result, scene: Scene, truth, chair: WheelchairConfig, path_png, *, extra_solids=(),
                 subtitle: str | None = None, dpi: int = 150) -> Path:
    """Write the episode figure to `path_png`: top-down view, speed and phases, error to the dock.
    `truth` (sim.oracle.GroundTruth) may be None; `extra_solids`: solids added to the world while it ran."""
    out = output_file(path_png, ".png", "episode figure")
    return save_figure(episode_figure(result, scene, truth, chair, tuple(extra_solids), subtitle), out,
                       "episode figure", dpi)
