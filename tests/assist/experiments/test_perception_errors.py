"""Injected perception errors reach the chair: it docks where the erroneous perception says."""

import dataclasses
import math

import pytest

from assist.cli import main
from assist.docking.perturb import LocationError
from assist.runner import run_episode
from assist.stack import load_stack
from sim.scene import load_scene


def _run(**err):
    st = load_stack()
    st = dataclasses.replace(st, episode=dataclasses.replace(st.episode, location_error=LocationError(**err)))
    return run_episode(load_scene("table_4_chairs"), view="0", seed=0, stack=st, perception="oracle")


def test_a_heading_bias_turns_the_final_pose_by_that_much():
    exact, biased = _run(), _run(heading_bias_deg=4.0)
    assert exact.outcome == biased.outcome == "docked"
    assert abs(exact.heading_error_deg) < 1.0
    assert biased.heading_error_deg == pytest.approx(4.0, abs=1.0)


def test_a_lateral_bias_past_the_free_stretch_puts_the_box_outside_it_and_cuts_clearance():
    exact, biased = _run(), _run(lateral_bias_m=0.2)
    assert exact.outside_free_m == pytest.approx(0.0, abs=1e-6)
    assert biased.outside_free_m > 0.05
    assert biased.min_clearance_m < exact.min_clearance_m - 0.05


def test_bad_sweep_values_are_a_one_line_error(capsys):
    assert main(["experiment", "perception-errors", "--lateral-m", "0,abc"]) == 2
    err = capsys.readouterr().err
    assert "--lateral-m" in err and len(err.strip().splitlines()) == 1
