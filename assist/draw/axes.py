"""What every top-down picture shares: equal-scale axes in metres with a light grid."""

from __future__ import annotations


def topdown_axes(ax, limits: tuple) -> None:
    """Frame `ax` over `limits` (x0, x1, y0, y1) in metres, one metre as long on both axes."""
    x0, x1, y0, y1 = limits
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.grid(True, lw=0.3, alpha=0.5)
