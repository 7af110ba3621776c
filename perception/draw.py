"""Top-down picture of one perception result (as the paper's Fig. 3, 4, 6): the cloud coloured by
height, each top's hull, its edges (solid where confirmed, dashed where not seen), corners, the
free stretches, the box of every docking location and its approach heading."""

from __future__ import annotations

import math

import numpy as np

from perception.config import PerceptionConfig
from perception.types import PerceptionResult

_STATUS_COLOUR = {"free": "#1a9850", "unobserved": "#fdae61"}
_MAX_DRAWN_POINTS = 60000
_FLOOR_BLOCKED_COLOUR = "#7f7f7f"


def draw_result(result: PerceptionResult, points_frame: np.ndarray | None, path: str, title: str = "",
                config: PerceptionConfig | None = None) -> None:
    """Write a PNG. `points_frame`: (N, 3) points in the result's frame (None: structures only).
    `config`: the settings the result came from (for the size of the clear floor space drawn in front
    of a location seen blocked; default the built-in ones)."""
    cfg = config or PerceptionConfig()
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 8), dpi=110)
    if points_frame is not None and len(points_frame):
        P = points_frame
        if len(P) > _MAX_DRAWN_POINTS:
            P = P[:: int(math.ceil(len(P) / _MAX_DRAWN_POINTS))]
        sc = ax.scatter(P[:, 0], P[:, 1], c=P[:, 2], s=0.4, cmap="viridis", vmin=0.0, vmax=1.5, linewidths=0)
        fig.colorbar(sc, ax=ax, shrink=0.6, pad=0.02, label="height above floor (m)" if result.frame.source != "unverified"
                     else "camera y (m)")
    T = np.array(result.frame.T_frame_camera)
    cam = T[:3, 3]
    fwd = T[:3, :3] @ [0.0, 0.0, 1.0]
    ax.plot(cam[0], cam[1], marker="^", color="black", ms=9, label="camera")
    if np.hypot(fwd[0], fwd[1]) > 1e-6:
        ax.arrow(cam[0], cam[1], 0.3 * fwd[0] / np.hypot(fwd[0], fwd[1]), 0.3 * fwd[1] / np.hypot(fwd[0], fwd[1]),
                 width=0.01, color="black")
    for s in result.structures:
        hull = np.array(s.hull_xy + (s.hull_xy[0],))
        ax.fill(hull[:, 0], hull[:, 1], color="#4575b4", alpha=0.18, lw=0)
        ax.text(*np.mean(s.hull_xy, axis=0), f"#{s.id} {s.shape}\n{s.height_m:.3f} m", ha="center", fontsize=8)
        if s.shape == "rectangular" and s.corners:
            c = np.array(s.corners)
            ax.plot(c[:, 0], c[:, 1], "s", color="#d73027", ms=6, label="corner" if s.id == 0 else None)
        for e in s.edges:
            xy = _edge_xy(s, e, 0.0, e.length_m)
            ax.plot(xy[:, 0], xy[:, 1], "--", color="#313695", lw=1.0)
            for a, b in e.observed_intervals:
                seen = _edge_xy(s, e, a, b)
                ax.plot(seen[:, 0], seen[:, 1], "-", color="#313695", lw=2.2)
    for c in result.candidates:
        box = np.array(c.box_corners + (c.box_corners[0],))
        colour = _STATUS_COLOUR[c.status]
        blocked = c.floor_clear is False   # reported, but the chair cannot stand in front of it
        ax.plot(box[:, 0], box[:, 1], "--" if blocked else "-", color=colour, lw=1.2)
        if blocked:
            h, t = c.location.heading, np.array([-c.location.heading[1], c.location.heading[0]])
            p0, half = c.location.xy, 0.5 * cfg.floor_space_width_m * t
            space = np.array([p0 - half, p0 + half, p0 + half - cfg.floor_space_length_m * h, p0 - half - cfg.floor_space_length_m * h])
            ax.fill(space[:, 0], space[:, 1], color=_FLOOR_BLOCKED_COLOUR, alpha=0.2, hatch="//", lw=0.6)
        ax.plot(c.location.x_m, c.location.y_m, "o", color=colour, ms=7,
                mec="black" if c.method == "object" else colour)
        h = c.location.heading
        ax.arrow(c.location.x_m - 0.45 * h[0], c.location.y_m - 0.45 * h[1], 0.35 * h[0], 0.35 * h[1],
                 width=0.012, color="#d73027")
        ax.text(c.location.x_m - 0.55 * h[0], c.location.y_m - 0.55 * h[1], f"{c.confidence:.2f}", fontsize=7,
                ha="center", va="center")
    for status, colour in _STATUS_COLOUR.items():
        ax.plot([], [], "o", color=colour, label=f"location ({status})")
    ax.plot([], [], "o", color="white", mec="black", label="object anchor")
    if any(c.floor_clear is False for c in result.candidates):
        ax.fill([], [], color=_FLOOR_BLOCKED_COLOUR, alpha=0.3, hatch="//", label="clear floor space blocked")
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    refusals = "; ".join(r.code for r in result.refusals)
    ax.set_title((title + "\n" if title else "") + f"{len(result.structures)} structure(s), "
                 f"{len(result.candidates)} location(s)" + (f" | {refusals}" if refusals else ""), fontsize=9)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.09), ncol=5, fontsize=7, frameon=False)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def _edge_xy(s, e, a: float, b: float) -> np.ndarray:
    t = np.linspace(a, b, max(2, int(math.ceil((b - a) / 0.02)) + 1))
    if e.kind == "circle":
        th = t / s.radius_m
        return np.c_[s.center_xy[0] + s.radius_m * np.cos(th), s.center_xy[1] + s.radius_m * np.sin(th)]
    p0, p1 = np.array(e.start_xy), np.array(e.end_xy)
    d = (p1 - p0) / max(e.length_m, 1e-9)
    return p0 + t[:, None] * d
