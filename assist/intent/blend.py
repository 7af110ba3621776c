"""Shared control: blend the user's joystick command with the robot's by confidence.

Policy blending (Dragan & Srinivasa 2013, "A Policy-Blending Formalism for Shared Control"):
u = (1 - alpha) u_user + alpha u_robot, in velocity space, with alpha = 0 while no location
is committed or its posterior is at most `confidence_low` (assist only when one goal clearly
leads), rising linearly to `alpha_max` at `confidence_high`.

The user keeps control:
- a released stick (or a switch `stop`) stops the chair, whatever the robot wants;
- a strong command against the robot's (cosine below `cancel_cosine` with deflection at least
  `cancel_deflection`, both in the normalised command space of `assist.intent.joystick.normalised`)
  cancels the assistance in that very step; it resumes only after the user agrees with the
  robot again for `resume_hold_s` (blend mode) or confirms again (confirm mode), or when the
  belief commits to another location;
- a strong command across the robot's (cosine below `pause_cosine`, at least `cancel_deflection`)
  pauses the blend for that step: the user alone drives while turning away from the robot's
  course, and the blend returns with agreement, without a resume hold;
- in `confirm` mode nothing is blended until the user confirms the committed location with a
  forward push of at least `confirm_forward` held for `confirm_hold_s` (a latched forward on a
  switch interface does the same);
- a forward push is consent: while the robot's plan reverses (a Reeds-Shepp manoeuvre), a
  forward push counts as driving that reverse (`forward_is_consent`), so holding the stick
  forward through a three-point turn neither cancels the assistance nor stalls the blend;
- `off` mode passes the user's command through (the unassisted baseline).

Call `blend(u_user, u_robot, belief, state)` once per control step; it returns the command and
the next state. `state` starts as `BlendState(config)`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from assist.intent.belief import Belief
from assist.intent.config import SharedControlConfig
from assist.intent.joystick import (STOP, JoystickConfig, JoystickSample, VelocityCommand, clip_velocity, is_input,
                             normalised, to_velocity)
from common.errors import InputError

Phase = Literal["manual", "waiting", "assisting", "cancelled"]


@dataclass(frozen=True)
class BlendState:
    """Where the arbitration stands. `serial` is the belief's `commit_serial` it refers to."""

    config: SharedControlConfig = field(default_factory=SharedControlConfig)
    phase: Phase = "manual"
    alpha: float = 0.0
    serial: int = -1
    hold_since_s: float | None = None   # start of the current confirming / agreeing hold
    reason: str = "no committed location"

    def to_dict(self) -> dict:
        return {"phase": self.phase, "alpha": self.alpha, "reason": self.reason}


def alpha_of(confidence: float, config: SharedControlConfig) -> float:
    """0 at or below `confidence_low`, linear up to `alpha_max` at `confidence_high`."""
    x = (confidence - config.confidence_low) / (config.confidence_high - config.confidence_low)
    return config.alpha_max * float(np.clip(x, 0.0, 1.0))


def agreement(u_user: VelocityCommand, u_robot: VelocityCommand, joystick: JoystickConfig) -> tuple[float, float]:
    """(cosine between the two commands, magnitude of the user's) in normalised command space.
    The cosine is 1 when the robot's command is a stop (nothing to disagree with)."""
    a, b = normalised(u_user, joystick), normalised(u_robot, joystick)
    na, nb = float(np.hypot(*a)), float(np.hypot(*b))
    if na < 1e-9 or nb < 1e-9:
        return 1.0, na
    return float(a @ b / (na * nb)), na


def _held(since: float | None, t_s: float, ok: bool) -> float | None:
    return (t_s if since is None else since) if ok else None


def blend(u_user: JoystickSample, u_robot: VelocityCommand | None, belief: Belief,
          state: BlendState) -> tuple[VelocityCommand, BlendState]:
    """The command to drive with, and the next arbitration state. `u_robot` is the autonomous
    controller's command toward the belief's committed location (None when there is no plan)."""
    if not isinstance(u_user, JoystickSample):
        raise InputError(f"blend: u_user must be a JoystickSample, got {type(u_user).__name__}")
    if u_robot is not None and not isinstance(u_robot, VelocityCommand):
        raise InputError(f"blend: u_robot must be a VelocityCommand or None, got {type(u_robot).__name__}")
    cfg, jc, t = state.config, belief.model.joystick, u_user.t_s
    v_user = to_velocity(u_user, jc)
    rep = dataclasses.replace

    if cfg.mode == "off" or belief.committed is None:
        why = "shared control is off" if cfg.mode == "off" else "no committed location"
        return v_user, rep(state, phase="manual", alpha=0.0, serial=belief.commit_serial, hold_since_s=None, reason=why)
    if belief.commit_serial != state.serial:   # a new commitment starts afresh
        state = rep(state, phase="waiting" if cfg.mode == "confirm" else "assisting", serial=belief.commit_serial,
                    hold_since_s=None, reason="committed to a new location")
    if not is_input(u_user, jc):
        # The user has the last word: a released stick stops the chair. Holds are broken.
        return STOP, rep(state, alpha=0.0, hold_since_s=None, reason="no user input: stop")
    if u_robot is None:
        return v_user, rep(state, alpha=0.0, reason="no robot command")

    if cfg.forward_is_consent and u_robot.v_mps < 0.0 < v_user.v_mps:
        # A forward push means "go on": while the plan reverses (a manoeuvre the user did not
        # choose), the push drives the reverse instead of fighting it.
        v_user = VelocityCommand(-v_user.v_mps * jc.max_reverse_mps / jc.max_forward_mps, v_user.omega_radps)
    cosine, strength = agreement(v_user, u_robot, jc)
    if state.phase == "assisting" and strength >= cfg.cancel_deflection and cosine < cfg.cancel_cosine:
        return to_velocity(u_user, jc), rep(state, phase="cancelled", alpha=0.0, hold_since_s=None,
                           reason=f"user input against the assistance (cosine {cosine:.2f}): cancelled")
    if state.phase in ("waiting", "cancelled"):
        if cfg.mode == "confirm":
            since = _held(state.hold_since_s, t, u_user.forward >= cfg.confirm_forward)
            done = since is not None and t - since >= cfg.confirm_hold_s - 1e-9
        else:
            since = _held(state.hold_since_s, t, cosine >= cfg.resume_cosine)
            done = since is not None and t - since >= cfg.resume_hold_s - 1e-9
        if not done:
            return to_velocity(u_user, jc), rep(state, alpha=0.0, hold_since_s=since,
                               reason="waiting for confirmation" if state.phase == "waiting" else "cancelled by the user")
        state = rep(state, phase="assisting", hold_since_s=None)

    if strength >= cfg.cancel_deflection and cosine < cfg.pause_cosine:
        # Strong input across the robot's (turning away from where it is going): the user drives
        # alone for as long as they do, without the robot's share holding them to the old course.
        return to_velocity(u_user, jc), rep(state, alpha=0.0,
                           reason=f"user input across the assistance (cosine {cosine:.2f}): paused")
    alpha = alpha_of(belief.confidence, cfg)
    u = VelocityCommand((1 - alpha) * v_user.v_mps + alpha * u_robot.v_mps,
                        (1 - alpha) * v_user.omega_radps + alpha * u_robot.omega_radps)
    reason = (f"assisting (confidence {belief.confidence:.2f})" if alpha > 0
              else f"confidence {belief.confidence:.2f} too low to assist")
    return clip_velocity(u, jc), rep(state, alpha=alpha, reason=reason)
