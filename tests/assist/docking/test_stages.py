"""The seam between the loops and the world (assist/docking/stages.py), and control apart from
evaluation: a loop runs on a chair that has no true pose, and the ground-truth channel never
changes what it does."""

from __future__ import annotations

import numpy as np

from assist.docking.candidate import Candidate
from assist.docking.episode import Episode
from assist.docking.record import EpisodeRecord
from assist.docking.sensing import CameraSensor
from assist.docking.stages import DockingStages
from assist.evaluation.episode_metrics import episode_metrics
from assist.intent.joystick import JoystickSample
from assist.shared_control.loop import SharedLoop
from assist.intent.config import load_intent_config
from assist.stack import load_stack
from common.geometry import Pose2D
from sim.oracle import ground_truth
from sim.scene import load_scene
from sim.world import World

STACK = load_stack()
SCENE = load_scene("desk")


def _episode(seed: int, with_truth: bool):
    rng = np.random.default_rng(seed)
    with World(SCENE, STACK.chair, STACK.camera, start=SCENE.start_pose(),
               time_step_s=STACK.episode.sim_time_step_s) as world:
        stages = DockingStages(world, STACK, CameraSensor(world, STACK, rng), rng,
                               truth_pose=world.true_pose if with_truth else None)
        record = Episode(stages).run()
        return record, world.true_pose()


def test_an_episode_runs_without_a_true_pose_and_the_truth_changes_nothing():
    blind, blind_final = _episode(3, with_truth=False)
    seen, seen_final = _episode(3, with_truth=True)
    # Without the probe the record's ground-truth channel is empty ...
    assert blind.final_true is None and blind.chosen_o2w is None and blind.candidates_o2w is None
    assert blind.track.true == [] and all(o2w is None for _, o2w in blind.track.planned_at)
    # ... and with it, the chair did exactly the same: same states, same odometry track, same end.
    assert blind.outcome == seen.outcome == "docked"
    assert [e[1:] for e in blind.log] == [e[1:] for e in seen.log]
    assert np.array_equal(np.array(blind.track.odom), np.array(seen.track.odom))
    assert blind_final.as_tuple() == seen_final.as_tuple()
    assert len(seen.track.true) == len(seen.track.odom)


def test_metrics_come_from_the_record_and_the_truth_alone():
    """A record of known geometry: the chosen location is the true seat, the chair ended 1 cm to
    the left of its dock pose and turned 1 degree."""
    truth = ground_truth(SCENE, STACK.chair)
    seat = next(s for s in truth.seats if s.dock_free)
    final = seat.dock.compose(Pose2D(-0.004, 0.01, np.radians(1.0)))
    # Odometry drifted: the chair's frame is the world moved by (0.2, -0.1, 5 deg).
    o2w = Pose2D(0.2, -0.1, np.radians(5.0))
    w2o = o2w.inverse()
    chosen = Candidate("s0.0", "0", w2o.compose(seat.location), w2o.compose(seat.dock), w2o.compose(seat.staging),
                       "free", 1.0, "test")
    record = EpisodeRecord(outcome="docked", reason="docked", chosen=chosen, chosen_o2w=o2w, final_true=final)
    r = episode_metrics(record, truth, STACK)
    assert r.success and r.seat == seat.id and r.chosen == "s0.0"
    assert abs(r.lateral_error_m - 0.01) < 1e-9 and abs(r.longitudinal_error_m + 0.004) < 1e-9
    assert abs(r.heading_error_deg - 1.0) < 1e-9
    assert r.min_clearance_m is None            # no exact map given


class _StillUser:
    """Never touches the stick, and is done at once."""

    def command(self, t_s, pose, locations):
        return JoystickSample(t_s, 0.0, 0.0)

    def finished(self, t_s):
        return True


def test_the_shared_loop_runs_without_a_true_pose():
    rng = np.random.default_rng(0)
    with World(SCENE, STACK.chair, STACK.camera, start=SCENE.start_pose(),
               time_step_s=STACK.episode.sim_time_step_s) as world:
        stages = DockingStages(world, STACK, CameraSensor(world, STACK, rng), rng)
        record = SharedLoop(stages, _StillUser(), load_intent_config(), timeout_s=10.0).run()
    assert record.outcome == "stopped"          # the user was done and the chair at rest
    assert record.start_locations and record.start_o2w is None and record.final_true is None
    assert record.belief and all(b.o2w is None for b in record.belief)
    assert record.input_effort == 0.0 and record.first_input_s is None
