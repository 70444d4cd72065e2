"""The public runs: ``run_tracking`` (Simulation 1) and its result object."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from . import _core
from .metrics import tracking_metrics
from .scenarios import apply_overrides, build, load_document, preset_path, to_plain


@dataclass
class TrackingResult:
    """One Simulation-1 run. Arrays are rows k = 0..n-1 at ``t = k h``.

    Attributes
    ----------
    t : (n,) time [s]
    state : (n, 12) x y z u v w phi theta psi p q r (earth frame; m, m/s, rad, rad/s)
    reference : (n, 12) the setpoint in the same columns (phi, theta: the desired angles of eq 25)
    control : (n, 4) F, tau_phi, tau_theta, tau_psi as applied (after rotor saturation)
    rotor_speed : (n, 4) rad/s
    metrics : dict, see :mod:`quadform.metrics`
    diverged : bool; diverged_at : float or None
    scenario : dict, every field of the scenario as run
    """

    t: np.ndarray
    state: np.ndarray
    reference: np.ndarray
    control: np.ndarray
    rotor_speed: np.ndarray
    disturbance_estimate_x: np.ndarray
    diverged: bool
    diverged_at: float | None
    metrics: dict
    preset: str
    eso: bool
    scenario: dict = field(repr=False)


def tracking_scenario(
    preset: str | Path = "paper", eso: bool = True, overrides: Mapping[str, Any] | None = None
) -> tuple[_core.TrackingScenario, str]:
    """The validated compiled scenario of a tracking run, and the name of its source."""
    path = preset_path("tracking", preset)
    doc = load_document(path)
    doc = apply_overrides(doc, {"control.eso": eso})
    doc = apply_overrides(doc, overrides)
    return build(_core.TrackingScenario, doc, path.name), str(preset)


def run_tracking(
    preset: str | Path = "paper", eso: bool = True, overrides: Mapping[str, Any] | None = None
) -> TrackingResult:
    """Run Simulation 1 (one vehicle, step reference, gusts) in the compiled engine.

    Parameters
    ----------
    preset : {"paper", "tuned"} or path
        A preset shipped in the package or a scenario TOML file.
    eso : bool
        With the ESOs (the paper's case 1) or without (case 2). Sets ``control.eso``.
    overrides : dict, optional
        ``{"plant.mass": 1.2, ...}``: fields by dotted path, applied last.

    Returns
    -------
    TrackingResult

    Raises
    ------
    ValueError
        A bad preset, unknown path, wrong type or value out of range, naming the path and the allowed range.
    """
    scenario, name = tracking_scenario(preset, eso, overrides)
    return _tracking_result(scenario, name, _core.simulate_tracking(scenario))


def _tracking_result(scenario: _core.TrackingScenario, name: str, raw: dict) -> TrackingResult:
    plant = scenario.plant
    metrics = tracking_metrics(
        raw["t"], raw["state"], raw["reference"], raw["control"], raw["rotor_speed"],
        (plant.rotor_speed_min, plant.rotor_speed_max), raw["diverged_at"],
    )
    metrics = {"preset": name, "eso": scenario.control.eso, **metrics}
    return TrackingResult(
        t=raw["t"], state=raw["state"], reference=raw["reference"], control=raw["control"],
        rotor_speed=raw["rotor_speed"], disturbance_estimate_x=raw["disturbance_estimate_x"],
        diverged=raw["diverged"], diverged_at=raw["diverged_at"], metrics=metrics, preset=name,
        eso=scenario.control.eso, scenario=to_plain(scenario),
    )
