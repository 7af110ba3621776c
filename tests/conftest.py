"""Hypothesis profiles. `HYPOTHESIS_PROFILE=fuzz` runs the fuzz tests (tests/perception/test_fuzz_*.py
and the scene-YAML fuzz in tests/sim/test_scene.py) with FUZZ_EXAMPLES inputs each, 25,000 in all;
without it each draws a few dozen, so that the suite stays fast. Other tests keep their own settings."""

from __future__ import annotations

import os

from hypothesis import HealthCheck, settings

FUZZ = os.environ.get("HYPOTHESIS_PROFILE") == "fuzz"
# Five fuzz tests x 5,000 = 25,000 inputs (issue #16 asks for at least 20,000).
FUZZ_EXAMPLES = 5000
# Fuzz inputs are built large on purpose (whole files, arrays of thousands of points).
_SLOW_OK = [HealthCheck.too_slow, HealthCheck.data_too_large, HealthCheck.filter_too_much]

settings.register_profile("fuzz", max_examples=FUZZ_EXAMPLES, deadline=None, suppress_health_check=_SLOW_OK)
if FUZZ:
    settings.load_profile("fuzz")


def fuzz_settings(examples: int) -> settings:
    """A fuzz test's settings: `examples` inputs in the ordinary run, FUZZ_EXAMPLES under the fuzz
    profile. No deadline: each test states and asserts its own time bound per input."""
    return settings(max_examples=FUZZ_EXAMPLES if FUZZ else examples, deadline=None, suppress_health_check=_SLOW_OK)


# The slowest input each fuzz test met (test name -> seconds), printed at the end of a fuzz run.
SLOWEST: dict[str, float] = {}


def record_time(test: str, seconds: float) -> None:
    SLOWEST[test] = max(SLOWEST.get(test, 0.0), seconds)


def pytest_terminal_summary(terminalreporter):
    import sys
    # Test modules import this file as tests.conftest, pytest loads it as a conftest: two copies.
    slowest = getattr(sys.modules.get("tests.conftest"), "SLOWEST", SLOWEST)
    if FUZZ and slowest:
        terminalreporter.section("slowest fuzz input per test")
        for test, seconds in sorted(slowest.items()):
            terminalreporter.write_line(f"{test}: {seconds * 1000:.0f} ms")
