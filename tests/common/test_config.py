"""The config loader: types, limits, unknown fields, nested items, and error messages naming the field."""

from dataclasses import dataclass
from typing import Literal

import pytest
from hypothesis import given, strategies as st

from common.config import FieldProblem, from_dict, load, param, to_dict
from common.errors import ConfigError
from common.robot import CameraConfig, WheelchairConfig


@dataclass(frozen=True)
class Inner:
    name: str
    size_m: float = param(1.0, gt=0.0)


@dataclass(frozen=True)
class Outer:
    rate_hz: float = param(50.0, gt=0.0, le=1000.0)
    count: int = param(3, ge=1)
    mode: Literal["a", "b"] = "a"
    flag: bool = False
    pair: tuple[float, float] = (0.0, 1.0)
    items: tuple[Inner, ...] = ()

    def check(self):
        if self.pair[0] > self.pair[1]:
            raise FieldProblem("pair", "first must not exceed second")


def test_defaults_and_nested_build():
    o = from_dict(Outer, {"rate_hz": 10, "items": [{"name": "x", "size_m": 2}]})
    assert o.rate_hz == 10.0 and isinstance(o.rate_hz, float)
    assert o.items == (Inner("x", 2.0),)
    assert to_dict(o)["items"][0] == {"name": "x", "size_m": 2.0}


@pytest.mark.parametrize("data, field, words", [
    ({"rate_hz": -1}, "rate_hz", "must be > 0"),
    ({"rate_hz": "fast"}, "rate_hz", "must be a number"),
    ({"count": 1.5}, "count", "whole number"),
    ({"mode": "c"}, "mode", "must be one of"),
    ({"flag": 1}, "flag", "true or false"),
    ({"pair": [1, 2, 3]}, "pair", "2 items"),
    ({"pair": [2, 1]}, "pair", "first must not exceed"),
    ({"rate_hzz": 5}, "rate_hzz", "did you mean 'rate_hz'"),
    ({"items": [{"size_m": 1}]}, "items[0].name", "required"),
    ({"items": [{"name": "a", "size_m": 0}]}, "items[0].size_m", "must be > 0"),
    ({"rate_hz": float("inf")}, "rate_hz", "finite"),
])
def test_bad_values_name_the_field(data, field, words):
    with pytest.raises(ConfigError) as e:
        from_dict(Outer, data, source="f.yaml")
    assert str(e.value).startswith(f"f.yaml: {field}: ")
    assert words in str(e.value)


def test_file_errors(tmp_path):
    with pytest.raises(ConfigError, match="file not found"):
        load(Outer, tmp_path / "missing.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("rate_hz: [1,\n")
    with pytest.raises(ConfigError, match="not valid YAML"):
        load(Outer, bad)
    notmap = tmp_path / "list.yaml"
    notmap.write_text("- 1\n- 2\n")
    with pytest.raises(ConfigError, match="must be a mapping"):
        load(Outer, notmap)


def test_shipped_robot_configs_load():
    from common.config import load_stage
    wc = load_stage(WheelchairConfig, "wheelchair")
    cam = load_stage(CameraConfig, "camera")
    assert 0.6 <= 2 * wc.half_width_m <= 0.7 and 1.0 <= wc.length_m <= 1.2
    assert cam.mount_z_m == pytest.approx(1.30)
    fx, fy, cx, cy = cam.intrinsics
    assert fx == pytest.approx(589.37, abs=0.01) and fy == pytest.approx(609.28, abs=0.01)


@given(st.floats(allow_nan=False, allow_infinity=False, min_value=-1e6, max_value=1e6))
def test_limits_accept_exactly_the_valid_range(v):
    ok = 0 < v <= 1000
    if ok:
        assert from_dict(Outer, {"rate_hz": v}).rate_hz == v
    else:
        with pytest.raises(ConfigError):
            from_dict(Outer, {"rate_hz": v})
