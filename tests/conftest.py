"""Shared fixtures: the Simulation-1 runs are cheap in C++ (a few ms), the reference runs are not (~0.5 s)."""

import pytest

import quadform


@pytest.fixture(scope="session")
def sim1():
    """The four Simulation-1 runs: (preset, eso) -> TrackingResult."""
    return {(p, e): quadform.run_tracking(p, eso=e) for p in ("paper", "tuned") for e in (True, False)}
