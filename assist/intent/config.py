"""Config of intent inference and shared control, and `config/intent.yaml` that holds them.

The file has four sections: `joystick` (dead zone, drive profile, rate), `switch` (discrete
interface), `belief` (the intent model) and `shared_control` (the blend). Each number is
justified in the YAML file's comments.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Literal

from assist.intent.joystick import JoystickConfig, SwitchConfig
from common.config import FieldProblem, load, load_stage, param


@dataclass(frozen=True)
class IntentConfig:
    """Belief model, its guards, commitment and carry-over. Justified in config/intent.yaml."""

    beta_per_m: float = param(4.5, gt=0.0, le=100.0, doc="Boltzmann rationality: nats of evidence per metre of cost change")
    smoothing_s: float = param(0.3, ge=0.0, le=5.0, doc="time constant of the low-pass on the stick before evidence (0: off)")
    horizon_s: float = param(0.5, gt=0.0, le=5.0, doc="look-ahead over which a command's effect on the cost is measured")
    heading_weight_m: float = param(0.7, ge=0.0, le=10.0, doc="default cost: metres per unit of (1 - cos heading error)")
    lookahead_m: float = param(0.5, gt=0.0, le=5.0, doc="default cost: pure-pursuit carrot distance")
    corridor_m: float = param(0.3, gt=0.0, le=5.0, doc="default cost: offsets from the approach line up to this cost plain distance")
    side_factor: float = param(3.0, ge=1.0, le=20.0, doc="default cost: weight of offsets off the approach line beyond the corridor")
    smooth_m: float = param(0.1, ge=0.0, le=1.0, doc="default cost: offsets from the approach line are rounded off over this")
    clearance_m: float = param(0.35, ge=0.0, le=2.0, doc="default cost: how far routes keep from the ends of a table edge")
    edge_half_extent_m: float = param(0.381, gt=0.0, le=5.0, doc="known table edge to each side of a location (half the box)")
    turn_toward_nats_per_s: float = param(2.5, ge=0.0, le=100.0, doc="turn evidence: nats per second a full turn of "
                                          "the stick toward a location's bearing gives it (0: off)")
    turn_gain_per_rad: float = param(1.5, gt=0.0, le=20.0, doc="turn evidence: turn deflection toward a location per "
                                     "radian of heading error, saturating at full deflection")
    turn_lag_s: float = param(0.15, ge=0.0, le=2.0, doc="turn evidence: the user's reaction lag; the heading error is "
                                "taken this long back along the current turn")
    max_evidence_nats_per_s: float = param(4.0, gt=0.0, doc="cap on any goal's log-likelihood rate (tempering)")
    max_log_odds: float = param(4.0, gt=0.0, le=20.0, doc="floor: no location below the best by more than this (nats)")
    tau_idle_s: float = param(4.0, gt=0.0, doc="relaxation time constant toward the prior while there is no input")
    tau_input_s: float = param(6.0, gt=0.0, doc="forgetting time constant while the user gives input")
    prior: Literal["locations", "structures"] = "locations"
    commit_prob: float = param(0.5, gt=0.0, le=1.0, doc="top location's probability needed to commit")
    commit_margin: float = param(0.25, gt=0.0, le=1.0, doc="top minus second needed to commit")
    commit_dwell_s: float = param(1.5, ge=0.0, doc="how long the top must meet both before the commitment is made")
    switch_margin: float = param(0.4, gt=0.0, le=1.0, doc="lead a challenger needs over the committed location")
    switch_dwell_s: float = param(0.2, ge=0.0, doc="how long the challenger must hold that lead")
    release_margin: float = param(0.05, gt=0.0, le=1.0, doc="belief within this of the prior everywhere counts as no information")
    release_dwell_s: float = param(2.0, ge=0.0, doc="how long without information before the commitment is dropped")
    match_distance_m: float = param(0.30, gt=0.0, doc="carry-over gate: location moved at most this far between frames")
    match_heading_deg: float = param(20.0, gt=0.0, le=180.0, doc="carry-over gate: approach heading turned at most this much")
    match_along_edge_m: float = param(0.30, gt=0.0, le=5.0, doc="carry-over gate: a location slid at most this far "
                                      "along its table edge (the gate across the edge stays match_distance_m)")

    def check(self):
        if self.switch_margin <= self.commit_margin:
            raise FieldProblem("switch_margin", "must exceed commit_margin, or commitment flips back and forth")
        if self.release_margin >= self.commit_margin:
            raise FieldProblem("release_margin", "must be below commit_margin")


@dataclass(frozen=True)
class SharedControlConfig:
    """Policy blending u = (1 - alpha) u_user + alpha u_robot, with alpha rising with confidence."""

    mode: Literal["off", "blend", "confirm"] = "blend"
    alpha_max: float = param(0.7, ge=0.0, le=1.0, doc="largest share the robot's command ever gets")
    confidence_low: float = param(0.6, ge=0.0, lt=1.0, doc="alpha is 0 at or below this confidence")
    confidence_high: float = param(0.9, gt=0.0, le=1.0, doc="alpha reaches alpha_max at this confidence")
    confirm_forward: float = param(0.5, gt=0.0, le=1.0, doc="forward deflection that confirms (confirm mode)")
    confirm_hold_s: float = param(1.0, ge=0.0, doc="how long the confirming push must be held")
    cancel_cosine: float = param(-0.5, ge=-1.0, le=1.0, doc="user and robot commands this opposed cancel...")
    cancel_deflection: float = param(0.5, gt=0.0, le=1.5, doc="...when the user's command is at least this strong")
    pause_cosine: float = param(0.0, ge=-1.0, le=1.0, doc="a command this far off the robot's, as strong, pauses "
                                "the blend for that step (the user alone drives)")
    forward_is_consent: bool = True
    resume_cosine: float = param(0.5, ge=-1.0, le=1.0, doc="blend mode: agreement that resumes after a cancel...")
    resume_hold_s: float = param(0.5, ge=0.0, doc="...when held this long")

    def check(self):
        if self.confidence_high <= self.confidence_low:
            raise FieldProblem("confidence_high", "must exceed confidence_low")
        if self.resume_cosine <= self.cancel_cosine:
            raise FieldProblem("resume_cosine", "must exceed cancel_cosine")
        if self.pause_cosine < self.cancel_cosine:
            raise FieldProblem("pause_cosine", "must not be below cancel_cosine (a pause is the milder response)")


@dataclass(frozen=True)
class IntentStageConfig:
    """Everything in config/intent.yaml."""

    joystick: JoystickConfig = param(default_factory=JoystickConfig)
    switch: SwitchConfig = param(default_factory=SwitchConfig)
    belief: IntentConfig = param(default_factory=IntentConfig)
    shared_control: SharedControlConfig = param(default_factory=SharedControlConfig)


def load_intent_config(path: str | Path | None = None) -> IntentStageConfig:
    """config/intent.yaml (or `path`), validated; defaults where the file says nothing."""
    return load(IntentStageConfig, path) if path is not None else load_stage(IntentStageConfig, "intent")
