"""Matplotlib drawing helpers for figures of scenes: top-down furniture, ground truth, the
wheelchair, the camera's field of view, and depth images.

Every function draws into an `Axes` it is given and returns nothing (or the artist a colour bar
needs), so commands compose their own figures. Top-down axes are in world metres, x right,
y up, equal aspect.
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib import colormaps
from matplotlib.axes import Axes
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, FancyArrow, Patch, Polygon

from common.geometry import Pose2D, oriented_box_corners
from common.robot import CameraConfig, WheelchairConfig
from sim.scene import Scene
from sim.solids import Solid
from sim.static_bodies import owner_kinds

# Fill colours by kind of furniture (tops lighter, what stands under them darker).
KIND_COLOURS = {
    "table": "#c9a27a", "desk": "#a9adb5", "workbench": "#d8c08e", "round_table": "#cfa67c",
    "chair": "#7a5236", "wall": "#5b5b5b", "plate": "#ffffff", "bowl": "#dbe7f7", "mug": "#c0392b",
}
UNDER_PARTS = ("leg", "panel", "pedestal", "foot")
FREE_COLOUR = "#1a9850"
BLOCKED_COLOUR = "#d73027"
SEAT_COLOUR = "#1a9850"
DOCK_COLOUR = "#2c3e94"
CHAIR_COLOUR = "#34495e"
FRUSTUM_COLOUR = "#f39c12"
NO_RETURN_COLOUR = "#d9d9d9"


def _shade(hex_colour: str, k: float) -> tuple[float, float, float]:
    h = hex_colour.lstrip("#")
    return tuple(int(h[i:i + 2], 16) / 255.0 * k for i in (0, 2, 4))


def _footprint_patch(s: Solid, **kw):
    if s.kind == "cylinder":
        return Circle(s.center[:2], s.radius_m, **kw)
    return Polygon(s.footprint(), closed=True, **kw)


def draw_furniture(ax: Axes, scene: Scene) -> None:
    """Every solid seen from above: tops translucent over what stands under them, objects on top."""
    kinds = owner_kinds(scene)
    order = {"foot": 0, "leg": 1, "panel": 1, "pedestal": 1, "top": 2, "seat": 3, "back": 4, "wall": 5}
    solids = sorted(scene.solids(), key=lambda s: (kinds.get(s.owner) in ("plate", "bowl", "mug"), order.get(s.part, 3)))
    for s in solids:
        kind = kinds.get(s.owner, "")
        base = KIND_COLOURS.get(kind, "#999999")
        if kind in ("plate", "bowl", "mug"):
            ax.add_patch(_footprint_patch(s, facecolor=base, edgecolor="#333333", lw=0.8, zorder=6))
        elif s.part == "top":
            ax.add_patch(_footprint_patch(s, facecolor=base, alpha=0.45, edgecolor=_shade(base, 0.55), lw=1.2, zorder=2))
        elif s.part in UNDER_PARTS:
            ax.add_patch(_footprint_patch(s, facecolor=_shade(base, 0.6), edgecolor="#222222", lw=0.6, zorder=3))
        elif kind == "wall":
            ax.add_patch(_footprint_patch(s, facecolor=base, edgecolor="#222222", lw=0.6, zorder=3))
        else:  # chairs: seat and back
            k = 0.75 if s.part == "back" else 1.0
            ax.add_patch(_footprint_patch(s, facecolor=_shade(base, k), edgecolor="#222222", lw=0.6, alpha=0.9, zorder=4))


def _mark(ax: Axes, xy: np.ndarray, colour: str) -> None:
    # Above the dock arrows; a stretch too short to see as a line (an exact fit) gets a dot.
    ax.plot(xy[:, 0], xy[:, 1], color=colour, lw=3.5, solid_capstyle="butt", zorder=8.5)
    if float(np.sum(np.hypot(*np.diff(xy, axis=0).T))) < 0.04:
        m = xy[len(xy) // 2]
        ax.plot([m[0]], [m[1]], marker="o", ms=5, color=colour, mec="white", mew=0.6, zorder=8.6)


def draw_truth(ax: Axes, truth, annotate: bool = True) -> None:
    """Free (green) and blocked (red) box-centre stretches along each edge or round boundary, the
    box of every seat (dashed where the camera saw none of it), and its dock pose as an arrow."""
    cfg = truth.config
    for st in truth.structures:
        for e in st.edges:
            p0, p1 = np.array(e.start_xy), np.array(e.end_xy)
            t = (p1 - p0) / e.length_m
            for b in e.blocked:
                _mark(ax, np.array([p0 + b.start_m * t, p0 + b.end_m * t]), BLOCKED_COLOUR)
            for f in e.free:
                _mark(ax, np.array([p0 + f.start_m * t, p0 + f.end_m * t]), FREE_COLOUR)
        if st.boundary is not None:
            b = st.boundary
            for arcs, colour in ((b.blocked, BLOCKED_COLOUR), (b.free, FREE_COLOUR)):
                for arc in arcs:
                    a = np.linspace(arc.start_rad, arc.end_rad, max(3, int(abs(arc.end_rad - arc.start_rad) * 60)))
                    _mark(ax, np.column_stack([b.center_xy[0] + b.radius_m * np.cos(a),
                                               b.center_xy[1] + b.radius_m * np.sin(a)]), colour)
        for seat in st.seats:
            draw_seat(ax, seat, cfg, annotate=annotate)


def draw_seat(ax: Axes, seat, cfg, annotate: bool = True) -> None:
    loc = seat.location
    c = loc.advanced(cfg.box_depth_m / 2)
    box = oriented_box_corners(c.xy, loc.yaw_rad, cfg.box_depth_m, cfg.box_width_m)
    unseen = seat.observed_fraction == 0.0
    ax.add_patch(Polygon(box, closed=True, facecolor=SEAT_COLOUR, alpha=0.18 if not unseen else 0.06,
                         edgecolor=SEAT_COLOUR, lw=1.2, ls="--" if unseen else "-", zorder=5))
    d = seat.dock
    L = 0.35
    ax.add_patch(FancyArrow(d.x_m, d.y_m, L * math.cos(d.yaw_rad), L * math.sin(d.yaw_rad), width=0.025,
                            head_width=0.09, head_length=0.09, length_includes_head=True, color=DOCK_COLOUR, zorder=8))
    s = seat.staging
    ax.plot([s.x_m, d.x_m], [s.y_m, d.y_m], color=DOCK_COLOUR, lw=0.8, ls=":", zorder=8)
    ax.plot([s.x_m], [s.y_m], marker="o", ms=3, color=DOCK_COLOUR, zorder=8)
    if annotate:
        label = seat.id.split(".", 1)[1]
        if seat.observed_fraction is not None:
            label += f"\nseen {100 * seat.observed_fraction:.0f}%"
        if not seat.floor_clear:
            label += "\nno clear floor"
        # Beside the approach line, in front of the edge: clear of the box, the top and its objects.
        p = loc.advanced(-0.40).compose(Pose2D(0.0, -0.08, 0.0))
        rx, ry = math.sin(loc.yaw_rad), -math.cos(loc.yaw_rad)  # the approach line's right, on the page
        ha = "left" if rx > 0.35 else "right" if rx < -0.35 else "center"
        va = "bottom" if ry > 0.35 else "top" if ry < -0.35 else "center"
        ax.text(p.x_m, p.y_m, label, fontsize=6.5, ha=ha, va=va, color=DOCK_COLOUR, zorder=9,
                linespacing=1.0, bbox=dict(boxstyle="round,pad=0.12", fc="white", ec="none", alpha=0.75))


def wheelchair_outline(chair: WheelchairConfig, base: Pose2D) -> np.ndarray:
    """(4,2) corners of the chair's footprint at `base`."""
    centre = base.advanced((chair.front_m - chair.rear_m) / 2)
    return oriented_box_corners(centre.xy, base.yaw_rad, chair.length_m, 2 * chair.half_width_m)


def draw_wheelchair(ax: Axes, chair: WheelchairConfig, base: Pose2D, colour: str = CHAIR_COLOUR) -> None:
    """The footprint, the drive wheels and a heading arrow."""
    ax.add_patch(Polygon(wheelchair_outline(chair, base), closed=True, facecolor=colour, alpha=0.25,
                         edgecolor=colour, lw=1.2, zorder=6))
    for sy in (1, -1):
        c = base.compose(Pose2D(0.0, sy * chair.track_m / 2, 0.0))
        ax.add_patch(Polygon(oriented_box_corners(c.xy, base.yaw_rad, 2 * chair.wheel_radius_m, chair.wheel_width_m),
                             closed=True, facecolor=colour, edgecolor="none", zorder=6))
    ax.add_patch(FancyArrow(base.x_m, base.y_m, 0.45 * math.cos(base.yaw_rad), 0.45 * math.sin(base.yaw_rad),
                            width=0.02, head_width=0.08, head_length=0.08, length_includes_head=True,
                            color=colour, zorder=7))


def frustum_footprint(T_world_camera: np.ndarray, camera: CameraConfig, n: int = 40) -> np.ndarray:
    """(N,2) outline, seen from above, of the camera's field of view cut off by the floor and by
    the sensor's maximum range (depth along the optical axis)."""
    fx, fy, cx, cy = camera.intrinsics
    W, H = camera.width_px, camera.height_px
    u = np.concatenate([np.linspace(0, W, n), np.full(n, W), np.linspace(W, 0, n), np.zeros(n)])
    v = np.concatenate([np.zeros(n), np.linspace(0, H, n), np.full(n, H), np.linspace(H, 0, n)])
    rays = np.stack([(u - cx) / fx, (v - cy) / fy, np.ones_like(u)], 1)      # optical, z = 1
    R, t = T_world_camera[:3, :3], T_world_camera[:3, 3]
    d = rays @ R.T                                                            # world direction per unit depth
    k = np.full(len(d), camera.max_range_m)
    down = d[:, 2] < -1e-9
    k[down] = np.minimum(k[down], -t[2] / d[down, 2])                         # stop at the floor
    ends = t[:2] + d[:, :2] * k[:, None]
    pts = np.vstack([t[:2], ends])
    return _convex_hull(pts)


def _convex_hull(pts: np.ndarray) -> np.ndarray:
    """Monotone chain hull, counter-clockwise."""
    P = sorted(set(map(tuple, np.round(pts, 6))))
    if len(P) < 3:
        return np.array(P)

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower, upper = [], []
    for p in P:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    for p in reversed(P):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1])


def draw_frustum(ax: Axes, T_world_camera: np.ndarray, camera: CameraConfig) -> None:
    poly = frustum_footprint(T_world_camera, camera)
    ax.add_patch(Polygon(poly, closed=True, facecolor=FRUSTUM_COLOUR, alpha=0.10, edgecolor=FRUSTUM_COLOUR,
                         lw=1.0, ls="--", zorder=1))
    ax.plot([T_world_camera[0, 3]], [T_world_camera[1, 3]], marker="o", ms=4, color=FRUSTUM_COLOUR, zorder=9)


def legend_handles(scene: Scene, with_frustum: bool = True) -> list:
    """Legend entries for a top-down view of `scene`: its kinds of furniture and the ground-truth marks."""
    kinds = sorted(set(owner_kinds(scene).values()), key=list(KIND_COLOURS).index)
    handles = [Patch(facecolor=KIND_COLOURS[k], edgecolor="#333333", label=k.replace("_", " ")) for k in kinds]
    handles += [Line2D([], [], color=FREE_COLOUR, lw=3.5, label="free box centres"),
                Line2D([], [], color=BLOCKED_COLOUR, lw=3.5, label="blocked box centres"),
                Patch(facecolor=SEAT_COLOUR, alpha=0.3, edgecolor=SEAT_COLOUR, label="seat box (dashed: unseen)"),
                Line2D([], [], color=DOCK_COLOUR, marker=">", lw=1.5, label="dock pose, staging point"),
                Patch(facecolor=CHAIR_COLOUR, alpha=0.35, edgecolor=CHAIR_COLOUR, label="wheelchair")]
    if with_frustum:
        handles.append(Patch(facecolor=FRUSTUM_COLOUR, alpha=0.2, edgecolor=FRUSTUM_COLOUR, ls="--",
                             label="camera view to max range"))
    return handles


def scene_limits(scene: Scene, extra_xy: list[np.ndarray] = (), margin_m: float = 0.35) -> tuple:
    """(xmin, xmax, ymin, ymax) around every solid and any extra points."""
    pts = [s.footprint() for s in scene.solids()] + [np.atleast_2d(e) for e in extra_xy]
    P = np.vstack(pts) if pts else np.zeros((1, 2))
    lo, hi = P.min(0) - margin_m, P.max(0) + margin_m
    return lo[0], hi[0], lo[1], hi[1]


def draw_depth(ax: Axes, depth_m: np.ndarray, vmax_m: float, cmap: str = "viridis"):
    """The depth image (row 0 at the top) with no-return pixels in light grey; returns the image for a colour bar."""
    cm = colormaps[cmap].with_extremes(bad=NO_RETURN_COLOUR)
    im = ax.imshow(np.ma.masked_invalid(depth_m), cmap=cm, vmin=0.0, vmax=vmax_m, interpolation="nearest")
    ax.set_xlabel("column (px)")
    ax.set_ylabel("row (px)")
    return im


def project_points(points_world: np.ndarray, T_world_camera: np.ndarray, intrinsics,
                   pixel_offset: tuple[float, float]) -> np.ndarray:
    """(N,2) image (column, row) coordinates of world points; NaN for points less than 5 cm in
    front of the camera."""
    fx, fy, cx, cy = intrinsics
    R, t = T_world_camera[:3, :3], T_world_camera[:3, 3]
    C = (np.atleast_2d(points_world) - t) @ R
    z = np.where(C[:, 2] > 0.05, C[:, 2], np.nan)
    return np.column_stack([fx * C[:, 0] / z + cx - pixel_offset[0], fy * C[:, 1] / z + cy - pixel_offset[1]])


_BOX_EDGES = [(i, (i + 1) % 4) for i in range(4)] + [(4 + i, 4 + (i + 1) % 4) for i in range(4)] + \
             [(i, i + 4) for i in range(4)]


def project_box_edges(corners_world: np.ndarray, T_world_camera: np.ndarray, intrinsics,
                      pixel_offset: tuple[float, float]) -> list[np.ndarray]:
    """The 12 edges of a box (8 world corners, bottom four then top four, same order) as (2,2) image
    segments in column/row coordinates; edges with an end behind the camera are left out."""
    uv = project_points(corners_world, T_world_camera, intrinsics, pixel_offset)
    return [uv[[a, b]] for a, b in _BOX_EDGES if np.isfinite(uv[[a, b]]).all()]


def seat_box_corners(seat, cfg) -> np.ndarray:
    """(8,3) world corners of a seat's box: bottom four, then the top four in the same order."""
    loc = seat.location
    c = loc.advanced(cfg.box_depth_m / 2)
    xy = oriented_box_corners(c.xy, loc.yaw_rad, cfg.box_depth_m, cfg.box_width_m)
    return np.vstack([np.column_stack([xy, np.zeros(4)]), np.column_stack([xy, np.full(4, cfg.box_height_m)])])


def scene_figure(scene: Scene, truth, chair: WheelchairConfig, camera: CameraConfig, base: Pose2D,
                 view_name: str, frame, noisy: bool, seed: int | None = None, pixel_offset=(0.0, 1.0)):
    """The two-panel figure of `dockassist scene`: top-down ground truth, and the depth image of
    `frame` (a sim.camera.DepthFrame) with every seat's box outlined."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(13.0, 5.6), layout="constrained")
    ax, axd = fig.subplots(1, 2, width_ratios=[1.0, 1.05])
    draw_furniture(ax, scene)
    draw_truth(ax, truth)
    draw_wheelchair(ax, chair, base)
    draw_frustum(ax, frame.T_world_camera, camera)
    extra = [wheelchair_outline(chair, base)] + [np.array([s.staging.xy]) for s in truth.seats]
    topdown_axes(ax, scene_limits(scene, extra))
    unseen = sum(1 for s in truth.seats if s.unobserved)
    n = len(truth.seats)
    ax.set_title(f"{scene.name}: {n} seat{'' if n == 1 else 's'} ({unseen} unseen), view {view_name}", fontsize=10)

    im = draw_depth(axd, frame.depth_m, camera.max_range_m)
    H, W = frame.depth_m.shape
    for seat in truth.seats:
        for seg in project_box_edges(seat_box_corners(seat, truth.config), frame.T_world_camera, frame.intrinsics,
                                     pixel_offset):
            axd.plot(seg[:, 0], seg[:, 1], color="white", lw=0.9, alpha=0.9)
        top = seat.location.advanced(truth.config.box_depth_m / 2)
        (u, v), = project_points(np.array([[top.x_m, top.y_m, truth.config.box_height_m]]), frame.T_world_camera,
                                 frame.intrinsics, pixel_offset)
        if 0 <= u < W and 0 <= v < H:
            axd.text(u, v - 4, seat.id.split(".", 1)[1], color="white", fontsize=7, ha="center", va="bottom")
    axd.set_xlim(-0.5, W - 0.5)
    axd.set_ylim(H - 0.5, -0.5)
    kind = f"Kinect noise, seed {seed}" if noisy else "noise-free"
    axd.set_title(f"depth image, {W} x {H} ({kind}); white: seat boxes", fontsize=10)
    cb = fig.colorbar(im, ax=axd, shrink=0.85, pad=0.02)
    cb.set_label("depth along the optical axis (m)")
    handles = legend_handles(scene) + [Patch(facecolor=NO_RETURN_COLOUR, edgecolor="#888888", label="no return (depth)")]
    fig.legend(handles=handles, loc="outside lower center", ncol=min(7, len(handles)), fontsize=7.5, frameon=False)
    return fig


def topdown_axes(ax, limits: tuple) -> None:
    """Frame `ax` over `limits` (x0, x1, y0, y1) in metres, one metre as long on both axes, with a
    light grid: what every top-down picture shares."""
    x0, x1, y0, y1 = limits
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.grid(True, lw=0.3, alpha=0.5)

