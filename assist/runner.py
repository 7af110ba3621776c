"""Run one docking episode end to end: build the world, the oracle and the episode, and return its result."""

from __future__ import annotations

import dataclasses

import numpy as np

from assist.docking.episode import Episode
from assist.stack import Stack, load_stack
from common.geometry import Pose2D
from planning.validity import StateValidity
from sim.oracle import ground_truth
from sim.world import World


def exact_map(scene, stack: Stack, poses=()):
    """The planner's obstacle map built from the scene's exact solids (world frame)."""
    from assist.commands.plan import scene_grid
    return scene_grid(scene, stack.planner, poses)


def run_episode(scene, *, view: str | None = None, start: Pose2D | None = None, seed: int = 0,
                stack: Stack | None = None, perception: str | None = None, target: Pose2D | None = None,
                progress=None, cancel_at_s: float | None = None, setup=None, events=()):
    """One episode on `scene` from the viewpoint `view` (or `start`, or the scene's start pose).

    `perception`: "perceived" or "oracle" (overrides config/episode.yaml). `target`: a docking location
    (world frame) to go to instead of the configured choice. `setup(world)` runs after the world is
    built (tests use it to place things); `events` are (sim time, fn(world)) pairs run while the chair
    drives (an obstacle put in its way at a given time, say). Returns an EpisodeResult."""
    stack = stack or load_stack()
    if perception is not None:
        stack = dataclasses.replace(stack, episode=dataclasses.replace(stack.episode, perception=perception))
    pose = start if start is not None else (scene.viewpoint(view).pose if view is not None else scene.wheelchair_start.pose)
    truth = ground_truth(scene, stack.chair)
    rng = np.random.default_rng(seed)
    with World(scene, stack.chair, stack.camera, start=pose, time_step_s=stack.episode.sim_time_step_s) as world:
        if setup is not None:
            setup(world)
        ep = Episode(world, stack, truth, rng, target=target, progress=progress, cancel_at_s=cancel_at_s,
                     events=events)
        # Clearance is measured after the run on an exact map that covers the whole driven track.
        ep.exact_validity_for = lambda poses: StateValidity(exact_map(scene, stack, poses), stack.chair)
        return ep.run()
