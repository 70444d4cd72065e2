"""Shared fixtures: the Simulation-1 runs are cheap in C++ (a few ms), the reference runs are not (~0.5 s)."""

import os

import pytest
import quadform
from hypothesis import settings

# The property tests draw the same examples on every run (CI must not pass or fail by luck); set
# QUADFORM_HYPOTHESIS=explore to draw new ones, as a hostile tester would.
settings.register_profile("fixed", derandomize=True)
settings.register_profile("explore", derandomize=False)
settings.load_profile(os.environ.get("QUADFORM_HYPOTHESIS", "fixed"))


@pytest.fixture(scope="session")
def sim1():
    """The four Simulation-1 runs: (preset, eso) -> TrackingResult."""
    return {(p, e): quadform.run_tracking(p, eso=e) for p in ("paper", "tuned") for e in (True, False)}
