"""Animated top-down GIF of one episode: the chair's footprint moving along its trail, the plan it
follows, the phase, the state and the simulated time.

The static scene is drawn once; each frame restores that background and draws only what moves
(matplotlib blitting on the Agg canvas), and every frame shares one palette so that colours do not
flicker. A 20 s episode (150 frames) takes about a second or two.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch, Polygon
from PIL import Image

from assist.draw.episode import CHAIR_COLOUR, PLAN_COLOUR, TRUE_COLOUR, draw_topdown, legend_handles, topdown_limits
from assist.draw.episode_track import planned_world, start_pose, true_poses
from assist.outputs import output_file
from common.errors import InputError
from common.geometry import Pose2D
from common.robot import WheelchairConfig
from sim.draw_scene import wheelchair_outline
from sim.scene import Scene

HOLD_LAST_S = 2.0  # the final frame stays up so the outcome can be read


def frame_times(duration_s: float, fps: float, max_frames: int) -> np.ndarray:
    """Evenly spaced simulated times from 0 to the end: one per 1/fps, or `max_frames` when that is fewer
    (then the animation runs faster than real time). One frame is the end."""
    d = max(duration_s, 0.0)
    n = int(min(max_frames, math.floor(d * fps + 1e-9) + 1))
    # A single frame shows how the episode ended.
    return np.array([d]) if n <= 1 else np.linspace(0.0, d, n)


def _check(fps, max_frames) -> None:
    if isinstance(fps, bool) or not isinstance(fps, (int, float)) or not math.isfinite(fps) or not 0 < fps <= 50:
        raise InputError(f"episode animation: fps must be a number in (0, 50], got {fps!r}")
    if isinstance(max_frames, bool) or not isinstance(max_frames, (int, np.integer)) or max_frames < 1:
        raise InputError(f"episode animation: max_frames must be a whole number >= 1, got {max_frames!r}")


def _heading_triangle(base: Pose2D, chair: WheelchairConfig) -> np.ndarray:
    tip, back = chair.front_m - 0.05, chair.front_m - 0.25
    half = 0.4 * chair.half_width_m
    return np.array([base.compose(Pose2D(x, y, 0.0)).xy for x, y in ((tip, 0.0), (back, half), (back, -half))])


def _state_at(log, t: float, width: int = 44) -> str:
    """The last state the machine entered by `t`, with its note, cut to `width` characters."""
    text = ""
    for t_s, state, note in log:
        if t_s <= t + 1e-3:  # the log keeps milliseconds
            text = f"{state}: {note}" if note and note != state else state
    return text if len(text) <= width else text[:width - 1] + "…"


def write_gif(result, scene: Scene, chair: WheelchairConfig, out: Path, fps: float = 10, max_frames: int = 150, *,
              truth=None, extra_solids=(), subtitle: str | None = None, width_in: float = 7.2, dpi: int = 100) -> Path:
    """Write the animation to `out` (a .gif path whose folder exists) and return it."""
    _check(fps, max_frames)
    track = result.track
    P = true_poses(result)
    ts = np.asarray(track.t_s, float) if track is not None else np.zeros(0)
    s0 = start_pose(result)
    if s0 is None:
        raise InputError("episode animation: the episode recorded no pose to draw")

    # The figure takes the shape of the drawn area, so the picture has no wide empty margins.
    x0, x1, y0, y1 = topdown_limits(result, scene, truth, chair, extra_solids)
    height_in = min(max(width_in * (y1 - y0) / max(x1 - x0, 1e-6) * 0.92 + 0.7, 0.5 * width_in), 1.4 * width_in)
    fig = Figure(figsize=(width_in, height_in), dpi=dpi, layout="constrained")
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    draw_topdown(ax, result, scene, truth, chair, extra_solids, tracks=False)
    where = f"seat {result.seat}" if result.seat else (result.chosen or "no location")
    ax.set_title(f"{scene.name}: {where}" + (f" — {subtitle}" if subtitle else ""), fontsize=9)
    handles = legend_handles(result, truth, with_tracks=False, added=bool(extra_solids)) + [
        Line2D([], [], color=TRUE_COLOUR, lw=1.8, label="driven (true)"),
        Patch(facecolor=CHAIR_COLOUR, alpha=0.35, edgecolor=CHAIR_COLOUR, label="wheelchair")]
    ax.legend(handles=handles, fontsize=6.5, loc="best", framealpha=0.85)

    # What moves: animated artists are left out of the background and drawn on demand.
    trail, = ax.plot([], [], color=TRUE_COLOUR, lw=1.8, zorder=12, animated=True)
    plan, = ax.plot([], [], color=PLAN_COLOUR, lw=1.8, ls="--", zorder=11, animated=True)
    body = Polygon(np.zeros((4, 2)), closed=True, facecolor=CHAIR_COLOUR, alpha=0.35, edgecolor=CHAIR_COLOUR, lw=1.5,
                   zorder=13, animated=True)
    ax.add_patch(body)
    # The heading: a triangle in the front of the footprint (a line would read as more trail).
    nose = Polygon(np.zeros((3, 2)), closed=True, facecolor=CHAIR_COLOUR, edgecolor="none", zorder=14, animated=True)
    ax.add_patch(nose)
    label = ax.text(0.015, 0.985, "", transform=ax.transAxes, ha="left", va="top", fontsize=8.5, family="monospace",
                    zorder=20, animated=True, bbox=dict(boxstyle="round,pad=0.3", fc="white", ec="#999999", alpha=0.9))
    canvas.draw()
    background = canvas.copy_from_bbox(fig.bbox)

    plans = planned_world(result)
    times = frame_times(result.duration_s, fps, max_frames)
    speedup = (times[1] - times[0]) * fps if len(times) > 1 else 1.0
    cmd = np.asarray(track.cmd, float).reshape(-1, 2) if track is not None else np.zeros((0, 2))
    frames = []
    for k, t in enumerate(times):
        i = int(np.searchsorted(ts, t, side="right")) - 1
        pose = P[i] if i >= 0 else s0
        trail.set_data(P[:i + 1, 0], P[:i + 1, 1]) if i >= 0 else trail.set_data([], [])
        active = [W for t_plan, W in plans if not t_plan > t + 1e-9]
        plan.set_data(*(active[-1][:, :2].T if active else ([], [])))
        base = Pose2D(*pose)
        body.set_xy(wheelchair_outline(chair, base))
        nose.set_xy(_heading_triangle(base, chair))
        phase = track.phase[i] if i >= 0 else "start"
        v = cmd[i, 0] if i >= 0 else 0.0
        last = k == len(times) - 1
        text = f"t = {t:5.1f} s" + (f"  (x{speedup:.1f})" if speedup > 1.05 else "") + \
               f"\nphase {phase:8s} v {v:+.2f} m/s\n{_state_at(result.log, t if not last else math.inf)}"
        if last and not result.success:
            text += "\n" + ("FAILED: contact" if result.outcome == "docked" else result.outcome.upper())
        label.set_text(text)
        canvas.restore_region(background)
        for a in (plan, trail, body, nose, label):
            ax.draw_artist(a)
        frames.append(Image.fromarray(np.asarray(canvas.buffer_rgba())[:, :, :3].copy()))

    # One palette for all frames, taken from the last (it holds every colour that moves).
    palette = frames[-1].quantize(colors=255, method=Image.Quantize.MEDIANCUT)
    gif = [f.quantize(palette=palette, dither=Image.Dither.NONE) for f in frames]
    step_ms = int(round(1000.0 / fps))
    durations = [step_ms] * (len(gif) - 1) + [int(HOLD_LAST_S * 1000)]
    try:
        gif[0].save(out, save_all=True, append_images=gif[1:], duration=durations, loop=0, optimize=False)
    except OSError as e:
        raise InputError(f"episode animation {out}: cannot write it ({e.strerror or e})") from None
    return out


def write_episode_gif(result, scene: Scene, chair: WheelchairConfig, path_gif, fps: float = 10, max_frames: int = 150,
                      **kw) -> Path:
    """The animated top-down GIF of the episode, written to `path_gif` (named *.gif; its folder is created)."""
    return write_gif(result, scene, chair, output_file(path_gif, ".gif", "episode animation"), fps, max_frames, **kw)
