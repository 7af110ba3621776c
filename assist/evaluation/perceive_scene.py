"""`dockassist perceive --scene`: perception on a simulated view, scored against the ground truth.

The frame is rendered at the scene's viewpoint with the Kinect noise model (seeded), perception
runs with the true camera pose, and every detection is judged by `assist.evaluation.scoring` against the
oracle. A noise-free render of the same view decides which seats, and which detected boxes, the
camera saw at all (those it did not are counted apart as unobserved). The same pieces serve
`dockassist experiment paper-table2`.
"""

from __future__ import annotations

import math
import sys
import time
import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from assist.evaluation.scene_diagnosis import diagnosis, edge_in_view, match_seats, seat_dict
from assist.evaluation.scoring import EDGE_TOL_M, HEADING_TOL_DEG, Score, score
from assist.docking.sensing import intrinsics_of
from common.config import load_stage
from common.errors import InputError
from common.geometry import Pose2D
from common.robot import CameraConfig, WheelchairConfig


@dataclass(frozen=True)
class SceneView:
    """A scene seen from one viewpoint: the noise-free frame and the ground truth observed in it."""

    scene: object            # sim.scene.Scene
    name: str
    pose: Pose2D
    ideal: object            # sim.camera.DepthFrame, noise-free
    truth: object            # sim.oracle.GroundTruth with observed fractions from `ideal`
    solids: tuple
    camera: CameraConfig

    @property
    def visibility(self) -> tuple:
        """The `visibility` argument of `assist.evaluation.scoring.score`."""
        i = self.ideal
        return i.depth_m, i.T_world_camera, i.intrinsics, self.camera.min_range_m, self.camera.max_range_m

    def edge_in_view(self, seat) -> float:
        top = next(st.height_m for st in self.scene.docking_structures if st.id == seat.structure_id)
        return edge_in_view(seat, self.truth, top, self.ideal, self.camera)


@dataclass(frozen=True)
class Judged:
    """One perceived frame of a scene view and its score."""

    result: object          # perception.types.PerceptionResult
    score: Score
    perceive_s: float       # wall time of the perception call
    matches: dict           # seat id -> index of the true positive that found it (observed seats only)


def view_pose(scene, name: str | None) -> tuple[str, Pose2D]:
    """The named viewpoint (the first one, or the wheelchair start, when no name is given)."""
    if name is not None:
        return str(name), scene.viewpoint(name).pose  # ConfigError naming the scene file and its viewpoints
    if scene.viewpoints:
        return scene.viewpoints[0].name, scene.viewpoints[0].pose
    return "wheelchair_start", scene.wheelchair_start.pose


def noise_key(seed: int, run: int, scene: str, view: str) -> tuple[int, int, int]:
    """The seed key of one frame: seed + run, mixed with the scene's and the view's names, so that
    every (scene, view, run) has its own sensor noise and `perceive --scene` with seed S + k
    renders run k of an experiment seeded S."""
    return seed + run, zlib.crc32(scene.encode()), zlib.crc32(view.encode())


def frame_rngs(*key: int) -> tuple[np.random.Generator, np.random.Generator]:
    """(sensor noise, perception) generators, independent streams of one seed key."""
    noise, perception = np.random.SeedSequence([int(k) for k in key]).spawn(2)
    return np.random.default_rng(noise), np.random.default_rng(perception)


def scene_view(world, scene, name: str, pose: Pose2D, truth, camera: CameraConfig) -> SceneView:
    """Render the noise-free frame of `world` (the chair standing at `pose`) and observe `truth` in it."""
    from sim.oracle import observe
    ideal = world.render(None, noise=False)
    seen = observe(truth, ideal.depth_m, ideal.T_world_camera, ideal.intrinsics, camera)
    return SceneView(scene, name, pose, ideal, seen, tuple(scene.solids()), camera)


def judge(frame, view: SceneView, pcfg, chair: WheelchairConfig, rng: np.random.Generator,
          only_free: bool = False) -> Judged:
    """Perceive one rendered frame with its true camera pose and score it. With `only_free`, only
    the locations perception called free are scored (those it called unobserved are dropped)."""
    from perception.pipeline import perceive
    t0 = time.perf_counter()
    result = perceive(frame.points, frame.T_world_camera, pcfg, camera=intrinsics_of(frame, view.camera), rng=rng,
                      wheelchair=chair)
    dt = time.perf_counter() - t0
    return rescore(result, view, dt, only_free)


def rescore(result, view: SceneView, perceive_s: float = 0.0, only_free: bool = False) -> Judged:
    """Score a perception result of `view` (all its locations, or only those called free)."""
    if only_free:
        result = _only_free(result)
    s = score(result.candidates, view.truth, list(view.solids), visibility=view.visibility)
    return Judged(result, s, perceive_s, match_seats(s, result.candidates, view.truth))


def _only_free(result):
    import dataclasses
    return dataclasses.replace(result, candidates=tuple(c for c in result.candidates if c.status == "free"))


# ---------------------------------------------------------------- the hook of `dockassist perceive --scene`

def perceive_scene(args) -> int:
    """Render `args.scene` at `args.view` with noise seeded by `args.seed`, perceive, score; report."""
    if args.camera_height is not None or args.camera_pitch_deg is not None:
        raise InputError("--camera-height and --camera-pitch-deg go with --cloud: a scene view has its true camera "
                         "pose, which perception is given")
    if args.png and Path(args.png).suffix.lower() != ".png":
        raise InputError(f"--png {args.png}: the figure is written as PNG; name the file *.png")
    from perception.config import load_perception_config
    from sim.oracle import ground_truth
    from sim.scene import load_scene
    from sim.world import World

    pcfg = load_perception_config(args.config)
    scene = load_scene(args.scene)
    name, pose = view_pose(scene, args.view)
    chair = load_stage(WheelchairConfig, "wheelchair")
    camera = load_stage(CameraConfig, "camera")
    noise_rng, perception_rng = frame_rngs(*noise_key(args.seed, 0, scene.name, name))
    with World(scene, chair, camera, start=pose) as world:
        view = scene_view(world, scene, name, pose, ground_truth(scene, chair), camera)
        frame = world.render(noise_rng) if camera.noise else view.ideal
    judged = judge(frame, view, pcfg, chair, perception_rng)
    diag = diagnosis(judged, view, pcfg)
    if args.png:
        from assist.draw.scored import scored_figure
        out = Path(args.png)
        try:
            out.parent.mkdir(parents=True, exist_ok=True)
            scored_figure(view, judged, frame, chair, f"{scene.name}, view {name}, seed {args.seed}").savefig(out, dpi=140)
        except OSError as e:
            raise InputError(f"--png {out}: cannot write the figure ({e.strerror or e})") from None
        print(f"wrote {out}", file=sys.stderr)
    if args.json:
        from assist.cli import emit_json
        emit_json(scene_document(view, args.seed, frame is not view.ideal, frame, judged, diag))
    else:
        from assist.commands.perceive import report
        report(judged.result, False)
        _print_score(judged, diag)
    return 0


def scene_document(view: SceneView, seed: int, noisy: bool, frame, judged: Judged, diag: dict) -> dict:
    """The perception result's JSON with each location's verdict, the score, the oracle's seats and the diagnosis."""
    doc = judged.result.to_dict()
    for loc, lab in zip(doc["locations"], judged.score.labels):
        loc["verdict"], loc["verdict_reason"] = lab.verdict, lab.reason
    p = view.pose
    doc.update({
        "source": f"scene {view.scene.name} view {view.name}",
        "scene": view.scene.name, "view": {"name": view.name, **p.to_dict(), "yaw_deg": math.degrees(p.yaw_rad)},
        "seed": seed, "noise": bool(noisy), "T_world_camera": frame.T_world_camera,
        "perceive_s": judged.perceive_s,
        "score": judged.score.to_dict(),
        "scoring": {"edge_tol_m": EDGE_TOL_M, "heading_tol_deg": HEADING_TOL_DEG},
        "seats": [seat_dict(s, judged.matches.get(s.id), view.edge_in_view(s)) for s in view.truth.seats],
        "diagnosis": diag,
    })
    return doc


def _print_score(judged: Judged, diag: dict) -> None:
    s = judged.score
    p = "-" if s.precision is None else f"{s.precision:.3f}"
    r = "-" if s.recall is None else f"{s.recall:.3f}"
    print(f"score: {s.safe_locations} safe location(s) seen of {s.seats} seat(s); TP {s.tp}, TN {s.tn}, FP {s.fp}, "
          f"FN {s.fn}, duplicates {s.duplicates}, unobserved detections {s.unobserved_detections}; "
          f"precision {p}, recall {r}")
    for l in s.labels:
        print(f"  location {l.index}: {l.verdict} ({l.reason})" + (f" on {l.where}" if l.where else ""))
    for m in diag["missed_seats"]:
        print(f"  missed seat {m['seat']}: {m['reason']} (box {100 * m['observed_fraction']:.0f}% seen, "
              f"edge {100 * m['edge_in_view']:.0f}% in view)")
