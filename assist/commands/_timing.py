"""Wall-clock samples summarised for `dockassist bench` (not a bench stage itself: no `_bench_` prefix)."""

from __future__ import annotations

import statistics


def ms_summary(samples_s: list[float]) -> dict:
    """Median, min and max of `samples_s` (seconds) in milliseconds, and how many there were."""
    ms = [1e3 * s for s in samples_s]
    return {"median_ms": round(statistics.median(ms), 2), "min_ms": round(min(ms), 2), "max_ms": round(max(ms), 2),
            "n": len(ms)}
