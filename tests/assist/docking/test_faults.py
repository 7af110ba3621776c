"""Sensor faults brake, then recover or end with a name; whatever fails, the wheels stop first; and
success is the truth's verdict (assist/docking/sensing.py frame_fault, assist/docking/episode.py,
assist/evaluation/faults.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from assist.docking.candidate import Candidate
from assist.docking.episode import Episode
from assist.docking.record import EpisodeRecord
from assist.docking.sensing import CameraSensor, frame_fault
from assist.docking.stages import DockingStages
from assist.evaluation.episode_metrics import episode_metrics
from assist.evaluation.faults import Fault, FaultyWorld
from assist.runner import run_episode
from assist.stack import load_stack
from common.geometry import Pose2D
from sim.camera import DepthFrame
from sim.oracle import ground_truth
from sim.scene import load_scene
from sim.world import World

STACK = load_stack()
EP = STACK.episode
SCENE = load_scene("table_4_chairs")


def _frame(valid: int, n: int = 100, stamp_s: float = 0.0) -> DepthFrame:
    d = np.full((10, n // 10), np.nan, np.float32)
    d.ravel()[:valid] = 1.0
    return DepthFrame(np.zeros((*d.shape, 3), np.float32), d, np.eye(4), (1.0, 1.0, 0.0, 0.0), stamp_s)


def test_frame_faults_are_named():
    assert "empty" in frame_fault(_frame(0), 0.0, EP)
    assert "sparse" in frame_fault(_frame(int(EP.frame_min_valid_fraction * 100) - 1), 0.0, EP)
    assert frame_fault(_frame(int(EP.frame_min_valid_fraction * 100)), 0.0, EP) is None
    assert "stale" in frame_fault(_frame(100, stamp_s=0.0), EP.frame_max_age_s + 0.01, EP)


def _travel_after(result, t0_s: float) -> tuple[float, float]:
    """(metres the chair moved after t0, the speed commanded at t0)."""
    t = np.asarray(result.track.t_s)
    P = np.asarray(result.track.true)[t >= t0_s]
    v0 = abs(result.track.cmd[int(np.flatnonzero(t >= t0_s)[0])][0])
    return float(np.hypot(*np.diff(P[:, :2], axis=0).T).sum()), v0


def test_a_long_blackout_while_driving_brakes_within_the_stopping_distance_and_ends_named():
    r = run_episode(SCENE, seed=0, faults=(Fault("blackout", 2.0, 20.0),))
    assert r.outcome == "sensor_fault" and not r.success and not r.collisions
    moved, v0 = _travel_after(r, 2.0)
    assert v0 > 0.1                                   # it was driving when the camera went out
    # Found at the next look (the monitor rate), then braked at the braking limit; plus one record step.
    bound = v0 * (1.0 / EP.monitor_hz + 1.0 / EP.record_hz) + v0 ** 2 / (2 * EP.brake_decel_mps2)
    assert moved <= bound + 0.02
    assert abs(r.track.cmd[-1][0]) < 1e-3            # standing at the end
    states = [e[1] for e in r.log]
    assert "sensor_fault" in states and states[-1] == "sensor_fault"


def test_a_blackout_shorter_than_the_wait_is_ridden_out_and_docks():
    r = run_episode(SCENE, seed=0, faults=(Fault("blackout", 2.0, 1.0),))
    assert r.outcome == "docked" and r.success and not r.collisions
    assert "sensor_ok" in [e[1] for e in r.log]


def test_odometry_bias_never_gives_a_false_success():
    r = run_episode(SCENE, seed=0, faults=(Fault("odometry_bias", 0.0, math.inf, 0.06),))
    assert r.outcome in ("docked", "misaligned")
    if r.success:
        assert abs(r.heading_error_deg) <= EP.docked_heading_tol_deg and abs(r.lateral_error_m) <= EP.docked_position_tol_m


def test_success_is_the_truths_verdict_not_the_chairs():
    """The chair says docked, but its true pose lies 5 cm beside the seat's dock pose: no success."""
    truth = ground_truth(SCENE, STACK.chair)
    seat = next(s for s in truth.seats if s.dock_free)
    chosen = Candidate("s0.0", "0", seat.location, seat.dock, seat.staging, "free", 1.0, "test")
    for offset_m, ok in ((0.0, True), (0.05, False)):
        record = EpisodeRecord(outcome="docked", reason="docked", chosen=chosen, chosen_o2w=Pose2D(0.0, 0.0, 0.0),
                               final_true=seat.dock.compose(Pose2D(0.0, offset_m, 0.0)))
        assert episode_metrics(record, truth, STACK).success is ok


class _FailingSensor:
    """Good frames until the `n`-th look, then an error nobody planned for."""

    def __init__(self, inner, n: int):
        self.inner, self.n, self.calls = inner, n, 0

    def perceive(self, odom, full=True):
        self.calls += 1
        if self.calls >= self.n:
            raise RuntimeError("the perception process died")
        return self.inner.perceive(odom, full)


def test_whatever_fails_inside_the_loop_the_wheels_stop_first():
    rng = np.random.default_rng(0)
    with World(SCENE, STACK.chair, STACK.camera, start=SCENE.start_pose(), time_step_s=EP.sim_time_step_s) as world:
        stages = DockingStages(world, STACK, _FailingSensor(CameraSensor(world, STACK, rng), 4), rng)
        with pytest.raises(RuntimeError):
            Episode(stages).run()
        assert max(abs(c[0]) for c in stages.track.cmd) > 0.1     # it was driving when the error came
        assert world.wheel_command == (0.0, 0.0)
        assert stages.driver.last_cmd == (0.0, 0.0)


def test_faulty_frames_are_what_their_names_say():
    with World(SCENE, STACK.chair, STACK.camera, start=SCENE.start_pose(), time_step_s=EP.sim_time_step_s) as sim:
        rng = np.random.default_rng(0)
        w = FaultyWorld(sim, (Fault("sparse", 0.0, 0.5, 50), Fault("stale", 1.0, 1.0)), np.random.default_rng(1))
        assert int(np.isfinite(w.render(rng).depth_m).sum()) == 50
        sim.step(int(round(0.6 / sim.time_step_s)))
        good = w.render(rng)                             # after the sparse fault: a whole frame
        assert np.isfinite(good.depth_m).mean() > 0.5
        sim.step(int(round(0.7 / sim.time_step_s)))
        assert w.render(rng) is good                     # stale: the last frame from before the fault, again
        assert "stale" in frame_fault(good, sim.sim_time_s, EP)


def test_a_blackout_stops_the_shared_control_chair_whatever_the_stick_says():
    from assist.runner import run_shared_episode
    from assist.users.specs import load_user
    r = run_shared_episode(SCENE, load_user("steer_steady"), seed=0, faults=(Fault("blackout", 3.0, 30.0),),
                           timeout_s=20.0)
    assert r.outcome == "sensor_fault" and not r.success and not r.collisions
    assert r.input_effort > 0.0                                  # the user was steering
    assert r.duration_s < 3.0 + EP.sensor_fault_wait_s + 1.0     # it waited the stated time, stopped, and ended
