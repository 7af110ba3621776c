"""What a shared-control loop hands back: what the chair sensed, believed, committed to and did, in
its own odometry frame, with the ground-truth channel (`*_o2w`: the odometry-to-world transform
at that instant; None on a chair without a truth probe) that assist/evaluation/shared_metrics.py
needs to name the true seats."""

from __future__ import annotations

from dataclasses import dataclass, field

from assist.docking.record import Track
from common.geometry import Pose2D


@dataclass(frozen=True)
class BeliefSample:
    """The belief every 0.1 s: its targets' locations, which one is committed and which is on top."""

    t_s: float
    locations: tuple                 # Pose2D per target (odometry frame)
    committed: int | None
    top: int | None
    posterior: tuple                 # per target, rounded to 1e-4
    o2w: Pose2D | None = None


@dataclass(frozen=True)
class Commitment:
    t_s: float
    location: Pose2D                 # the committed target (odometry frame)
    o2w: Pose2D | None = None


@dataclass(frozen=True)
class SharedRecord:
    outcome: str                     # stopped (the user is done and the chair at rest), timeout, no_location, sensor_fault
    assisted: bool
    start_locations: tuple = ()      # the usable locations of the first look (Candidate, odometry frame)
    start_o2w: Pose2D | None = None
    commitments: tuple = ()          # Commitment, in order
    belief: tuple = ()               # BeliefSample, in order
    first_input_s: float | None = None
    input_effort: float = 0.0        # integral of the normalised stick deflection (s)
    input_time_s: float = 0.0        # time with the stick out of its dead zone
    limited_s: float = 0.0           # time the safety filter slowed or stopped the blended command
    plans: int = 0
    aim: Pose2D | None = None        # with assistance: the location the last plan went to (odometry frame)
    final_odom: Pose2D | None = None
    final_true: Pose2D | None = None  # ground-truth channel
    duration_s: float = 0.0
    wall_s: float = 0.0
    track: Track = field(default_factory=Track, repr=False, compare=False)
