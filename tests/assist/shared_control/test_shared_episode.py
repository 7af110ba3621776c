"""A scripted user with shared control in the PyBullet loop: intent finds the seat, the blend docks."""

import pytest

from assist.runner import run_shared_episode
from assist.users.specs import load_user
from sim.scene import load_scene


@pytest.fixture(scope="module")
def runs():
    scene, user = load_scene("table_4_chairs"), load_user("steer_steady")
    return {a: run_shared_episode(scene, user, view="0", seed=1, assisted=a) for a in (True, False)}


def test_assisted_user_docks_at_the_intended_seat(runs):
    r = runs[True]
    assert r.intended_seat is not None and r.inferred_correct
    assert r.outcome == "docked" and r.success and not r.collisions
    assert abs(r.lateral_error_m) <= 0.03 and abs(r.heading_error_deg) <= 2.0


def test_unassisted_baseline_is_the_user_alone(runs):
    r = runs[False]
    assert not r.assisted and r.input_effort > 0 and r.input_time_s > 0
    # The user alone aims at the same seat; the chair ends where the user let go of the stick.
    assert r.final_seat == runs[True].final_seat == r.intended_seat
