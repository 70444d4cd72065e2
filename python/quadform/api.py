"""The public runs: ``run_tracking`` (Simulation 1), ``run_formation`` (Simulation 2), ``run_batch`` (many of
either on the compiled thread pool), and their result objects."""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any, Iterable, Mapping

import numpy as np

from . import _core
from .scenarios import (
    ScenarioError,
    apply_overrides,
    as_overrides,
    build,
    fill,
    load_document,
    preset_path,
    source_files,
    to_plain,
)

KINDS = {"tracking": _core.TrackingScenario, "formation": _core.FormationScenario}
BATCH_CHUNK = 64  #: runs handed to the compiled pool at once (bounds the memory of a large batch)


class _RunResult:
    """What every result has: the compiled scenario it ran (``core``) and that scenario as plain dicts."""

    core: Any

    @cached_property
    def scenario(self) -> dict:
        """Every field of the scenario as run, as nested dicts of plain values."""
        return to_plain(self.core)


@dataclass
class TrackingResult(_RunResult):
    """One Simulation-1 run. Arrays are rows k = 0..n-1 at ``t = k h`` (``None`` when a batch dropped them).

    Attributes
    ----------
    t : (n,) time [s]
    state : (n, 12) x y z u v w phi theta psi p q r (earth frame; m, m/s, rad, rad/s): the true vehicle
    measured : (n, 12) what its sensors read (the controller's input; equal to ``state`` without ``[sensors]``)
    reference : (n, 12) the setpoint in the same columns (phi, theta: the desired angles of eq 25)
    control : (n, 4) F, tau_phi, tau_theta, tau_psi the controller commanded (after rotor saturation, through
        its nominal mixer; the true vehicle's wrench differs by its [truth])
    rotor_speed : (n, 4) rad/s
    metrics : dict, see :mod:`quadform.metrics`
    diverged : bool; diverged_at : float or None
    gate_rejections : steps at which the measurement gate replaced a measured component (docs/algorithm.md
        section 3, step 0); gate_reinits : steps at which the controller re-initialised its observers
    scenario : dict, every field of the scenario as run
    """

    t: np.ndarray | None
    state: np.ndarray | None
    measured: np.ndarray | None
    reference: np.ndarray | None
    control: np.ndarray | None
    rotor_speed: np.ndarray | None
    disturbance_estimate_x: np.ndarray | None
    diverged: bool
    diverged_at: float | None
    metrics: dict
    preset: str
    eso: bool
    core: Any = field(repr=False)  #: the compiled scenario that was run
    gate_rejections: int = 0
    gate_reinits: int = 0


@dataclass
class FormationResult(_RunResult):
    """One Simulation-2 run with N vehicles (vehicle 1 of the paper is index 0 here).

    Attributes
    ----------
    t : (n,) time [s]
    state, measured, reference : (n, N, 12) columns as in TrackingResult (the true state, what each vehicle's
        sensors read, and the reference each vehicle tracks)
    control, rotor_speed : (n, N, 4)
    lam, lam_ref : (n, N, 4) each vehicle relative to the current leader (eq 2; psi in rad); NaN for the leader
    leader : (n,) 0-based index of the leader
    separation : (n,) the smallest distance between two vehicles [m]
    failsafe : (n, N) bool, True while a vehicle's link failsafe holds it in place
    metrics : dict, see :mod:`quadform.metrics`
    diverged, diverged_at; failed_leader, new_leader : 1-based vehicle numbers or None
    gate_rejections, gate_reinits : as in TrackingResult, summed over the vehicles
    """

    t: np.ndarray | None
    state: np.ndarray | None
    measured: np.ndarray | None
    reference: np.ndarray | None
    control: np.ndarray | None
    rotor_speed: np.ndarray | None
    lam: np.ndarray | None
    lam_ref: np.ndarray | None
    leader: np.ndarray | None
    separation: np.ndarray | None
    failsafe: np.ndarray | None
    diverged: bool
    diverged_at: float | None
    failed_leader: int | None
    new_leader: int | None
    metrics: dict
    preset: str
    predictor: str  #: formation.predictor as run: "paper" (eq 10-12), "none" or "smith"
    core: Any = field(repr=False)  #: the compiled scenario that was run
    gate_rejections: int = 0
    gate_reinits: int = 0


@functools.lru_cache(maxsize=32)
def _base(kind: str, sources: tuple[tuple[str, bytes], ...]) -> Any:
    """The validated compiled scenario of a file, parsed once per content of it and of its bases (`sources`,
    from `scenarios.source_files`: an edit that keeps the modification time is still seen)."""
    file = Path(sources[0][0])
    return build(KINDS[kind], load_document(file, sources[0][1]), file.name)


def scenario(kind: str, preset: str | Path, overrides: Mapping[str, Any] | None = None,
             tau_scale: float = 1.0, validate: bool = True) -> tuple[Any, str]:
    """The validated compiled scenario of `kind` from a preset or file with `overrides`, and the preset's name.

    The file is parsed and checked once per content (cached by path and bytes); each call copies it and sets
    only the overridden fields, so that building thousands of variants for a batch is cheap.
    """
    path = preset_path(kind, preset).resolve()
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise ScenarioError(f"{path.name}: cannot be read: {exc.strerror or exc}") from None
    obj = KINDS[kind](_base(kind, source_files(path, data)))
    if overrides:
        fill(obj, apply_overrides({}, overrides), f"{path.name} overrides")
    if tau_scale != 1.0:
        if isinstance(tau_scale, bool) or not isinstance(tau_scale, (int, float)) or not tau_scale >= 0.0:
            raise ScenarioError(f"tau_scale = {tau_scale!r} is out of range: allowed [0, inf)")
        vehicles = obj.vehicles
        for v in vehicles:
            v.delay *= tau_scale
        obj.vehicles = vehicles
    if validate:
        problem = obj.validate()
        if problem is not None:
            raise ScenarioError(f"{path.name}: {problem[0]} {problem[1]}")
    return obj, str(preset)


def tracking_scenario(preset: str | Path = "paper", eso: bool = True,
                      overrides: Mapping[str, Any] | None = None) -> tuple[_core.TrackingScenario, str]:
    """The validated compiled scenario of a tracking run, and the name of its source."""
    return scenario("tracking", preset, {"control.eso": eso, **as_overrides(overrides)})


def formation_scenario(preset: str | Path = "paper", predictor: bool | str | None = None,
                       leader_failure_at: float | None = None, overrides: Mapping[str, Any] | None = None,
                       tau_scale: float = 1.0) -> tuple[_core.FormationScenario, str]:
    """The validated compiled scenario of a formation run, and the name of its source."""
    flags: dict[str, Any] = {} if predictor is None else {"formation.predictor": predictor}
    if leader_failure_at is not None:
        flags["events.leader_failure_at"] = leader_failure_at
    return scenario("formation", preset, {**flags, **as_overrides(overrides)}, tau_scale)


def run_tracking(
    preset: str | Path = "paper", eso: bool = True, overrides: Mapping[str, Any] | None = None
) -> TrackingResult:
    """Run Simulation 1 (one vehicle, step reference, gusts) in the compiled engine.

    Parameters
    ----------
    preset : {"paper", "tuned", "robust"} or path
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
    sc, name = tracking_scenario(preset, eso, overrides)
    return _tracking_result(sc, name, _core.simulate_tracking(sc))


def run_formation(
    preset: str | Path = "paper",
    predictor: bool | str | None = None,
    leader_failure_at: float | None = None,
    overrides: Mapping[str, Any] | None = None,
    tau_scale: float = 1.0,
    threads: int | None = 1,
    keep_arrays: bool = True,
) -> FormationResult:
    """Run Simulation 2 (one leader, N-1 followers, the ground station, the links) in the compiled engine.

    Parameters
    ----------
    preset : {"paper", "tuned", "robust"} or path
        A preset shipped in the package or a scenario TOML file.
    predictor : {"paper", "none", "smith"}, bool, optional
        The delay compensation (``formation.predictor``): eq 10-12 (``"paper"``, or True), none (``"none"``, or
        False), or a Smith predictor (``"smith"``, not in the paper; docs/algorithm.md section 5). Default:
        the preset's.
    leader_failure_at : float, optional
        [s] the leader fails at this time (sets ``events.leader_failure_at``).
    overrides : dict, optional
        Fields by dotted path, applied last (``vehicles.1.delay`` for an entry of an array).
    tau_scale : float
        Multiplies every vehicle's link delay.
    threads : int, optional
        Threads that share the vehicles of each step (``None``: every core; at most 64, at most one per
        vehicle). The results are bitwise the same for any number; it pays from a few hundred vehicles.
    keep_arrays : bool
        False returns the metrics and flags only (the arrays ``None``), the record freed inside the engine.

    Returns
    -------
    FormationResult

    Raises
    ------
    ValueError
        A bad preset, unknown path, wrong type or value out of range, naming the path and the allowed range.
    """
    check_threads(threads)
    sc, name = formation_scenario(preset, predictor, leader_failure_at, overrides, tau_scale)
    raw = _core.simulate_formation(sc, threads=threads or 0, keep_arrays=keep_arrays)
    return _formation_result(sc, name, raw)


def grid_formation(followers: int, spacing: float = 4.0, columns: int = 0) -> dict:
    """Overrides that make any formation preset a large one, the same family at every size: a leader at the
    origin (yaw 0, no delay) and `followers` at rest on a grid behind it, `columns` per row (0: a square),
    `spacing` [m] apart, held as one interval from t = 0; link delays spread over 0.05 .. 0.15 s. Built by the
    library (``quadform::grid_formation``), as the C++ benchmarks build theirs.

    >>> r = run_formation("tuned", overrides={**grid_formation(999), "sim.record_every": 10}, threads=2)
    """
    for name, value, low in (("followers", followers, 1), ("columns", columns, 0)):
        if isinstance(value, bool) or not isinstance(value, int) or value < low:
            raise ScenarioError(f"{name} = {value!r} is out of range: allowed an integer >= {low}")
    try:
        sc = _core.grid_formation(_core.FormationScenario(), followers, float(spacing), columns)
    except (TypeError, ValueError) as exc:
        raise ScenarioError(str(exc)) from None
    vehicles = [{"position": [float(x) for x in v.position], "psi_deg": v.psi_deg, "delay": v.delay}
                for v in sc.vehicles]
    iv = sc.schedule[0]
    schedule = [{"t0": iv.t0, "lambda_x": list(iv.lambda_x), "lambda_y": list(iv.lambda_y),
                 "lambda_z": list(iv.lambda_z), "lambda_psi_deg": list(iv.lambda_psi_deg)}]
    return {"vehicles": vehicles, "schedule": schedule}


def check_threads(threads: Any) -> None:
    """Refuses a thread count that is not an integer >= 1 or None (all cores), naming it."""
    if threads is not None and (isinstance(threads, bool) or not isinstance(threads, int) or threads < 1):
        raise ScenarioError(f"threads = {threads!r} is out of range: allowed an integer >= 1, or None (all cores)")


def run_batch(
    kind: str = "tracking",
    preset: str | Path = "paper",
    overrides: Iterable[Mapping[str, Any]] = ({},),
    threads: int | None = None,
    keep_arrays: bool = True,
    progress: Any = None,
) -> list:
    """Many runs of one kind in the compiled engine at once, on a pool of threads with the GIL released.

    Parameters
    ----------
    kind : {"tracking", "formation"}
    preset : {"paper", "tuned", "robust"} or path
    overrides : iterable of dict
        One run per dict, each as ``overrides`` of :func:`run_tracking` / :func:`run_formation` (dotted paths;
        ``control.eso`` and ``formation.predictor`` switch the ESOs and the predictor).
    threads : int, optional
        Worker threads; ``None`` uses every core; at most 64 are started. The results are identical whatever
        the number.
    keep_arrays : bool
        False records no time series (the arrays are ``None``): each worker thread runs into one record that it
        reuses and keeps the metrics, computed in C++, so that very large batches fit in memory and scale.
    progress : callable, optional
        Called as ``progress(done, total)`` after each chunk of runs.

    Returns
    -------
    list of TrackingResult or FormationResult, in the order of `overrides`.

    Raises
    ------
    ScenarioError
        A bad run (named by its index and field), refused before any run starts; this includes a run whose
        record would exceed ``sim.record_budget_mb``.
    RunError
        A run that failed in the engine (e.g. its memory could not be had): ``.run`` is its index, ``.reason``
        what failed; the other workers have stopped and the interpreter is usable.
    """
    if kind not in KINDS:
        raise ScenarioError(f"kind = {kind!r} is not one of: {', '.join(KINDS)}")
    check_threads(threads)
    # Names and types are checked here; the ranges and observer stability of every run in parallel, before any
    # run starts (so that a bad run is refused at once, not after the ones before it have flown).
    runs = [scenario(kind, preset, o, validate=False) for o in overrides]
    try:
        _core.validate_batch([sc for sc, _ in runs], threads or 0)
    except ValueError as exc:
        raise ScenarioError(f"{preset_path(kind, preset).name}: {exc}") from None
    simulate = _core.simulate_tracking_batch if kind == "tracking" else _core.simulate_formation_batch
    convert = _tracking_result if kind == "tracking" else _formation_result
    results: list = []
    for start in range(0, len(runs), BATCH_CHUNK):
        chunk = runs[start:start + BATCH_CHUNK]
        # The metrics are computed in C++ on the workers: without arrays, nothing is recorded per run.
        try:
            raws = simulate([sc for sc, _ in chunk], threads or 0, validate=False, keep_arrays=keep_arrays)
        except _core.RunError as exc:  # numbered in this chunk: renumber in the batch, name the source
            raise run_error(f"{preset_path(kind, preset).name}: run {start + exc.run}", start + exc.run,
                            exc.reason) from None
        results.extend(convert(sc, name, raw) for (sc, name), raw in zip(chunk, raws))
        if progress is not None:
            progress(len(results), len(runs))
    return results


RunError = _core.RunError  #: a run that failed in the engine (e.g. out of memory); ``.run``, ``.reason``


def run_error(where: str, run: int, reason: str) -> RunError:
    """A RunError ``"<where>: <reason>"`` for run number `run` (0-based) of a batch."""
    error = RunError(f"{where}: {reason}")
    error.run, error.reason = run, reason
    return error


def _tracking_result(sc: _core.TrackingScenario, name: str, raw: dict) -> TrackingResult:
    metrics = {"preset": name, "eso": sc.control.eso, **raw["metrics"]}  # computed by the compiled engine
    return TrackingResult(
        t=raw["t"], state=raw["state"], measured=raw["measured"], reference=raw["reference"], control=raw["control"],
        rotor_speed=raw["rotor_speed"], disturbance_estimate_x=raw["disturbance_estimate_x"],
        diverged=raw["diverged"], diverged_at=raw["diverged_at"], metrics=metrics, preset=name,
        eso=sc.control.eso, core=sc, gate_rejections=raw["gate_rejections"], gate_reinits=raw["gate_reinits"],
    )


def _formation_result(sc: _core.FormationScenario, name: str, raw: dict) -> FormationResult:
    fp = sc.formation
    h = fp.station_period(sc.sim.control_period)  # the pair controllers' period
    failed = raw["failed_leader"] + 1 if raw["failed_leader"] >= 0 else None
    new = raw["new_leader"] + 1 if raw["new_leader"] >= 0 else None
    metrics = {
        "preset": name, "predictor": fp.predictor, **raw["metrics"],  # computed by the compiled engine
        "failed_leader": failed, "failed_at": raw["failed_at"], "leader_after_failure": new,
        "formation_internal_multiplier": [fp.internal_loop_multiplier(c, h) for c in range(4)],
    }
    per_vehicle = ("state", "measured", "reference", "control", "rotor_speed", "lam", "lam_ref")
    if raw["t"] is None:  # a batch run without its arrays
        shaped = dict.fromkeys(per_vehicle)
        failsafe = None
    else:
        n, nv = raw["t"].size, raw["vehicles"]
        shaped = {k: raw[k].reshape(n, nv, -1) for k in per_vehicle}
        failsafe = raw["failsafe"].astype(bool)
    return FormationResult(
        t=raw["t"], **shaped, leader=raw["leader"], separation=raw["separation"],
        failsafe=failsafe, diverged=raw["diverged"],
        diverged_at=raw["diverged_at"], failed_leader=failed, new_leader=new, metrics=metrics, preset=name,
        predictor=fp.predictor, core=sc, gate_rejections=raw["gate_rejections"], gate_reinits=raw["gate_reinits"],
    )
