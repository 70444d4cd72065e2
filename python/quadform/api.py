"""The public runs: ``run_tracking`` (Simulation 1), ``run_formation`` (Simulation 2) and their result objects."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from . import _core
from .metrics import formation_metrics, tracking_metrics
from .scenarios import ScenarioError, apply_overrides, build, load_document, preset_path, to_plain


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


@dataclass
class FormationResult:
    """One Simulation-2 run with N vehicles (vehicle 1 of the paper is index 0 here).

    Attributes
    ----------
    t : (n,) time [s]
    state, reference : (n, N, 12) columns as in TrackingResult; the reference is what each vehicle tracks
    control, rotor_speed : (n, N, 4)
    lam, lam_ref : (n, N, 4) each vehicle relative to the current leader (eq 2; psi in rad); NaN for the leader
    leader : (n,) 0-based index of the leader
    metrics : dict, see :mod:`quadform.metrics`
    diverged, diverged_at; failed_leader, new_leader : 1-based vehicle numbers or None
    """

    t: np.ndarray
    state: np.ndarray
    reference: np.ndarray
    control: np.ndarray
    rotor_speed: np.ndarray
    lam: np.ndarray
    lam_ref: np.ndarray
    leader: np.ndarray
    diverged: bool
    diverged_at: float | None
    failed_leader: int | None
    new_leader: int | None
    metrics: dict
    preset: str
    predictor: bool
    scenario: dict = field(repr=False)


def formation_scenario(
    preset: str | Path = "paper",
    predictor: bool = True,
    leader_failure_at: float | None = None,
    overrides: Mapping[str, Any] | None = None,
    tau_scale: float = 1.0,
) -> tuple[_core.FormationScenario, str]:
    """The validated compiled scenario of a formation run, and the name of its source."""
    path = preset_path("formation", preset)
    doc = apply_overrides(load_document(path), {"formation.predictor": predictor})
    if leader_failure_at is not None:
        doc = apply_overrides(doc, {"events.leader_failure_at": leader_failure_at})
    doc = apply_overrides(doc, overrides)
    if tau_scale != 1.0:
        if isinstance(tau_scale, bool) or not isinstance(tau_scale, (int, float)) or not tau_scale >= 0.0:
            raise ScenarioError(f"tau_scale = {tau_scale!r} is out of range: allowed [0, inf)")
        scenario = build(_core.FormationScenario, doc, path.name)  # the delays as the file gives them
        doc["vehicles"] = [dict(v, delay=v["delay"] * tau_scale) for v in to_plain(scenario)["vehicles"]]
    return build(_core.FormationScenario, doc, path.name), str(preset)


def run_formation(
    preset: str | Path = "paper",
    predictor: bool = True,
    leader_failure_at: float | None = None,
    overrides: Mapping[str, Any] | None = None,
    tau_scale: float = 1.0,
) -> FormationResult:
    """Run Simulation 2 (one leader, N-1 followers, the ground station, the links) in the compiled engine.

    Parameters
    ----------
    preset : {"paper", "tuned"} or path
        A preset shipped in the package or a scenario TOML file.
    predictor : bool
        The delay predictor of eq 10-12 on or off. Sets ``formation.predictor``.
    leader_failure_at : float, optional
        [s] the leader fails at this time (sets ``events.leader_failure_at``).
    overrides : dict, optional
        Fields by dotted path, applied last (``vehicles.1.delay`` for an entry of an array).
    tau_scale : float
        Multiplies every vehicle's link delay.

    Returns
    -------
    FormationResult

    Raises
    ------
    ValueError
        A bad preset, unknown path, wrong type or value out of range, naming the path and the allowed range.
    """
    scenario, name = formation_scenario(preset, predictor, leader_failure_at, overrides, tau_scale)
    return _formation_result(scenario, name, _core.simulate_formation(scenario))


def _formation_result(scenario: _core.FormationScenario, name: str, raw: dict) -> FormationResult:
    n, nv = raw["t"].size, raw["vehicles"]
    shaped = {k: raw[k].reshape(n, nv, -1) for k in ("state", "reference", "control", "rotor_speed", "lam", "lam_ref")}
    plain = to_plain(scenario)
    metrics = formation_metrics(
        raw["t"], shaped["state"], shaped["lam"], shaped["lam_ref"], raw["leader"],
        [iv["t0"] for iv in plain["schedule"]], [v["delay"] for v in plain["vehicles"]],
        plain["sim"]["duration"], raw["diverged_at"], raw["failed_at"],
    )
    failed = raw["failed_leader"] + 1 if raw["failed_leader"] >= 0 else None
    new = raw["new_leader"] + 1 if raw["new_leader"] >= 0 else None
    h = plain["sim"]["control_period"]
    fp = scenario.formation
    metrics = {
        "preset": name, "predictor": fp.predictor, **metrics,
        "failed_leader": failed, "failed_at": raw["failed_at"], "leader_after_failure": new,
        "formation_internal_multiplier": [fp.internal_loop_multiplier(c, h) for c in range(4)],
    }
    return FormationResult(
        t=raw["t"], **shaped, leader=raw["leader"], diverged=raw["diverged"], diverged_at=raw["diverged_at"],
        failed_leader=failed, new_leader=new, metrics=metrics, preset=name, predictor=fp.predictor, scenario=plain,
    )
