"""Figure of a docking plan: the path over the obstacle map with the footprint along it, and the
speed, acceleration, jerk and turn-rate profiles with their limits."""

from __future__ import annotations

import math

import numpy as np

from common.robot import WheelchairConfig
from planning.config import TimingConfig
from planning.footprint import part_rect, parts_in_band, union_cover
from planning.occupancy import OccupancyGrid
from planning.types import DockingPlan

_FWD, _REV, _APP = "#1f5fa8", "#c0392b", "#1e8449"


def _arrow(ax, p, color, label, marker):
    ax.plot([p.x_m], [p.y_m], marker=marker, color=color, ms=9, mec="black", mew=0.6, zorder=6, label=label, ls="none")
    ax.annotate("", xy=(p.x_m + 0.3 * math.cos(p.yaw_rad), p.y_m + 0.3 * math.sin(p.yaw_rad)), xytext=(p.x_m, p.y_m),
                arrowprops=dict(arrowstyle="-|>", color=color, lw=1.4), zorder=6)


def draw_plan(plan: DockingPlan, grid: OccupancyGrid, chair: WheelchairConfig, out_path, timing: TimingConfig,
              title: str = "", footprint_every_m: float = 0.3, dpi: int = 160) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection
    from matplotlib.patches import Patch, Polygon

    path, traj = plan.path, plan.trajectory
    fig = plt.figure(figsize=(15, 7.5), constrained_layout=True)
    gs = fig.add_gridspec(4, 2, width_ratios=[1.25, 1.0])
    ax = fig.add_subplot(gs[:, 0])

    # Obstacle layers: LOW dark, HIGH-only light.
    low, high = grid.occupied("low"), grid.occupied("high")
    img = np.ones(low.shape + (3,))
    img[high & ~low] = (0.93, 0.80, 0.58)
    img[low] = (0.30, 0.30, 0.33)
    x0, y0, x1, y1 = grid.bounds
    ax.imshow(img, origin="lower", extent=(x0, x1, y0, y1), interpolation="nearest", zorder=0)

    # Footprint every ~0.3 m: the LOW outline (whole chair) and the HIGH parts (backrest, torso).
    low_rects = union_cover([part_rect(p) for p in parts_in_band(chair, *grid.band("low"))])
    high_rects = [part_rect(p) for p in parts_in_band(chair, *grid.band("high"))]
    marks = np.arange(0.0, path.length_m + 1e-9, footprint_every_m)
    idx = np.unique(np.r_[np.searchsorted(path.s_m, marks).clip(0, len(path.s_m) - 1), len(path.s_m) - 1])
    for k in idx:
        x, y, yaw = path.poses[k]
        col = _APP if k >= path.approach_index and path.approach_index < len(path.poses) - 1 else (
            _FWD if path.directions[k] > 0 else _REV)
        for r in low_rects:
            ax.add_patch(Polygon(r.corners_world(x, y, yaw), closed=True, fill=False, ec=col, lw=0.6, alpha=0.55, zorder=3))
        for r in high_rects:
            ax.add_patch(Polygon(r.corners_world(x, y, yaw), closed=True, fc=col, ec="none", alpha=0.12, zorder=3))

    # The path, coloured by gear; the final approach in green.
    P = path.poses[:, :2]
    segs = np.stack([P[:-1], P[1:]], 1)
    cols = [(_APP if k >= path.approach_index else (_FWD if d > 0 else _REV)) for k, d in enumerate(path.directions[:-1])]
    ax.add_collection(LineCollection(segs, colors=cols, lw=2.2, zorder=5))
    if path.cusps:
        c = path.poses[list(path.cusp_indices)]
        ax.plot(c[:, 0], c[:, 1], "X", color="black", ms=9, zorder=7, label=f"cusp ({path.cusps})", ls="none")
    _arrow(ax, plan.start, "#f1c40f", "start", "o")
    _arrow(ax, plan.staging, "#8e44ad", "staging", "s")
    _arrow(ax, plan.dock, _APP, "dock", "*")
    ahead = plan.dock.advanced(1.0)       # show what the chair docks under
    xy = np.vstack([P, [[plan.start.x_m, plan.start.y_m], [ahead.x_m, ahead.y_m]]])
    lo, hi = xy.min(0) - 0.9, xy.max(0) + 0.9
    ax.set_xlim(max(lo[0], x0), min(hi[0], x1))
    ax.set_ylim(max(lo[1], y0), min(hi[1], y1))
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    handles = ax.get_legend_handles_labels()[0] + [
        Patch(color=(0.30, 0.30, 0.33), label=f"obstacle below {grid.config.knee_height_m:.2f} m (LOW)"),
        Patch(color=(0.93, 0.80, 0.58), label=f"obstacle above {grid.config.knee_height_m:.2f} m only (HIGH)"),
        Patch(color=_FWD, label="forward"), Patch(color=_REV, label="reverse"), Patch(color=_APP, label="final approach")]
    ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.08), ncol=4, fontsize=8, frameon=False)
    ax.set_title(title or f"{plan.planner}: {path.length_m:.2f} m ({path.reverse_length_m:.2f} m reverse), "
                 f"{path.cusps} cusps, {traj.duration_s:.1f} s", fontsize=11)
    ax.grid(alpha=0.25, lw=0.5)

    # Profiles with the limits each piece used.
    t = traj.t_s
    rows = [("speed v [m/s]", traj.v_mps, lambda p: p.v_cap_mps),
            ("acceleration [m/s²]", traj.accel_mps2, lambda p: p.a_max_mps2),
            ("jerk [m/s³]", traj.jerk_mps3, lambda p: p.j_max_mps3),
            ("turn rate ω [rad/s]", traj.omega_radps, lambda p: timing.omega_max_radps)]
    axes = []
    for r, (label, y, lim) in enumerate(rows):
        a = fig.add_subplot(gs[r, 1], sharex=axes[0] if axes else None)
        a.plot(t, y, color="black", lw=1.2, drawstyle="steps-post" if r == 2 else "default")
        for pc in traj.pieces:
            tt = [pc.t0_s, pc.t0_s + pc.duration_s]
            colr = _APP if pc.kind == "approach" else (_FWD if pc.kind == "forward" else _REV)
            a.plot(tt, [lim(pc)] * 2, ls="--", color=colr, lw=1.0)
            a.plot(tt, [-lim(pc)] * 2, ls="--", color=colr, lw=1.0)
            a.axvline(pc.t0_s, color="grey", lw=0.6, ls=":")
        a.set_ylabel(label, fontsize=9)
        a.grid(alpha=0.25, lw=0.5)
        axes.append(a)
    axes[0].set_title("profiles (dashed: limits per piece; blue forward, red reverse, green approach)", fontsize=10)
    axes[-1].set_xlabel("time [s]")
    for a in axes[:-1]:
        plt.setp(a.get_xticklabels(), visible=False)
    fig.savefig(out_path, dpi=dpi)
    plt.close(fig)
