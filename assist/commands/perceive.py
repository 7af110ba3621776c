"""`dockassist perceive`: safe docking locations in one point cloud (a .pcd/.ply file or a scene view)."""

from __future__ import annotations

import sys

import numpy as np

from common.errors import InputError


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "perceive", help="find tables and safe docking locations in a point cloud",
        description="Find docking structures (tables, desks) and safe docking locations under their edges "
                    "in one depth frame: a .pcd/.ply file in the camera's optical frame, or a simulated scene view.")
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--cloud", metavar="FILE", help="point cloud file (.pcd or .ply), camera optical frame")
    src.add_argument("--scene", metavar="NAME", help="a scene name or YAML path, rendered in simulation")
    p.add_argument("--view", metavar="V", default=None, help="named viewpoint of the scene (with --scene)")
    p.add_argument("--camera-height", type=float, metavar="M", default=None,
                   help="camera height above the floor, used when no floor is visible in the cloud")
    p.add_argument("--camera-pitch-deg", type=float, metavar="D", default=None,
                   help="camera pitch in degrees, positive looking down (with --camera-height)")
    p.add_argument("--config", metavar="YAML", default=None, help="perception settings (default config/perception.yaml)")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument("--json", action="store_true", help="print one JSON document on stdout")
    p.add_argument("--png", metavar="FILE", default=None, help="write a top-down picture of the result")
    p.set_defaults(func=run)


def run(args) -> int:
    if args.scene:
        try:
            from assist.evaluation.perceive_scene import perceive_scene
        except ImportError:
            raise InputError("scene input not available in this build; use --cloud FILE") from None
        return perceive_scene(args)
    if args.view is not None:
        raise InputError("--view goes with --scene")
    from perception.cloud_io import read_cloud
    from perception.config import load_perception_config
    from perception.pipeline import perceive
    from common.config import load_stage
    from common.robot import WheelchairConfig

    if (args.camera_height is None) != (args.camera_pitch_deg is None):
        raise InputError("--camera-height and --camera-pitch-deg go together: give both or neither")
    cfg = load_perception_config(args.config)
    chair = load_stage(WheelchairConfig, "wheelchair")
    cloud = read_cloud(args.cloud)
    result = perceive(cloud.points, None, cfg, camera_height_m=args.camera_height,
                      camera_pitch_deg=args.camera_pitch_deg, rng=np.random.default_rng(args.seed), wheelchair=chair)
    if args.png:
        write_png(result, cloud.points, args.png, title=args.cloud)
    report(result, args.json, source=args.cloud)
    return 0


def write_png(result, points_cam: np.ndarray, path: str, title: str = "") -> None:
    from perception.draw import draw_result
    flat = points_cam.reshape(-1, 3)
    flat = flat[np.isfinite(flat).all(axis=1)]
    T = np.array(result.frame.T_frame_camera)
    try:
        draw_result(result, flat @ T[:3, :3].T + T[:3, 3], path, title)
    except OSError as e:
        raise InputError(f"{path}: cannot write the picture ({e.strerror or e})") from None
    print(f"wrote {path}", file=sys.stderr)


def report(result, as_json: bool, source: str = "") -> None:
    if as_json:
        from assist.cli import emit_json
        doc = result.to_dict()
        doc["source"] = source
        emit_json(doc)
        return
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
