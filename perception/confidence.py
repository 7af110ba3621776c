"""How much to trust a docking location: the product of three fractions, each in [0, 1].

- observed fraction: how much of the box volume camera rays actually reached (seen empty);
- edge support: how much of the edge under the box was confirmed as a real, seen edge;
- plane quality: how flat the top's points are around its fitted plane (noise at range, or a
  plane that is not one surface), 1 / (1 + (rms / plane_rms_scale_m)^2).
A product, because any one of them near zero means the location cannot be trusted. A location
whose ADA clear floor space was seen blocked gets 0 whatever its knee space: the chair cannot stand
in front of it (it is still reported, with floor_clear false, when `floor_blocked: keep`).
"""

from __future__ import annotations


def plane_quality(rms_m: float, scale_m: float) -> float:
    return 1.0 / (1.0 + (rms_m / scale_m) ** 2)


def confidence(observed_fraction: float, edge_support: float, quality: float, floor_clear: bool | None = None) -> float:
    if floor_clear is False:
        return 0.0
    value = observed_fraction * edge_support * quality
    return float(min(1.0, max(0.0, value)))
