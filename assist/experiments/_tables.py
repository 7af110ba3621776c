"""Columns and summaries the experiments share: the name of each contact of an episode, and the
statistics of a column of numbers."""

from __future__ import annotations

import numpy as np

_STATS = {"median": np.median, "p90": lambda a: np.percentile(a, 90), "p95": lambda a: np.percentile(a, 95),
          "max": np.max, "mean": np.mean}


def contact_names(collisions) -> list[str]:
    """Each contact as "chair part>owner:part" (sim.world.Contact), in the order they happened."""
    return [f"{c.chair_part}>{c.other_owner}:{c.other_part}" for c in collisions]


def stats(values, *which: str, count: bool = True) -> dict:
    """{median, p90, p95, max, mean as asked} of the values that are not None (each None when there are
    none), and with `count` how many there were ("n")."""
    v = np.array([x for x in values if x is not None], float)
    out = {k: (float(_STATS[k](v)) if v.size else None) for k in which}
    return out | {"n": int(v.size)} if count else out
