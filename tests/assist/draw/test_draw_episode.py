"""Episode pictures on synthetic episodes of known geometry: frames, planned paths in the world,
footprint spacing, phases, the GIF's frames, and bad requests."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from PIL import Image

from assist.draw.episode import draw_episode
from assist.draw.episode_track import footprint_indices, phase_runs, planned_world, signed_speeds
from assist.docking.driver import Track
from assist.draw.episode_gif import frame_times, write_episode_gif
from assist.evaluation.episode_metrics import EpisodeResult, SeenLocation
from common.config import from_dict, load_stage
from common.errors import InputError
from common.geometry import Pose2D
from common.robot import WheelchairConfig
from sim.scene import Scene
from sim.world import Contact

finite = dict(allow_nan=False, allow_infinity=False)


@pytest.fixture(scope="module")
def chair():
    return load_stage(WheelchairConfig, "wheelchair")


@pytest.fixture(scope="module")
def scene():
    return from_dict(Scene, {"name": "draw_fixture",
                             "tables": [{"id": "t", "x_m": 3.0, "y_m": 0.0, "length_m": 0.8, "width_m": 1.2}]})


def straight_track(speed_mps=0.5, n=41, dt_s=0.1, reverse_after=None, phases=None) -> Track:
    """The chair driving along +x from the origin (backwards after `reverse_after` samples)."""
    tr = Track()
    x = 0.0
    for k in range(n):
        v = speed_mps if reverse_after is None or k < reverse_after else -speed_mps
        x += v * dt_s
        tr.t_s.append((k + 1) * dt_s)
        tr.true.append((x, 0.0, 0.0))
        tr.odom.append((x, 0.002 * k, 0.0))
        tr.cmd.append((v, 0.0))
        tr.phase.append(phases[k] if phases else "drive")
    return tr


def result_of(track: Track, outcome="docked", **kw) -> EpisodeResult:
    base = dict(outcome=outcome, reason=outcome, success=outcome == "docked", chosen="s0.0",
                chosen_location_world=Pose2D(2.6, 0.0, 0.0), seat=None, lateral_error_m=None,
                longitudinal_error_m=None, heading_error_deg=None, min_clearance_m=0.1,
                duration_s=track.t_s[-1] if track.t_s else 0.0,
                log=((0.0, "perceive", ""), (0.0, "drive", "2 m"), (track.t_s[-1] if track.t_s else 0.0, outcome, "")),
                candidates_world=(SeenLocation("s0.0", Pose2D(2.6, 0.0, 0.0), "free", 0.9),
                                  SeenLocation("s0.1", Pose2D(3.0, 0.6, -math.pi / 2), "unobserved", 0.4)),
                track=track)
    base.update(kw)
    return EpisodeResult(**base)


# ----------------------------------------------------------------------------- track data
@settings(max_examples=40, deadline=None)
@given(x=st.floats(-5, 5, **finite), y=st.floats(-5, 5, **finite), yaw=st.floats(-math.pi, math.pi, **finite),
       px=st.floats(-3, 3, **finite), py=st.floats(-3, 3, **finite))
def test_planned_paths_move_into_the_world_with_the_recorded_transform(x, y, yaw, px, py):
    tr = Track()
    tr.planned.append(("plan", np.array([[0.0, 0.0, 0.0], [px, py, 0.3]])))
    o2w = Pose2D(x, y, yaw)
    tr.planned_at.append((1.5, o2w))
    (t_s, W), = planned_world(result_of(tr))
    assert t_s == 1.5
    for row, (ox, oy, oyaw) in zip(W, [(0.0, 0.0, 0.0), (px, py, 0.3)]):
        expect = o2w.compose(Pose2D(ox, oy, oyaw))
        assert np.allclose(row[:2], expect.xy, atol=1e-9)
        assert math.isclose(math.remainder(row[2] - expect.yaw_rad, 2 * math.pi), 0.0, abs_tol=1e-9)


def test_signed_speed_is_negative_in_reverse():
    r = result_of(straight_track(speed_mps=0.4, n=20, reverse_after=10))
    v = signed_speeds(r)
    assert np.allclose(v[1:10], 0.4, atol=1e-9) and np.allclose(v[10:], -0.4, atol=1e-9)


@settings(max_examples=60, deadline=None)
@given(steps=st.lists(st.floats(0.0, 0.3, **finite), min_size=1, max_size=80),
       turn=st.floats(-1.0, 1.0, **finite), spacing=st.floats(0.1, 1.0, **finite))
def test_footprints_are_spaced_along_the_path(steps, turn, spacing):
    yaw = np.cumsum(np.full(len(steps) + 1, turn * 0.1))
    xy = np.vstack([[0.0, 0.0], np.cumsum(np.column_stack([np.cos(yaw[1:]), np.sin(yaw[1:])]) * np.array(steps)[:, None], 0)])
    P = np.column_stack([xy, yaw])
    idx = footprint_indices(P, spacing)
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(P[:, :2], axis=0).T))])
    assert idx[0] == 0 and idx == sorted(set(idx))
    gaps = np.diff(s[idx])
    assert np.all(gaps >= spacing - 1e-9)                 # never closer than the spacing
    assert np.all(gaps < spacing + max(steps) + 1e-9)     # and the first sample past it
    assert s[-1] - s[idx[-1]] < spacing + 1e-9            # no long stretch left without one


def test_phase_runs_split_where_the_phase_changes():
    phases = ["drive"] * 5 + ["brake"] * 3 + ["drive"] * 2
    runs = phase_runs(result_of(straight_track(n=10, phases=phases)))
    assert [p for p, _, _ in runs] == ["drive", "brake", "drive"]
    assert [round(t1, 6) for _, _, t1 in runs] == [0.5, 0.8, 1.0]
    assert all(t0 < t1 for _, t0, t1 in runs)


@pytest.mark.parametrize("duration, expect", [(20.0, 150), (5.0, 51), (0.0, 1), (0.05, 1)])
def test_frame_times_follow_fps_up_to_max_frames(duration, expect):
    t = frame_times(duration, 10, 150)
    assert len(t) == expect and t[-1] == pytest.approx(duration) and t[0] == (0.0 if expect > 1 else duration)
    if len(t) > 2:
        assert np.allclose(np.diff(t), duration / (expect - 1))


# ----------------------------------------------------------------------------- pictures
def test_gif_frames_follow_the_chair(tmp_path, scene, chair):
    tr = straight_track(speed_mps=0.5, n=40)
    tr.planned.append(("plan", np.array([[0.0, 0.0, 0.0], [2.0, 0.0, 0.0]])))
    tr.planned_at.append((0.0, Pose2D(0.0, 0.0, 0.0)))
    out = write_episode_gif(result_of(tr), scene, chair, tmp_path / "a.gif", fps=10, max_frames=6)
    im = Image.open(out)
    assert im.n_frames == 6
    frames = []
    for k in range(im.n_frames):
        im.seek(k)
        frames.append(np.asarray(im.convert("RGB")).astype(int))
    # Leave out the time label (top-left box): what else changes from the first frame is the chair
    # and its trail, and it reaches further right (+x) frame after frame.
    right = []
    for f in frames[1:]:
        diff = np.abs(f - frames[0]).sum(2) > 0
        diff[: f.shape[0] // 4, : f.shape[1] // 2] = False
        cols = np.nonzero(diff.any(0))[0]
        right.append(cols.max())
    assert right == sorted(right) and right[-1] > right[0] + 50


def test_png_of_a_failed_episode_with_a_contact_and_no_truth(tmp_path, scene, chair):
    tr = straight_track(n=30, reverse_after=20, phases=["drive"] * 20 + ["retreat"] * 10)
    hit = Contact(2.0, "footrest", "t", "leg", -0.002, (2.6, 0.5, 0.1))
    r = result_of(tr, outcome="blocked", collisions=(hit,), cusps=1, reverse_m=0.5, path_length_m=1.5)
    out = draw_episode(r, scene, None, chair, tmp_path / "deep" / "f.png")
    im = Image.open(out)
    assert im.format == "PNG" and im.size == (1950, 1050)


def test_an_episode_that_never_moved_still_draws(tmp_path, scene, chair):
    tr = Track()
    tr.t_s, tr.true, tr.odom, tr.cmd, tr.phase = [0.0], [(0.0, 0.0, 0.0)], [(0.0, 0.0, 0.0)], [(0.0, 0.0)], ["end"]
    r = result_of(tr, outcome="no_location", chosen=None, chosen_location_world=None, candidates_world=(),
                  log=((0.0, "perceive", ""), (0.0, "no_location", "no free docking location perceived")))
    assert Image.open(draw_episode(r, scene, None, chair, tmp_path / "n.png")).format == "PNG"
    assert Image.open(write_episode_gif(r, scene, chair, tmp_path / "n.gif")).n_frames == 1


@pytest.mark.parametrize("call, message", [
    (lambda r, s, c, d: draw_episode(r, s, None, c, d / "f.jpg"), "name it *.png"),
    (lambda r, s, c, d: write_episode_gif(r, s, c, d / "f.png"), "name it *.gif"),
    (lambda r, s, c, d: write_episode_gif(r, s, c, d / "f.gif", fps=0), "fps"),
    (lambda r, s, c, d: write_episode_gif(r, s, c, d / "f.gif", fps=float("nan")), "fps"),
    (lambda r, s, c, d: write_episode_gif(r, s, c, d / "f.gif", max_frames=0), "max_frames"),
    (lambda r, s, c, d: write_episode_gif(r, s, c, d / "f.gif", max_frames=2.5), "max_frames"),
])
def test_bad_requests_are_input_errors(tmp_path, scene, chair, call, message):
    with pytest.raises(InputError, match=message.replace("*", r"\*")):
        call(result_of(straight_track(n=5)), scene, chair, tmp_path)
    assert not any(tmp_path.iterdir())


def test_unwritable_place_is_an_input_error(tmp_path, scene, chair):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(InputError, match="cannot"):
        draw_episode(result_of(straight_track(n=5)), scene, None, chair, blocker / "f.png")
