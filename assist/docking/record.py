"""What a docking loop hands back: a record of what happened, in the chair's own terms (odometry
frame, its own log and timings), with a ground-truth channel beside it.

The ground-truth channel (`Track.true`, and every `*_o2w`, the odometry-to-world transform at the
instant something was fixed) is filled only when the loop is given a truth probe, as the simulator
gives one; on a real chair it stays empty. The control code never reads it: metrics against the
ground truth are computed from a record by assist/evaluation.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from assist.docking.candidate import Candidate
from common.geometry import Pose2D


@dataclass
class Track:
    """What happened, sampled at the record rate: true and estimated poses, commands, phases."""

    t_s: list = field(default_factory=list)
    true: list = field(default_factory=list)      # (x, y, yaw), ground-truth channel
    odom: list = field(default_factory=list)
    cmd: list = field(default_factory=list)       # (v, omega)
    phase: list = field(default_factory=list)
    contacts: list = field(default_factory=list)  # sim Contact, first time per (chair part, other)
    _seen_pairs: set = field(default_factory=set)
    planned: list = field(default_factory=list)   # (phase, poses (N,3) in the odometry frame)
    # One per `planned`: (sim time, odometry-to-world transform or None) when the plan was made, to draw it in the world.
    planned_at: list = field(default_factory=list)

    def add_contacts(self, contacts) -> None:
        for c in contacts:
            key = (c.chair_part, c.other_owner, c.other_part)
            if key not in self._seen_pairs:
                self._seen_pairs.add(key)
                self.contacts.append(c)



@dataclass(frozen=True)
class EpisodeRecord:
    """One autonomous docking episode as it happened."""

    outcome: str                       # assist.docking.episode.Outcome value
    reason: str
    chosen: Candidate | None           # the location driven to (odometry frame), after any refinement
    chosen_o2w: Pose2D | None          # ground-truth channel: odometry-to-world when it was chosen or refined
    candidates: tuple = ()             # what the first perception offered (odometry frame)
    candidates_o2w: Pose2D | None = None
    replans: int = 0
    tries: int = 0
    log: tuple = ()                    # (sim time, state, note)
    perception_ms: tuple = ()
    planning_ms: tuple = ()
    plans: tuple = ()                  # DockingPlan summaries
    duration_s: float = 0.0            # simulated
    wall_s: float = 0.0
    final_true: Pose2D | None = None   # ground-truth channel: the true pose at the end
    track: Track = field(default_factory=Track, repr=False, compare=False)
