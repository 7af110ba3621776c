"""`dockassist scene`: a scene's ground truth drawn next to what the camera sees from a viewpoint.

Left: the scene from above (furniture by type, objects, free and blocked box-centre stretches
along every edge, seat boxes with their dock poses, the wheelchair at the viewpoint and the
camera's view out to its maximum range). Right: the camera's depth image from that viewpoint,
with the seat boxes outlined. `--json` prints the oracle's summary, including the fraction of
each seat's box the noise-free camera saw.
"""

from __future__ import annotations

import sys

import numpy as np

from assist.experiments._args import seed_arg
from assist.evaluation.views import view_pose
from assist.outputs import emit_json, output_file, save_figure
from common.config import load_stage
from common.errors import InputError
from common.robot import CameraConfig, WheelchairConfig
from sim.scene import load_scene, shipped_scenes


def register(sub):
    p = sub.add_parser("scene", help="draw a scene's ground truth and the camera's depth image; print the oracle",
                       description=__doc__.splitlines()[0])
    p.add_argument("scene", nargs="?", metavar="NAME|PATH",
                   help="a shipped scene name (see --list) or a path to a scene YAML file")
    p.add_argument("--view", metavar="V", help="viewpoint name from the scene's `viewpoints` (default: the first; "
                   "the wheelchair start when the scene has none)")
    p.add_argument("--png", metavar="FILE", help="write the figure here (PNG)")
    p.add_argument("--json", action="store_true", help="print the ground truth as one JSON document")
    p.add_argument("--seed", type=seed_arg(), default=0, help="seed of the depth noise in the picture (default 0)")
    p.add_argument("--no-noise", action="store_true", help="draw the noise-free depth image")
    p.add_argument("--list", action="store_true", help="list the shipped scenes with their descriptions")
    p.set_defaults(func=run)


def _list() -> int:
    for name in shipped_scenes():
        s = load_scene(name)
        views = ", ".join(v.name for v in s.viewpoints) or "-"
        print(f"{name:34s} views: {views:14s} {s.description}")
    return 0


def run(args) -> int:
    if args.list:
        return _list()
    if not args.scene:
        raise InputError("give a scene name or path (dockassist scene --list shows the shipped ones)")
    if not args.png and not args.json:
        raise InputError("nothing to do: give --png FILE for the figure and/or --json for the ground truth")
    out = None if not args.png else output_file(args.png, ".png", "--png")
    scene = load_scene(args.scene)
    view_name, pose = view_pose(scene, args.view)
    chair = load_stage(WheelchairConfig, "wheelchair")
    camera = load_stage(CameraConfig, "camera")

    # The simulator is imported when a scene is rendered: pybullet prints a banner and would slow --help.
    from sim.oracle import ground_truth, observe, wheelchair_blockers
    from sim.world import World  # pybullet, as above

    hits = wheelchair_blockers(scene.solids(), chair, pose)
    if hits:
        print(f"dockassist scene: warning: the wheelchair at viewpoint {view_name!r} touches {', '.join(hits)}",
              file=sys.stderr)
    truth = ground_truth(scene, chair)
    with World(scene, chair, camera, start=pose) as world:
        ideal = world.render(None, noise=False)
        shown = ideal if args.no_noise or not camera.noise else world.render(np.random.default_rng(args.seed), noise=True)
    truth = observe(truth, ideal.depth_m, ideal.T_world_camera, ideal.intrinsics, camera)

    if out is not None:
        # matplotlib is imported only when a picture is asked for.
        from sim.camera import TINY_PIXEL_OFFSET_U, TINY_PIXEL_OFFSET_V
        from sim.draw_scene import scene_figure  # matplotlib, as above
        fig = scene_figure(scene, truth, chair, camera, pose, view_name, shown, noisy=shown is not ideal, seed=args.seed,
                           pixel_offset=(TINY_PIXEL_OFFSET_U, TINY_PIXEL_OFFSET_V))
        save_figure(fig, out, "--png", 160)
        print(f"dockassist scene: wrote {out}", file=sys.stderr)
    if args.json:
        emit_json(_summary(scene, view_name, pose, ideal, truth, args.png))
    else:
        _print_summary(scene, view_name, truth)
    return 0


def _summary(scene, view_name, pose, frame, truth, png) -> dict:
    seats = truth.seats
    return {
        "scene": scene.name, "source": scene.source, "description": scene.description,
        "view": {"name": view_name, "pose": {**pose.to_dict(), "yaw_deg": float(np.degrees(pose.yaw_rad))}},
        "T_world_camera": frame.T_world_camera,
        "counts": {"seats": len(seats), "unobserved_seats": sum(1 for s in seats if s.unobserved),
                   "floor_clear_seats": sum(1 for s in seats if s.floor_clear),
                   "blocked_stretches": sum(len(e.blocked) for st in truth.structures for e in st.edges)
                   + sum(len(st.boundary.blocked) for st in truth.structures if st.boundary is not None)},
        "ground_truth": truth.to_dict(),
        "png": png,
    }


def _print_summary(scene, view_name, truth) -> None:
    n = len(truth.seats)
    print(f"{scene.name} (view {view_name}): {n} seat{'' if n == 1 else 's'}")
    for s in truth.seats:
        flags = [] if s.floor_clear else ["no clear floor"]
        if s.unobserved:
            flags.append("unobserved")
        print(f"  {s.id:24s} at ({s.location.x_m:+.3f}, {s.location.y_m:+.3f}) m, heading "
              f"{np.degrees(s.location.yaw_rad):+7.1f} deg, seen {100 * s.observed_fraction:5.1f}%"
              + (f"  [{', '.join(flags)}]" if flags else ""))
