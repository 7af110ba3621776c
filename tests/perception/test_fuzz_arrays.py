"""Fuzzing perception with arbitrary arrays: `perceive` and `estimate_floor` either answer or raise
the project's own typed errors, and never take longer than a stated bound.

Arrays of 0 to a few thousand points, right and wrong shapes and dtypes, random or structured (a
rendered table scene, a floor plane, a line, one point repeated, values near the float limits),
with NaN, infinities, huge, tiny and subnormal values put in at places hypothesis chooses.
HYPOTHESIS_PROFILE=fuzz runs 5,000 of each (tests/conftest.py).
"""

from __future__ import annotations

import time

import numpy as np
import open3d  # noqa: F401  (imported once here, so that its 2 s import is not timed as an input)
from hypothesis import given, strategies as st

from common.errors import DockassistError
from perception import synthetic as S
from perception.config import load_perception_config
from perception.gravity import GravityFrame, estimate_floor
from perception.pipeline import perceive
from perception.types import PerceptionResult
from tests.conftest import fuzz_settings, record_time

CFG = load_perception_config()
# Per input: a full 640 x 480 frame takes 30-50 ms; these inputs are at most 4,800 points. 5 s is
# a hundred frames, for a shared machine; the largest time measured is in the report of issue #16.
_BOUND_S = 5.0
_SPECIAL = [np.nan, np.inf, -np.inf, 1e300, -1e300, 1e-300, 5e-324, 0.0, -0.0, 1e8, -1e8, 3.5e38, 1e-8, 12.5, 12.6]
_T = S.camera_pose(0.0, 0.0, 1.3, 0.0, 30.0)
_K = S.kinect_intrinsics(80, 60)
_SCENE = S.render(S.rect_table(2.2, 0.0, 1.2, 0.8), _T, _K, rng=np.random.default_rng(0), noise_coeff_per_m=1.4e-3)


def _base(kind: str, n: int, rng: np.random.Generator) -> np.ndarray:
    """(n, 3) float64 points of a kind (the scene: its 60 x 80 frame, flattened)."""
    if kind == "scene":
        return _SCENE.reshape(-1, 3).copy()
    if kind == "floor":
        w = np.c_[rng.uniform(1.0, 4.0, n), rng.uniform(-1.5, 1.5, n), np.zeros(n)]
        return (w - _T[:3, 3]) @ _T[:3, :3]
    if kind == "line":
        return np.outer(rng.uniform(0.5, 4.0, n), rng.normal(size=3))
    if kind == "same":
        return np.tile(rng.uniform(-2, 2, 3), (n, 1))
    scale = {"uniform": 5.0, "huge": 1e300, "tiny": 1e-300, "far": 1e6}[kind]
    return rng.uniform(-scale, scale, (n, 3))


@st.composite
def clouds(draw):
    """(array, kwargs for perceive): what a caller may hand perception, good and bad."""
    rng = np.random.default_rng(draw(st.integers(0, 2 ** 32 - 1)))
    kind = draw(st.sampled_from(["scene", "floor", "line", "same", "uniform", "huge", "tiny", "far"]))
    P = _base(kind, draw(st.integers(0, 3000)), rng)
    hole = draw(st.sampled_from([0.0, 0.1, 0.5, 0.99, 1.0]))
    P[rng.random(len(P)) < hole] = np.nan
    for _ in range(draw(st.integers(0, 12))):           # special values where hypothesis says
        if len(P):
            P[draw(st.integers(0, len(P) - 1)), draw(st.integers(0, 2))] = draw(st.sampled_from(_SPECIAL))
    layout = draw(st.sampled_from(["flat", "image", "image", "bad"]))
    if layout == "image" and kind == "scene":
        P = P.reshape(_SCENE.shape)
    elif layout == "image":
        w = draw(st.integers(1, 60))
        P = P[: len(P) // w * w].reshape(-1, w, 3)
    elif layout == "bad":
        P = draw(st.sampled_from([P.ravel(), P[:, :2], np.c_[P, P[:, :1]], P.reshape(1, 1, -1, 3), P[None]]))
    with np.errstate(all="ignore"):
        P = P.astype(draw(st.sampled_from([np.float64, np.float64, np.float32, np.float16, np.int32, object])))
    pose = draw(st.sampled_from(["none", "pose", "pose", "height", "bad_pose", "bad_height"]))
    kw = {"none": {}, "pose": {"T_world_camera": _T}, "height": {"camera_height_m": 1.3, "camera_pitch_deg": 30.0},
          "bad_pose": {"T_world_camera": rng.normal(size=(4, 4))},
          "bad_height": {"camera_height_m": draw(st.sampled_from([0.0, -1.0, 1e9, float("nan")])),
                         "camera_pitch_deg": draw(st.sampled_from([30.0, 95.0, float("inf")]))}}[pose]
    return P, kw


@fuzz_settings(40)
@given(clouds(), st.integers(0, 2 ** 31))
def test_perceive_answers_or_raises_a_typed_error_in_bounded_time(cloud, seed):
    P, kw = cloud
    t = time.perf_counter()
    try:
        out = perceive(P, kw.pop("T_world_camera", None), CFG, rng=np.random.default_rng(seed), **kw)
    except DockassistError:
        out = None
    record_time("perceive", time.perf_counter() - t)
    assert time.perf_counter() - t < _BOUND_S
    assert out is None or isinstance(out, PerceptionResult)


@fuzz_settings(40)
@given(clouds(), st.floats(1e-3, 1e3), st.integers(1, 10 ** 6), st.integers(0, 2 ** 31))
def test_estimate_floor_answers_or_says_none_in_bounded_time(cloud, weight, n_pixels, seed):
    """estimate_floor takes (N, 3) floats: whatever their values, a frame or None (no exception)."""
    P = cloud[0]
    if P.dtype == object or P.size % 3:
        return
    P = P.reshape(-1, 3).astype(np.float64)
    t = time.perf_counter()
    out = estimate_floor(P, weight, n_pixels, CFG, np.random.default_rng(seed))
    record_time("estimate_floor", time.perf_counter() - t)
    assert time.perf_counter() - t < _BOUND_S
    assert out is None or (isinstance(out, GravityFrame) and np.isfinite(out.matrix).all())
