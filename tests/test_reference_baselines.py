"""Tests of the baseline controllers of the NumPy reference (docs/algorithm.md section 7).

``control.kind`` selects each vehicle's tracking controller: "adrc" (section 3, the default), "ladrc" (Gao's
linear ADRC, python/quadform/reference/ladrc.py) or "pid" (a PX4-style cascade, pid.py).  These tests pin that
"adrc" is unchanged bit for bit (SHA-256 digests of short runs, captured before the dispatch was added), and that
each baseline flies, estimates, holds its integrators and refuses a scenario that lacks its section.  The
reference is slow Python: every run here is short.
"""

import hashlib
import json
from pathlib import Path

import numpy as np
import pytest

from quadform.reference import load_scenario, simulate_formation, simulate_tracking

PRESETS = Path(__file__).resolve().parents[1] / "python" / "quadform" / "presets"
PIN = Path(__file__).parent / "data" / "reference_adrc_pin.json"


def _scenario(name, **overrides):
    """A preset as nested dicts, with ``{"section.field": value}`` overrides."""
    sc = load_scenario(PRESETS / name)
    for key, value in overrides.items():
        *sections, field = key.split(".")
        node = sc
        for section in sections:
            node = node.setdefault(section, {})
        node[field] = value
    return sc


# ---------------------------------------------------------------------- "adrc" is what it was


#: The short ADRC runs whose every recorded array is pinned (captured at commit 787b164, before section 7).
PIN_RUNS = {
    "sim1_eso": lambda: simulate_tracking(
        _scenario("tracking_tuned.toml", **{"sim.duration": 3.0, "initial.attitude_deg": [2.0, -3.0, 170.0],
                                            "reference.psi_deg": -170.0}), eso=True),
    "sim1_noeso": lambda: simulate_tracking(_scenario("tracking_tuned.toml", **{"sim.duration": 2.0}), eso=False),
    "sim2": lambda: simulate_formation(_scenario("formation_tuned.toml", **{"sim.duration": 1.5})),
}
PIN_ARRAYS = ("state", "control", "rotor_speed", "reference")


def _digest(array) -> str:
    return hashlib.sha256(np.ascontiguousarray(array, dtype="<f8").tobytes()).hexdigest()


def _pin_digests(run) -> dict:
    return {f"{run}.{key}": _digest(result[key]) for result in [PIN_RUNS[run]()] for key in PIN_ARRAYS}


@pytest.mark.parametrize("run", list(PIN_RUNS))
def test_adrc_is_bit_for_bit_what_it_was(run):
    want = json.loads(PIN.read_text())
    got = _pin_digests(run)
    for key, digest in got.items():
        assert digest == want[key], f"{key} changed"


if __name__ == "__main__":  # python tests/test_reference_baselines.py: (re)write the pin (only before a change!)
    PIN.write_text(json.dumps({k: v for run in PIN_RUNS for k, v in _pin_digests(run).items()}, indent=1) + "\n")
