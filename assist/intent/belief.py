"""Which docking location does the user want? A recursive Bayesian belief from joystick input.

Model (Javdani, Srinivasa & Bagnell 2015, "Shared Autonomy via Hindsight Optimization";
Dragan & Srinivasa 2013, "A Policy-Blending Formalism for Shared Control"): the goals are the
docking structures (tables, desks), each holding several docking locations (its targets). A
user who wants location k moves the chair so as to lower k's cost-to-go, noisily: a
Boltzmann-rational model p(u | k) ~ exp(-beta * (V_k(after u) - V_k(now))). Two beliefs are
kept, P(structure) and P(location | structure); their product is the flat posterior. A
structure's likelihood is its locations' likelihoods mixed by P(location | structure), the
exact marginal. (Javdani's cost of a multi-target goal, the minimum over its targets, was
tried first: it marks a table down as the chair drives past one of its places on the way to
another of its places.)

Each update takes the user's command (not the chair's actual motion, so assistance cannot
confirm itself), low-passed over `smoothing_s` so that noise and tremor average out before
the non-linear cost sees them, integrates it over a short look-ahead `horizon_s`, and turns
the change of cost into a log-likelihood *rate* (nats per second), so the belief evolves the
same at any sampling rate. Without input the belief relaxes geometrically toward the prior
(time constant `tau_idle_s`); with input it forgets more slowly (`tau_input_s`), which bounds
how long old evidence can hold out against a change of mind. Runaway confidence is guarded
twice: each location's evidence rate is capped (tempering), and nothing may fall more than
`max_log_odds` nats below the best at either level (a probability floor). Commitment needs a
margin and has hysteresis (see `Belief._commitment`). When perception's locations change
between frames the belief carries over by matching poses (see `Belief.with_candidates`).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from assist.intent.config import IntentConfig
from assist.intent.geometry import CostToGo, DockingTarget, Target, approach_cost, approach_guide, build_targets, match_targets
from assist.intent.joystick import JoystickConfig, JoystickSample, is_input, to_velocity, unicycle_step
from common.errors import InputError
from common.geometry import Pose2D


@dataclass(frozen=True)
class IntentModel:
    """Everything fixed over an episode: the config, the joystick mapping and the cost-to-go."""

    config: IntentConfig = field(default_factory=IntentConfig)
    joystick: JoystickConfig = field(default_factory=JoystickConfig)
    cost_to_go: CostToGo | None = None

    def targets_of(self, candidates: Sequence[DockingTarget]) -> tuple[Target, ...]:
        c = self.config
        return build_targets(candidates, c.edge_half_extent_m, c.match_distance_m, math.radians(c.match_heading_deg))

    def cost(self, pose: Pose2D, target: Target) -> float:
        if self.cost_to_go is None:
            c = self.config
            return approach_cost(pose, target, c.heading_weight_m, c.lookahead_m, c.corridor_m, c.clearance_m, c.side_factor,
                                 c.smooth_m)
        v = self.cost_to_go(pose, target)
        try:
            v = float(v)
        except (TypeError, ValueError):
            v = math.nan
        if not math.isfinite(v):
            raise InputError(f"cost_to_go returned {v!r} for the target at {target.location.as_tuple()}; it must be a finite number")
        return v


def _logsumexp(x: np.ndarray) -> float:
    m = float(x.max())
    return m + math.log(float(np.exp(x - m).sum()))


def _normalise(logp: np.ndarray) -> np.ndarray:
    return logp - _logsumexp(logp) if logp.size else logp


def _normalise_groups(logp: np.ndarray, group: np.ndarray, n_groups: int) -> np.ndarray:
    out = logp.copy()
    for g in range(n_groups):
        idx = group == g
        out[idx] = _normalise(out[idx])
    return out


def _floor(logp: np.ndarray, max_log_odds: float) -> np.ndarray:
    return np.maximum(logp, logp.max() - max_log_odds) if logp.size else logp


@dataclass(frozen=True, eq=False)
class Belief:
    """The belief after the updates so far. Immutable: `update` returns the next one."""

    model: IntentModel
    targets: tuple[Target, ...]
    structures: tuple[str, ...]
    group: np.ndarray              # location -> index into `structures`
    log_p_structure: np.ndarray    # log P(structure), normalised
    log_p_location: np.ndarray     # log P(location | its structure), normalised within each structure
    t_s: float = 0.0
    committed: int | None = None   # index into `targets`
    commit_serial: int = 0         # bumped whenever the committed location changes to a new one
    challenger: int | None = None
    challenger_since_s: float | None = None
    uninformed_since_s: float | None = None
    input_active: bool = False
    smoothed: tuple[float, float] = (0.0, 0.0)   # low-passed (forward, turn) the evidence is computed from

    # ----- views -----
    @property
    def posterior(self) -> np.ndarray:
        """Flat P(location) = P(structure) P(location | structure), in the order of `targets`."""
        if not self.targets:
            return np.zeros(0)
        return np.exp(self.log_p_structure[self.group] + self.log_p_location)

    @property
    def structure_posterior(self) -> dict[str, float]:
        return {s: float(math.exp(v)) for s, v in zip(self.structures, self.log_p_structure)}

    @property
    def location_given_structure(self) -> np.ndarray:
        return np.exp(self.log_p_location)

    @property
    def prior(self) -> np.ndarray:
        ls, ll = _log_prior(self.group, len(self.structures), self.model.config.prior)
        return np.exp(ls[self.group] + ll) if self.targets else np.zeros(0)

    @property
    def top(self) -> int | None:
        return int(np.argmax(self.posterior)) if self.targets else None

    @property
    def confidence(self) -> float:
        """Posterior probability of the committed location (0 when nothing is committed)."""
        return float(self.posterior[self.committed]) if self.committed is not None else 0.0

    @property
    def committed_target(self) -> Target | None:
        return self.targets[self.committed] if self.committed is not None else None

    def to_dict(self) -> dict:
        return {"t_s": self.t_s, "posterior": self.posterior.tolist(), "structures": self.structure_posterior,
                "committed": self.committed, "commit_serial": self.commit_serial, "confidence": self.confidence,
                "input_active": self.input_active}

    # ----- the recursion -----
    def update(self, pose: Pose2D, command: JoystickSample, dt_s: float,
               candidates: Sequence[DockingTarget] | None = None) -> "Belief":
        """The belief after the user's `command` at chair pose `pose` for `dt_s` seconds. Pass the
        current `candidates` whenever perception has produced new ones (None keeps the old)."""
        if not isinstance(pose, Pose2D):
            raise InputError(f"belief update: pose must be a Pose2D, got {type(pose).__name__}")
        if not isinstance(command, JoystickSample):
            raise InputError(f"belief update: command must be a JoystickSample, got {type(command).__name__}")
        if isinstance(dt_s, bool) or not isinstance(dt_s, (int, float)) or not math.isfinite(dt_s) or dt_s <= 0:
            raise InputError(f"belief update: dt_s must be a positive number of seconds, got {dt_s!r}")
        b = self if candidates is None else self.with_candidates(candidates)
        cfg, n_g = b.model.config, len(b.structures)
        ls, ll = b.log_p_structure.copy(), b.log_p_location.copy()
        active = is_input(command, b.model.joystick)
        # Evidence comes from the low-passed stick: intent changes more slowly than a hand's noise
        # and tremor, and averaging first keeps their jitter from biasing the likelihood (the
        # cost-to-go is not linear in the command). A released stick empties the filter.
        k = 1.0 - math.exp(-dt_s / cfg.smoothing_s) if cfg.smoothing_s > 0 else 1.0
        smooth = (b.smoothed[0] + k * (command.forward - b.smoothed[0]), b.smoothed[1] + k * (command.turn - b.smoothed[1]))
        smooth = smooth if active else (0.0, 0.0)
        if active and b.targets:
            step = b._evidence_rates(pose, JoystickSample(command.t_s, *smooth)) * dt_s
            # A structure's likelihood is its locations' mixed by P(location | structure).
            for g in range(n_g):
                idx = b.group == g
                ls[g] += _logsumexp(ll[idx] + step[idx])
            ll += step
        lam = math.exp(-dt_s / (cfg.tau_input_s if active else cfg.tau_idle_s))
        prior_s, prior_l = _log_prior(b.group, n_g, cfg.prior)
        ls = _floor(_normalise(lam * ls + (1 - lam) * prior_s), cfg.max_log_odds)
        ll = lam * ll + (1 - lam) * prior_l
        for g in range(n_g):
            idx = b.group == g
            ll[idx] = _floor(_normalise(ll[idx]), cfg.max_log_odds)
        nxt = dataclasses.replace(b, log_p_structure=_normalise(ls), log_p_location=_normalise_groups(ll, b.group, n_g),
                                  t_s=b.t_s + dt_s, input_active=active, smoothed=smooth)
        return nxt._commitment()

    def _evidence_rates(self, pose: Pose2D, command: JoystickSample) -> np.ndarray:
        """Log-likelihood rate (nats/s) of the user's command under each location."""
        cfg, m = self.model.config, self.model
        ahead = unicycle_step(pose, to_velocity(command, m.joystick), cfg.horizon_s)
        v0 = np.array([m.cost(pose, t) for t in self.targets])
        v1 = np.array([m.cost(ahead, t) for t in self.targets])
        cap = cfg.max_evidence_nats_per_s
        rate = -cfg.beta_per_m * (v1 - v0) / cfg.horizon_s
        if cfg.turn_toward_nats_per_s > 0:
            rate = rate + self._turn_rates(pose, command)
        return np.clip(rate, -cap, cap)

    def _turn_rates(self, pose: Pose2D, command: JoystickSample) -> np.ndarray:
        """Log-likelihood rate (nats/s, up to a common shift) of the command's turn under each
        location: the turn times the turn toward the location, clip(gain * heading error). Unlike
        the progress on the cost-to-go it needs no motion first, so a turn toward a location is
        evidence for it at once. The heading error is the one the default cost steers by."""
        cfg, js = self.model.config, self.model.joystick
        err = np.array([approach_guide(pose, t, cfg.lookahead_m, cfg.corridor_m, cfg.clearance_m, cfg.heading_weight_m,
                                       cfg.side_factor, cfg.smooth_m)[1] for t in self.targets])
        turn = float(command.turn)
        # The user turns on what they saw a reaction time ago: the error then, before the turn since.
        toward = np.clip(cfg.turn_gain_per_rad * (err + turn * js.max_turn_radps * cfg.turn_lag_s), -1.0, 1.0)
        r = cfg.turn_toward_nats_per_s * turn * toward
        return r - r.mean()

    def _commitment(self) -> "Belief":
        """Commit when the top location has `commit_prob` and leads the second by `commit_margin`
        for `commit_dwell_s`.
        Switch only when a challenger leads the committed location by the larger `switch_margin`
        for `switch_dwell_s` (hysteresis). Drop the commitment once the belief has carried no
        information (within `release_margin` of the prior everywhere) for `release_dwell_s`."""
        cfg, p, t = self.model.config, self.posterior, self.t_s
        if p.size == 0:
            return dataclasses.replace(self, committed=None, challenger=None, challenger_since_s=None)
        order = np.argsort(-p, kind="stable")
        top, p1 = int(order[0]), float(p[order[0]])
        p2 = float(p[order[1]]) if p.size > 1 else 0.0
        committed, serial, challenger, since = self.committed, self.commit_serial, self.challenger, self.challenger_since_s
        uninformed = self.uninformed_since_s
        if committed is None:
            leads = p1 >= cfg.commit_prob and p1 - p2 >= cfg.commit_margin
            committed, serial, challenger, since = _dwell(leads, top, t, cfg.commit_dwell_s, committed, serial,
                                                          challenger, since)
        else:
            leads = top != committed and p1 >= cfg.commit_prob and p1 - float(p[committed]) >= cfg.switch_margin
            committed, serial, challenger, since = _dwell(leads, top, t, cfg.switch_dwell_s, committed, serial,
                                                          challenger, since)
            if p.size > 1 and float(np.abs(p - self.prior).max()) < cfg.release_margin:
                uninformed = t if uninformed is None else uninformed
                if t - uninformed >= cfg.release_dwell_s - 1e-9:
                    committed, challenger, since = None, None, None
            else:
                uninformed = None
        if committed is None:
            uninformed = None
        return dataclasses.replace(self, committed=committed, commit_serial=serial, challenger=challenger,
                                   challenger_since_s=since, uninformed_since_s=uninformed)

    # ----- carry-over -----
    def with_candidates(self, candidates: Sequence[DockingTarget]) -> "Belief":
        """The same belief over a new set of locations: matched ones keep their probability, new
        ones get their prior, vanished ones are dropped and the mass renormalised."""
        new = self.model.targets_of(candidates)
        if new == self.targets:
            return self
        cfg = self.model.config
        fresh = _empty(self.model, new, self.t_s)
        match = match_targets(self.targets, new, cfg.match_distance_m, math.radians(cfg.match_heading_deg),
                              cfg.match_along_edge_m)
        old_p, prior_new = self.posterior, fresh.prior
        flat = np.array([old_p[i] if i is not None else prior_new[j] for j, i in enumerate(match)])
        if flat.size == 0:
            return fresh
        flat = flat / flat.sum()
        n_g = len(fresh.structures)
        mass = np.array([flat[fresh.group == g].sum() for g in range(n_g)])
        ls = _floor(_normalise(np.log(mass)), cfg.max_log_odds)
        ll = np.log(flat) - np.log(mass)[fresh.group]
        for g in range(n_g):
            idx = fresh.group == g
            ll[idx] = _floor(_normalise(ll[idx]), cfg.max_log_odds)
        remap = {i: j for j, i in enumerate(match) if i is not None}
        committed = remap.get(self.committed) if self.committed is not None else None
        challenger = remap.get(self.challenger) if self.challenger is not None else None
        return dataclasses.replace(
            fresh, log_p_structure=_normalise(ls), log_p_location=_normalise_groups(ll, fresh.group, n_g),
            committed=committed, commit_serial=self.commit_serial, challenger=challenger,
            challenger_since_s=self.challenger_since_s if challenger is not None else None,
            uninformed_since_s=self.uninformed_since_s if committed is not None else None,
            input_active=self.input_active, smoothed=self.smoothed)


def _log_prior(group: np.ndarray, n_groups: int, prior: str) -> tuple[np.ndarray, np.ndarray]:
    """log P(structure) and log P(location | structure) of the prior: uniform over locations, or
    uniform over structures; uniform over the locations of a structure either way."""
    counts = np.bincount(group, minlength=n_groups).astype(float) if group.size else np.zeros(n_groups)
    ps = counts / counts.sum() if prior == "locations" and counts.sum() > 0 else np.full(n_groups, 1.0 / max(n_groups, 1))
    return np.log(ps), -np.log(counts[group]) if group.size else np.zeros(0)


def _empty(model: IntentModel, targets: tuple[Target, ...], t_s: float) -> Belief:
    structures = tuple(dict.fromkeys(t.structure_id for t in targets))
    group = np.array([structures.index(t.structure_id) for t in targets], dtype=int)
    ls, ll = _log_prior(group, len(structures), model.config.prior)
    return Belief(model, targets, structures, group, ls, ll, t_s=t_s)


def initial_belief(candidates: Sequence[DockingTarget], config: IntentConfig | None = None,
                   joystick: JoystickConfig | None = None, cost_to_go: CostToGo | None = None) -> Belief:
    """The prior belief over `candidates`. `cost_to_go(pose, target) -> float` (metres-like) replaces
    the default `approach_cost`, e.g. with a Reeds-Shepp distance to `target.staging_pose`."""
    model = IntentModel(config or IntentConfig(), joystick or JoystickConfig(), cost_to_go)
    targets = model.targets_of(candidates)
    return _empty(model, targets, 0.0)._commitment()


def _dwell(leads: bool, top: int, t_s: float, dwell_s: float, committed, serial: int, challenger, since):
    """One step of a challenger's dwell: while `top` leads it is the challenger (timed from when it
    first led), and after `dwell_s` of leading it becomes the commitment; when it stops leading the
    dwell is reset. Returns (committed, serial, challenger, since)."""
    if not leads:
        return committed, serial, None, None
    if challenger != top:
        challenger, since = top, t_s
    if t_s - since >= dwell_s - 1e-9:
        return top, serial + 1, None, None
    return committed, serial, challenger, since

