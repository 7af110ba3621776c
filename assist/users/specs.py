"""Scripted users as data: the YAML schema of `config/users/*.yaml` (docs/users.md), validated into
frozen specs, and the loader by name or path. The policies that act them out are in
assist/users/scripted.py."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Literal, Union

from common.config import CONFIG_DIR, FieldProblem, from_dict, param, read_yaml
from common.errors import ConfigError

USERS_DIR = CONFIG_DIR / "users"


@dataclass(frozen=True)
class Segment:
    """Hold (forward, turn) from t0_s (inclusive) to t1_s (exclusive)."""

    t0_s: float = param(ge=0.0)
    t1_s: float = param(gt=0.0)
    forward: float = param(0.0, ge=-1.0, le=1.0)
    turn: float = param(0.0, ge=-1.0, le=1.0)

    def check(self):
        if self.t1_s <= self.t0_s:
            raise FieldProblem("t1_s", f"must be after t0_s ({self.t0_s})")


@dataclass(frozen=True)
class TargetSpec:
    """Which docking location a steering user wants. `near_xy_m` (the candidate nearest that point)
    is robust to how perception orders its output; otherwise `index` counts the candidates of
    `structure` (or all of them) in the order perception lists them."""

    index: int = param(0, ge=0, doc="position in the candidate list (of `structure` if given)")
    structure: str | None = None
    near_xy_m: tuple[float, float] | None = None


@dataclass(frozen=True)
class TargetChange:
    at_s: float = param(ge=0.0, doc="time of the change of mind")
    target: TargetSpec = param(default_factory=TargetSpec)


@dataclass(frozen=True)
class SegmentsUserSpec:
    kind: Literal["segments"] = "segments"
    description: str = ""
    segments: tuple[Segment, ...] = ()

    def check(self):
        if not self.segments:
            raise FieldProblem("segments", "needs at least one segment (use kind: none for a user who gives no input)")
        for i in range(1, len(self.segments)):
            if self.segments[i].t0_s < self.segments[i - 1].t1_s:
                raise FieldProblem(f"segments[{i}].t0_s", "segments must be in time order and must not overlap")


@dataclass(frozen=True)
class SteeringUserSpec:
    kind: Literal["steer"] = "steer"
    description: str = ""
    target: TargetSpec = param(default_factory=TargetSpec)
    changes: tuple[TargetChange, ...] = ()
    cruise: float = param(0.7, gt=0.0, le=1.0, doc="forward deflection when lined up")
    turn_gain_per_rad: float = param(1.5, gt=0.0, le=20.0, doc="turn deflection per radian of heading error")
    turn_in_place_deg: float = param(60.0, gt=0.0, le=180.0, doc="heading error at which forward falls to zero")
    lookahead_m: float = param(0.5, gt=0.0, le=5.0, doc="pure-pursuit carrot distance along the approach")
    route_lookahead_m: float = param(1.0, gt=0.0, le=5.0,
                                     doc="how far along the way round the furniture the user looks for a point to aim at")
    corridor_m: float = param(0.3, gt=0.0, le=5.0, doc="offsets from the approach line beyond this cost extra")
    clearance_m: float = param(0.35, ge=0.0, le=2.0, doc="passes the ends of a table edge this far out")
    side_factor: float = param(10.0, ge=1.0, le=100.0, doc="weight of offsets from the approach line beyond corridor_m")
    slow_down_m: float = param(1.0, ge=0.0, doc="distance to go below which forward tapers")
    min_forward: float = param(0.25, ge=0.0, le=1.0, doc="forward deflection at the end of the taper")
    stop_distance_m: float = param(0.2, ge=0.0, doc="releases the stick this close to the docking location")
    retries: int = param(0, ge=0, le=20, doc="times the user backs out and tries again when they stop misaligned")
    accept_lateral_m: float = param(0.03, ge=0.0, le=1.0, doc="offset from the approach line the user accepts")
    accept_heading_deg: float = param(2.0, ge=0.0, le=90.0, doc="heading error from the approach line the user accepts")
    back_off_m: float = param(0.6, gt=0.0, le=3.0, doc="how far the user backs out straight before trying again")
    back_speed: float = param(0.5, gt=0.0, le=1.0, doc="reverse deflection while backing out")
    stall_s: float = param(1.5, gt=0.0, le=30.0, doc="pushing this long without the chair moving 2 cm, the user stops")
    reaction_delay_s: float = param(0.3, ge=0.0, le=5.0)
    noise_std: float = param(0.0, ge=0.0, le=1.0, doc="Gaussian noise on each axis, per sample")
    duty: float = param(1.0, ge=0.0, le=1.0, doc="fraction of the time the user gives input")
    input_period_s: float = param(4.0, gt=0.0, doc="mean length of one input-plus-pause cycle")
    tremor_amplitude: float = param(0.0, ge=0.0, le=1.0, doc="sinusoidal deflection added to each axis")
    tremor_frequency_hz: float = param(5.0, gt=0.0, le=30.0)
    track_distance_m: float = param(0.5, gt=0.0, doc="follows its target between frames within this distance")
    track_heading_deg: float = param(30.0, gt=0.0, le=180.0, doc="... and this change of approach heading")

    def check(self):
        for i in range(1, len(self.changes)):
            if self.changes[i].at_s <= self.changes[i - 1].at_s:
                raise FieldProblem(f"changes[{i}].at_s", "changes must be in increasing time order")
        if self.min_forward > self.cruise:
            raise FieldProblem("min_forward", f"must not exceed cruise ({self.cruise})")


@dataclass(frozen=True)
class NoInputUserSpec:
    kind: Literal["none"] = "none"
    description: str = ""


UserSpec = Union[SegmentsUserSpec, SteeringUserSpec, NoInputUserSpec]
_KINDS = {"segments": SegmentsUserSpec, "steer": SteeringUserSpec, "none": NoInputUserSpec}


def user_from_dict(data, source: str = "<dict>") -> UserSpec:
    """Validate a user mapping (the content of a user YAML file)."""
    if not isinstance(data, dict):
        raise ConfigError(source, "(top level)", "must be a mapping with a `kind` field")
    kind = data.get("kind")
    if kind is None:
        raise ConfigError(source, "kind", f"is required: one of {', '.join(_KINDS)}")
    if kind not in _KINDS:
        raise ConfigError(source, "kind", f"must be one of {', '.join(map(repr, _KINDS))}, got {kind!r}")
    return from_dict(_KINDS[kind], data, source=source)


def user_path(name_or_path: str | Path) -> Path:
    s = str(name_or_path)
    p = Path(s)
    if s.endswith((".yaml", ".yml")) or p.exists() or "/" in s:
        return p
    q = USERS_DIR / f"{s}.yaml"
    if not q.exists():
        raise ConfigError(s, "", f"no such user; give a path to a YAML file or one of: {', '.join(shipped_users())}")
    return q


def load_user(name_or_path: str | Path) -> UserSpec:
    """A scripted user by name (`config/users/NAME.yaml`) or path."""
    p = user_path(name_or_path)
    return user_from_dict(read_yaml(p), source=str(p))


def shipped_users() -> list[str]:
    return sorted(x.stem for x in USERS_DIR.glob("*.yaml"))
