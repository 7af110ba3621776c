"""`dockassist perceive`: safe docking locations in one point cloud (a .pcd/.ply file or a scene view)."""

from __future__ import annotations

import sys

import numpy as np

from assist.experiments._args import number_arg, seed_arg
from assist.evaluation.perception_report import print_result, print_score
from assist.evaluation.views import view_pose
from assist.outputs import emit_json, output_file, save_figure
from common.config import load_stage
from common.errors import InputError
from common.robot import CameraConfig, WheelchairConfig
from perception.config import load_perception_config
from sim.scene import load_scene

# The limits perception itself puts on a given camera pose (perception.gravity.frame_from_height_pitch).
_HEIGHT_MAX_M = 10.0
_PITCH_MAX_DEG = 89.0


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "perceive", help="find tables and safe docking locations in a point cloud",
        description="Find docking structures (tables, desks) and safe docking locations under their edges "
                    "in one depth frame: a .pcd/.ply file in the camera's optical frame, or a simulated scene view.")
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--cloud", metavar="FILE", help="point cloud file (.pcd or .ply), camera optical frame")
    src.add_argument("--scene", metavar="NAME", help="a scene name or YAML path, rendered in simulation")
    p.add_argument("--view", metavar="V", default=None, help="named viewpoint of the scene (with --scene)")
    p.add_argument("--camera-height", type=number_arg("--camera-height", 0.0, _HEIGHT_MAX_M, "metres above the floor",
                                                      above_lo=True), metavar="M", default=None,
                   help="camera height above the floor, used when no floor is visible in the cloud")
    p.add_argument("--camera-pitch-deg", type=number_arg("--camera-pitch-deg", -_PITCH_MAX_DEG, _PITCH_MAX_DEG,
                                                         "degrees, positive looking down"), metavar="D", default=None,
                   help="camera pitch in degrees, positive looking down (with --camera-height)")
    p.add_argument("--config", metavar="YAML", default=None, help="perception settings (default config/perception.yaml)")
    p.add_argument("--seed", type=seed_arg(), default=0, help="random seed (default 0)")
    p.add_argument("--json", action="store_true", help="print one JSON document on stdout")
    p.add_argument("--png", metavar="FILE", default=None, help="write a top-down picture of the result")
    p.set_defaults(func=run)


def run(args) -> int:
    if args.scene:
        return run_scene(args)
    if args.view is not None:
        raise InputError("--view goes with --scene")
    # Perception loads in a tenth of a second or more: imported when a cloud is perceived, so --help stays fast.
    from perception.cloud_io import read_cloud
    from perception.draw import draw_result  # as above
    from perception.pipeline import perceive  # as above: the slowest of the three

    if (args.camera_height is None) != (args.camera_pitch_deg is None):
        raise InputError("--camera-height and --camera-pitch-deg go together: give both or neither")
    cfg = load_perception_config(args.config)
    chair = load_stage(WheelchairConfig, "wheelchair")
    cloud = read_cloud(args.cloud)
    result = perceive(cloud.points, None, cfg, camera_height_m=args.camera_height,
                      camera_pitch_deg=args.camera_pitch_deg, rng=np.random.default_rng(args.seed), wheelchair=chair)
    if args.png:
        try:
            draw_result(result, _in_result_frame(result, cloud.points), args.png, args.cloud)
        except OSError as e:
            raise InputError(f"{args.png}: cannot write the picture ({e.strerror or e})") from None
        print(f"wrote {args.png}", file=sys.stderr)
    if args.json:
        emit_json({**result.to_dict(), "source": args.cloud})
    else:
        print_result(result)
    return 0


def _in_result_frame(result, points_cam: np.ndarray) -> np.ndarray:
    """The cloud's finite points (optical frame) moved into the frame the result is reported in."""
    flat = points_cam.reshape(-1, 3)
    flat = flat[np.isfinite(flat).all(axis=1)]
    T = np.array(result.frame.T_frame_camera)
    return flat @ T[:3, :3].T + T[:3, 3]


def run_scene(args) -> int:
    """`--scene`: render the view with noise seeded by `--seed`, perceive, score against the oracle; report."""
    if args.camera_height is not None or args.camera_pitch_deg is not None:
        raise InputError("--camera-height and --camera-pitch-deg go with --cloud: a scene view has its true camera "
                         "pose, which perception is given")
    png = None if not args.png else output_file(args.png, ".png", "--png")
    try:
        # The simulator is imported only for --scene: pybullet is not needed for real clouds, and prints a banner.
        from assist.evaluation.perceive_scene import perceive_view, scene_document
    except ModuleNotFoundError as e:
        if e.name != "pybullet":
            raise
        raise InputError("scene input not available in this build; use --cloud FILE") from None
    pcfg = load_perception_config(args.config)
    scene = load_scene(args.scene)
    name, pose = view_pose(scene, args.view)
    chair = load_stage(WheelchairConfig, "wheelchair")
    seen = perceive_view(scene, name, pose, args.seed, pcfg, chair, load_stage(CameraConfig, "camera"))
    if png is not None:
        from assist.draw.scored import scored_figure  # matplotlib is imported only when a picture is asked for
        title = f"{scene.name}, view {name}, seed {args.seed}"
        save_figure(scored_figure(seen.view, seen.judged, seen.frame, chair, title), png, "--png", 140)
        print(f"wrote {png}", file=sys.stderr)
    if args.json:
        emit_json(scene_document(seen, args.seed))
    else:
        print_result(seen.judged.result)
        print_score(seen.judged, seen.diagnosis)
    return 0
