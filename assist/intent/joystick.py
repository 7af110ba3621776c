"""The user's input device: a proportional joystick or a set of discrete switches.

Both produce `JoystickSample`s: two axes, `forward` and `turn`, each in [-1, 1] (full
deflection), sampled at a fixed rate. `to_velocity` maps a sample to a (v, omega) command
through a dead zone and the drive profile's maximum speeds. `turn` > 0 turns
counter-clockwise (to the left, REP 103) whether the chair goes forward or back.

`SwitchInput` models the discrete interfaces some users drive with (sip-and-puff, head
arrays, buddy buttons): a few commands (forward, reverse, left, right, stop), each either
latching (one press keeps it on until stop, the opposite direction, or a second press) or
momentary (on only while held). Its output is the same `JoystickSample`, so intent
inference and shared control treat both devices alike.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from common.config import FieldProblem, param
from common.errors import InputError
from common.geometry import Pose2D

SwitchCommand = Literal["forward", "reverse", "left", "right", "stop"]
SWITCH_COMMANDS: tuple[str, ...] = ("forward", "reverse", "left", "right", "stop")


@dataclass(frozen=True)
class JoystickSample:
    """One reading of the two axes at time `t_s`: full deflection is +-1."""

    t_s: float
    forward: float
    turn: float

    def __post_init__(self):
        for name in ("t_s", "forward", "turn"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float, np.floating, np.integer)) or not math.isfinite(v):
                raise InputError(f"joystick sample: {name} must be a finite number, got {v!r}")
            object.__setattr__(self, name, float(v))
        for name in ("forward", "turn"):
            if abs(getattr(self, name)) > 1.0:
                raise InputError(f"joystick sample: {name} must lie in [-1, 1] (full deflection), "
                                 f"got {getattr(self, name)}; clip the axis before building the sample")

    @property
    def deflection(self) -> float:
        """Radial deflection of the stick (0 at rest, 1 at the rim, up to sqrt(2) in a corner)."""
        return math.hypot(self.forward, self.turn)

    def to_dict(self) -> dict:
        return {"t_s": self.t_s, "forward": self.forward, "turn": self.turn}


@dataclass(frozen=True)
class VelocityCommand:
    """A drive command for the differential-drive base: forward speed and yaw rate."""

    v_mps: float
    omega_radps: float

    def __post_init__(self):
        for name in ("v_mps", "omega_radps"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float, np.floating, np.integer)) or not math.isfinite(v):
                raise InputError(f"velocity command: {name} must be a finite number, got {v!r}")
            object.__setattr__(self, name, float(v))

    @property
    def is_stop(self) -> bool:
        return self.v_mps == 0.0 and self.omega_radps == 0.0

    def to_dict(self) -> dict:
        return {"v_mps": self.v_mps, "omega_radps": self.omega_radps}


STOP = VelocityCommand(0.0, 0.0)


@dataclass(frozen=True)
class JoystickConfig:
    """Dead zone, drive profile and sampling rate of the proportional joystick."""

    dead_zone: float = param(0.10, ge=0.0, lt=1.0, doc="radial deflection below which the stick reads as released")
    max_forward_mps: float = param(0.80, gt=0.0, le=2.0, doc="speed at full forward deflection")
    max_reverse_mps: float = param(0.40, gt=0.0, le=2.0, doc="speed at full backward deflection")
    max_turn_radps: float = param(1.00, gt=0.0, le=4.0, doc="yaw rate at full sideways deflection")
    rate_hz: float = param(50.0, gt=0.0, le=1000.0, doc="sampling rate of the input device")


def apply_dead_zone(forward: float, turn: float, dead_zone: float) -> tuple[float, float]:
    """Scaled radial dead zone: inside `dead_zone` the stick reads (0, 0); outside, the deflection
    is rescaled so that the output rises continuously from 0 at the dead zone's rim to 1 at full
    deflection, keeping the stick's direction."""
    r = math.hypot(forward, turn)
    if r <= dead_zone or r == 0.0:
        return 0.0, 0.0
    scale = min((r - dead_zone) / (1.0 - dead_zone), 1.0) / r
    return float(np.clip(forward * scale, -1.0, 1.0)), float(np.clip(turn * scale, -1.0, 1.0))


def is_input(sample: JoystickSample, config: JoystickConfig) -> bool:
    """True when the stick is out of its dead zone (the user is giving input)."""
    return sample.deflection > config.dead_zone


def to_velocity(sample: JoystickSample, config: JoystickConfig) -> VelocityCommand:
    """The (v, omega) command a sample asks for. Backward deflection uses the (slower) reverse
    speed; a released stick is an exact stop."""
    f, t = apply_dead_zone(sample.forward, sample.turn, config.dead_zone)
    v = f * (config.max_forward_mps if f >= 0.0 else config.max_reverse_mps)
    return VelocityCommand(v, t * config.max_turn_radps)


def normalised(cmd: VelocityCommand, config: JoystickConfig) -> np.ndarray:
    """A velocity command as a dimensionless 2-vector (v / v_max, omega / omega_max), the space in
    which user and robot commands are compared and blended."""
    vmax = config.max_forward_mps if cmd.v_mps >= 0.0 else config.max_reverse_mps
    return np.array([cmd.v_mps / vmax, cmd.omega_radps / config.max_turn_radps])


def clip_velocity(cmd: VelocityCommand, config: JoystickConfig) -> VelocityCommand:
    """Limit a command to the drive profile's speeds."""
    return VelocityCommand(float(np.clip(cmd.v_mps, -config.max_reverse_mps, config.max_forward_mps)),
                           float(np.clip(cmd.omega_radps, -config.max_turn_radps, config.max_turn_radps)))


def unicycle_step(pose: Pose2D, cmd: VelocityCommand, dt_s: float) -> Pose2D:
    """Exact integration of constant (v, omega) over `dt_s` (a circular arc, or a line)."""
    v, w = cmd.v_mps, cmd.omega_radps
    if abs(w) < 1e-9:
        return Pose2D(pose.x_m + v * dt_s * math.cos(pose.yaw_rad), pose.y_m + v * dt_s * math.sin(pose.yaw_rad),
                      pose.yaw_rad)
    yaw1 = pose.yaw_rad + w * dt_s
    r = v / w
    return Pose2D(pose.x_m + r * (math.sin(yaw1) - math.sin(pose.yaw_rad)),
                  pose.y_m - r * (math.cos(yaw1) - math.cos(pose.yaw_rad)), yaw1)


def sample_times(duration_s: float, rate_hz: float, t0_s: float = 0.0) -> np.ndarray:
    """The sampling instants t0, t0 + 1/rate, ... strictly before t0 + duration (integer multiples,
    so long runs do not drift)."""
    if not (math.isfinite(duration_s) and duration_s >= 0.0 and math.isfinite(rate_hz) and rate_hz > 0.0):
        raise InputError(f"sample_times: need duration_s >= 0 and rate_hz > 0, got {duration_s}, {rate_hz}")
    n = int(math.ceil(duration_s * rate_hz - 1e-9))
    return t0_s + np.arange(n) / rate_hz


@dataclass(frozen=True)
class SwitchConfig:
    """Discrete switch interface: the deflection each command stands for, and which commands latch."""

    forward_level: float = param(0.6, gt=0.0, le=1.0, doc="forward deflection while forward is on")
    reverse_level: float = param(0.5, gt=0.0, le=1.0, doc="backward deflection while reverse is on")
    turn_level: float = param(0.5, gt=0.0, le=1.0, doc="sideways deflection while left or right is on")
    forward_mode: Literal["latching", "momentary"] = "latching"
    reverse_mode: Literal["latching", "momentary"] = "momentary"
    turn_mode: Literal["latching", "momentary"] = "momentary"

    def check(self):
        if self.forward_mode == "latching" and self.reverse_mode == "latching" and self.turn_mode == "latching":
            raise FieldProblem("turn_mode", "with every command latching the user cannot steer while moving; "
                                            "make turns momentary")


_OPPOSITE = {"forward": "reverse", "reverse": "forward", "left": "right", "right": "left"}


class SwitchInput:
    """A switch interface with its latch state. Call `sample(t_s, pressed)` at the joystick rate with
    the command held at that instant (None when nothing is pressed).

    Rules: `stop` clears every latch and reads as a released stick. A press (rising edge) of a
    latching command latches it; pressing it again releases the latch. Pressing the opposite of a
    latched command only releases that latch (it acts as a stop, so a sip that ends a latched
    forward run does not start reversing); it acts normally once pressed again. Momentary
    commands act only while held. Latched forward motion plus a held turn steers while driving,
    as sip-and-puff drivers do."""

    def __init__(self, config: SwitchConfig | None = None):
        self.config = config or SwitchConfig()
        self._latched: set[str] = set()
        self._previous: str | None = None
        self._spent = False  # the held command was used up releasing a latch

    def _mode(self, cmd: str) -> str:
        c = self.config
        return {"forward": c.forward_mode, "reverse": c.reverse_mode}.get(cmd, c.turn_mode)

    @property
    def latched(self) -> frozenset[str]:
        return frozenset(self._latched)

    def sample(self, t_s: float, pressed: str | None) -> JoystickSample:
        if pressed is not None and pressed not in SWITCH_COMMANDS:
            raise InputError(f"switch input: unknown command {pressed!r}; use one of {', '.join(SWITCH_COMMANDS)} or None")
        rising = pressed is not None and pressed != self._previous
        self._previous = pressed
        if pressed == "stop":
            self._latched.clear()
            return JoystickSample(t_s, 0.0, 0.0)
        if rising:
            self._spent = False
            if _OPPOSITE[pressed] in self._latched:
                self._latched.discard(_OPPOSITE[pressed])
                self._spent = True
            elif self._mode(pressed) == "latching":
                self._spent = True
                if pressed in self._latched:
                    self._latched.discard(pressed)
                else:
                    self._latched.add(pressed)
        on = set(self._latched)
        if pressed is not None and not self._spent and self._mode(pressed) == "momentary":
            on.add(pressed)
        c = self.config
        fwd = c.forward_level * ("forward" in on) - c.reverse_level * ("reverse" in on)
        turn = c.turn_level * (("left" in on) - ("right" in on))
        return JoystickSample(t_s, float(fwd), float(turn))
