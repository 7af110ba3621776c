"""Run docking episodes end to end in simulation: build the world, the sensor and the loop, run it,
and score its record against the ground truth. This is where the simulator's truth meets the
control code, and the only place: the loops see the world through `DockingStages` alone."""

from __future__ import annotations

import dataclasses

import numpy as np

from assist.docking.episode import Episode
from assist.docking.sensing import CameraSensor
from assist.docking.stages import DockingStages
from assist.evaluation.episode_metrics import EpisodeResult, episode_metrics
from assist.evaluation.exact_map import exact_validity
from assist.evaluation.faults import FaultyWorld, faulty_stack
from assist.evaluation.oracle_sensing import OracleSensor
from assist.evaluation.shared_metrics import GoalChange, SharedResult, shared_metrics
from assist.intent.config import IntentStageConfig, load_intent_config
from assist.shared_control.loop import SharedLoop
from assist.stack import Stack, load_stack
from assist.users.route import room_of
from assist.users.scripted import make_user
from common.geometry import Pose2D
from sim.oracle import ground_truth
from sim.world import World


def make_stages(world: World, stack: Stack, truth, rng: np.random.Generator, **kw) -> DockingStages:
    """The stages of a loop in `world`, with the sensor config/episode.yaml `perception` names and
    the simulator's true pose as the record's ground-truth channel."""
    sensor = OracleSensor(world, truth) if stack.episode.perception == "oracle" else CameraSensor(world, stack, rng)
    return DockingStages(world, stack, sensor, rng, truth_pose=world.true_pose, **kw)


def run_episode(scene, *, view: str | None = None, start: Pose2D | None = None, seed: int = 0,
                stack: Stack | None = None, perception: str | None = None, target: Pose2D | None = None,
                progress=None, cancel_at_s: float | None = None, setup=None, events=(), truth=None,
                faults=()) -> EpisodeResult:
    """One episode on `scene` from the viewpoint `view` (or `start`, or the scene's start pose).

    `perception`: "perceived" or "oracle" (overrides config/episode.yaml). `target`: a docking location
    (world frame) to go to instead of the configured choice. `setup(world)` runs after the world is
    built (tests use it to place things); `events` are (sim time, fn(world)) pairs run while the chair
    drives (an obstacle put in its way at a given time, say). `truth`: the scene's ground truth when
    the caller has it already. `faults`: assist.evaluation.faults.Fault items injected by name and
    time (their randomness is seeded apart from the loop's). Returns the EpisodeResult scored
    against the ground truth."""
    stack = stack or load_stack()
    if perception is not None:
        stack = dataclasses.replace(stack, episode=dataclasses.replace(stack.episode, perception=perception))
    pose = start if start is not None else scene.start_pose(view)
    truth = truth if truth is not None else ground_truth(scene, stack.chair)
    stack = faulty_stack(stack, faults)
    rng = np.random.default_rng(seed)
    with World(scene, stack.chair, stack.camera, start=pose, time_step_s=stack.episode.sim_time_step_s) as sim:
        if setup is not None:
            setup(sim)
        world = FaultyWorld(sim, faults, np.random.default_rng([seed, 1]), truth) if faults else sim
        stages = make_stages(world, stack, truth, rng, progress=progress, stop_at_s=cancel_at_s, events=events)
        # The chair starts with odometry equal to its true pose, so a world-frame target is its odometry-frame one.
        record = Episode(stages, target=target, cancel_at_s=cancel_at_s).run()
    # Clearance is measured after the run on an exact map that covers the whole driven track.
    return episode_metrics(record, truth, stack,
                           lambda poses: exact_validity(scene, stack.planner, stack.chair, poses))


class _WatchedUser:
    """A scripted user as the loop's input device (its own seeded generator bound), noting each time
    its target resolves to a location, with the true transform then: what the user wanted is the
    evaluation's to know, not the chair's."""

    def __init__(self, user, rng: np.random.Generator, o2w):
        self.user, self.rng, self.o2w = user, rng, o2w
        self.goals: list[GoalChange] = []
        self._spec = None

    def command(self, t_s: float, pose: Pose2D, locations):
        sample = self.user.command(t_s, pose, locations, self.rng)
        goal, spec = self.user.goal, self.user.goal_spec
        if goal is not None and spec != self._spec:
            self._spec = spec
            self.goals.append(GoalChange(t_s, goal.location, self.o2w()))
        return sample

    def finished(self, t_s: float) -> bool:
        return self.user.finished(t_s)


def run_shared_episode(scene, user_spec, *, view: str | None = None, start: Pose2D | None = None, seed: int = 0,
                       assisted: bool = True, stack: Stack | None = None, intent: IntentStageConfig | None = None,
                       timeout_s: float = 60.0, lead_s: float = 0.3, progress=None, truth=None,
                       faults=()) -> SharedResult:
    """One shared-control episode: the scripted user `user_spec` (assist/users) drives on `scene`, with
    assistance or alone, from the viewpoint `view` (or `start`, or the scene's start pose). The user
    sees the room as it is (the furniture in the odometry frame the poses come in, as at the start).
    `faults` as in `run_episode`. Returns the SharedResult scored against the ground truth."""
    stack = stack or load_stack()
    intent = intent or load_intent_config()
    pose0 = start if start is not None else scene.start_pose(view)
    truth = truth if truth is not None else ground_truth(scene, stack.chair)
    rng_sense, rng_user = np.random.default_rng(seed).spawn(2)
    stack = faulty_stack(stack, faults)
    with World(scene, stack.chair, stack.camera, start=pose0, time_step_s=stack.episode.sim_time_step_s) as sim:
        world = FaultyWorld(sim, faults, np.random.default_rng([seed, 1]), truth) if faults else sim
        stages = make_stages(world, stack, truth, rng_sense, progress=progress)
        o2w = stages.o2w()
        room = room_of(scene.solids(), stack.chair.half_width_m, o2w.inverse(), world.odometry().xy,
                       max(p.z1_m for p in stack.chair.parts))
        user = _WatchedUser(make_user(user_spec, room), rng_user, stages.o2w)
        record = SharedLoop(stages, user, intent, assisted=assisted, timeout_s=timeout_s, lead_s=lead_s).run()
        goal = user.user.goal
    return shared_metrics(record, user.goals, goal.location if goal is not None else None, truth, stack)
