"""Shared fixtures: the Simulation-1 runs are cheap in C++ (a few ms), the reference runs are not (~0.5 s)."""

import os
import signal
import subprocess
from typing import Any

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


@pytest.fixture
def interruptible_popen():
    """``subprocess.Popen`` for a child that is to be sent Ctrl-C (SIGINT), killed at teardown if still running.

    The child starts with SIGINT at its default disposition: a test runner started in the background (``&`` in
    a non-interactive shell, ``nohup``) passes SIGINT on ignored, and a Python started so installs no
    KeyboardInterrupt handler and never sees the signal.
    """
    started: list[subprocess.Popen[str]] = []

    def popen(args: list[str], **kwargs: Any) -> subprocess.Popen[str]:
        p = subprocess.Popen(args, preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL), text=True,
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, **kwargs)
        started.append(p)
        return p

    yield popen
    for p in started:
        if p.poll() is None:
            p.kill()
        p.communicate()
