"""Docking candidates with known geometry, shared by the intent, users and shared-control tests."""

from dataclasses import dataclass

from common.geometry import Pose2D


@dataclass(frozen=True)
class Cand:
    location: Pose2D
    staging_pose: Pose2D
    structure_id: str
    free_stretch: tuple = ()
    edge_span_m: tuple = ()


def cand(x, y, yaw, sid, free_stretch=(), edge_span_m=()):
    """A location at (x, y) heading `yaw`, its staging pose 0.97 m back on the approach line;
    `free_stretch`: its edge's free box-centre segments in its frame, `edge_span_m`: how far its
    top reaches along the edge (assist/docking/sensing.py)."""
    loc = Pose2D(x, y, yaw)
    return Cand(loc, loc.advanced(-0.97), sid, tuple(free_stretch), tuple(edge_span_m))
