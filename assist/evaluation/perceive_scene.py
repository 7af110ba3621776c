"""Perception on a simulated scene view, scored against the ground truth (`dockassist perceive --scene`,
`experiment paper-table2`, `experiment perception-scenes`).

The frame is rendered at the scene's viewpoint with the Kinect noise model (seeded), perception
runs with the true camera pose, and every detection is judged by `assist.evaluation.scoring` against the
oracle. A noise-free render of the same view decides which seats, and which detected boxes, the
camera saw at all (those it did not are counted apart as unobserved).
"""

from __future__ import annotations

import dataclasses
import math
import time
import zlib
from dataclasses import dataclass

import numpy as np

from assist.docking.sensing import intrinsics_of
from assist.evaluation.scene_diagnosis import diagnosis, edge_in_view, match_seats, seat_dict
from assist.evaluation.scoring import EDGE_TOL_M, HEADING_TOL_DEG, Score, score
from common.geometry import Pose2D
from common.robot import CameraConfig, WheelchairConfig
from perception.pipeline import perceive
from sim.oracle import ground_truth, observe
from sim.world import World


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


@dataclass(frozen=True)
class PerceivedView:
    """One noisy frame of a scene view, perceived, scored and diagnosed (`dockassist perceive --scene`)."""

    view: SceneView
    frame: object           # sim.camera.DepthFrame perceived (the noise-free one when the camera has no noise)
    judged: Judged
    diagnosis: dict         # assist.evaluation.scene_diagnosis.diagnosis

    @property
    def noisy(self) -> bool:
        return self.frame is not self.view.ideal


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
    ideal = world.render(None, noise=False)
    seen = observe(truth, ideal.depth_m, ideal.T_world_camera, ideal.intrinsics, camera)
    return SceneView(scene, name, pose, ideal, seen, tuple(scene.solids()), camera)


def noisy_frames(scene, name: str, pose: Pose2D, truth, runs: int, seed: int, chair: WheelchairConfig,
                 camera: CameraConfig):
    """(run, seed key, view, frame) of runs 0..runs-1 at one viewpoint, all rendered in one world; run k
    is the frame of `dockassist perceive --scene NAME --view V --seed seed+k`."""
    with World(scene, chair, camera, start=pose) as world:
        view = scene_view(world, scene, name, pose, truth, camera)
        for k in range(runs):
            key = noise_key(seed, k, scene.name, name)
            yield k, key, view, world.render(frame_rngs(*key)[0]) if camera.noise else view.ideal


def judge(frame, view: SceneView, pcfg, chair: WheelchairConfig, rng: np.random.Generator,
          only_free: bool = False) -> Judged:
    """Perceive one rendered frame with its true camera pose and score it. With `only_free`, only
    the locations perception called free are scored (those it called unobserved are dropped)."""
    t0 = time.perf_counter()
    result = perceive(frame.points, frame.T_world_camera, pcfg, camera=intrinsics_of(frame, view.camera), rng=rng,
                      wheelchair=chair)
    dt = time.perf_counter() - t0
    return rescore(result, view, dt, only_free)


def judged_frame(frame, view: SceneView, pcfg, chair: WheelchairConfig, key: tuple) -> tuple[Judged, Judged, dict]:
    """(all locations scored, only those called free scored, diagnosis) of one frame, perceived with
    the perception stream of its seed `key`."""
    judged = judge(frame, view, pcfg, chair, frame_rngs(*key)[1])
    free = rescore(judged.result, view, judged.perceive_s, only_free=True)
    return judged, free, diagnosis(judged, view, pcfg)


def rescore(result, view: SceneView, perceive_s: float = 0.0, only_free: bool = False) -> Judged:
    """Score a perception result of `view` (all its locations, or only those called free)."""
    if only_free:
        result = dataclasses.replace(result, candidates=tuple(c for c in result.candidates if c.status == "free"))
    s = score(result.candidates, view.truth, list(view.solids), visibility=view.visibility)
    return Judged(result, s, perceive_s, match_seats(s, result.candidates, view.truth))


def perceive_view(scene, name: str, pose: Pose2D, seed: int, pcfg, chair: WheelchairConfig,
                  camera: CameraConfig) -> PerceivedView:
    """Render the view `name` at `pose` with noise seeded by `seed` (run 0), perceive, score, diagnose."""
    # Unpacking the one frame runs the generator to its end, which closes the world.
    [(_, key, view, frame)] = noisy_frames(scene, name, pose, ground_truth(scene, chair), 1, seed, chair, camera)
    judged = judge(frame, view, pcfg, chair, frame_rngs(*key)[1])
    return PerceivedView(view, frame, judged, diagnosis(judged, view, pcfg))


def scene_document(seen: PerceivedView, seed: int) -> dict:
    """The perception result's JSON with each location's verdict, the score, the oracle's seats and the diagnosis."""
    view, judged = seen.view, seen.judged
    doc = judged.result.to_dict()
    for loc, lab in zip(doc["locations"], judged.score.labels):
        loc["verdict"], loc["verdict_reason"] = lab.verdict, lab.reason
    p = view.pose
    doc.update({
        "source": f"scene {view.scene.name} view {view.name}",
        "scene": view.scene.name, "view": {"name": view.name, **p.to_dict(), "yaw_deg": math.degrees(p.yaw_rad)},
        "seed": seed, "noise": bool(seen.noisy), "T_world_camera": seen.frame.T_world_camera,
        "perceive_s": judged.perceive_s,
        "score": judged.score.to_dict(),
        "scoring": {"edge_tol_m": EDGE_TOL_M, "heading_tol_deg": HEADING_TOL_DEG},
        "seats": [seat_dict(s, judged.matches.get(s.id), view.edge_in_view(s)) for s in view.truth.seats],
        "diagnosis": seen.diagnosis,
    })
    return doc
