"""The public runs: ``run_tracking`` (Simulation 1), ``run_formation`` (Simulation 2), ``run_batch`` (many of
either on the compiled thread pool), and their result objects."""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any, Callable, Iterable, Literal, Mapping, TypeVar, cast, overload

import numpy as np
from numpy.typing import NDArray

from . import _core
from .metrics import FormationMetrics, TrackingMetrics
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
    def scenario(self) -> dict[str, Any]:
        """Every field of the scenario as run, as nested dicts of plain values (section, then field)."""
        plain: dict[str, Any] = to_plain(self.core)
        return plain


_Floats = NDArray[np.float64]


@dataclass
class TrackingResult(_RunResult):
    """One Simulation-1 run. Arrays are rows k = 0..n-1 at ``t = k h`` (``None`` when a batch dropped them).

    Made by :func:`run_tracking` and :func:`run_batch`; each parameter is an attribute of the same name.

    Parameters
    ----------
    t : ndarray of float, shape (n,), or None
        [s] time.
    state : ndarray of float, shape (n, 12), or None
        x y z u v w phi theta psi p q r (earth frame; [m], [m/s], [rad], [rad/s]): the true vehicle.
    measured : ndarray of float, shape (n, 12), or None
        What its sensors read (the controller's input; equal to ``state`` without ``[sensors]``).
    reference : ndarray of float, shape (n, 12), or None
        The setpoint in the same columns (phi, theta: the desired angles of eq 25).
    control : ndarray of float, shape (n, 4), or None
        F [N], tau_phi, tau_theta, tau_psi [N m] the controller commanded (after rotor saturation, through its
        nominal mixer; the true vehicle's wrench differs by its ``[truth]``).
    rotor_speed : ndarray of float, shape (n, 4), or None
        [rad/s] the four rotors.
    disturbance_estimate_x : ndarray of float, shape (n,), or None
        The outer ESO's z2 of x: its estimate of the x channel's total disturbance (a diagnostic).
    diverged : bool
        The run was stopped early: a state not finite, a tilt beyond 80 deg or a tracking error beyond
        1000 m (docs/algorithm.md section 4).
    diverged_at : float or None
        [s] when it diverged; None: it did not.
    metrics : TrackingMetrics
        The run's metrics (:class:`~quadform.metrics.TrackingMetrics`, see :mod:`quadform.metrics`).
    preset : str
        The preset's name or the scenario file.
    eso : bool
        ``control.eso`` as run.
    core : TrackingScenario
        The compiled scenario that was run; :attr:`scenario` gives it as plain dicts.
    gate_rejections : int
        Steps at which the measurement gate replaced a measured component (docs/algorithm.md section 3,
        step 0).
    gate_reinits : int
        Steps at which the controller re-initialised its observers.
    """

    t: _Floats | None
    state: _Floats | None
    measured: _Floats | None
    reference: _Floats | None
    control: _Floats | None
    rotor_speed: _Floats | None
    disturbance_estimate_x: _Floats | None
    diverged: bool
    diverged_at: float | None
    metrics: TrackingMetrics
    preset: str
    eso: bool
    core: _core.TrackingScenario = field(repr=False)  #: the compiled scenario that was run
    gate_rejections: int = 0
    gate_reinits: int = 0


@dataclass
class FormationResult(_RunResult):
    """One Simulation-2 run with N vehicles (vehicle 1 of the paper is index 0 here).

    Arrays are rows k = 0..n-1 (``None`` when a run or batch dropped them, ``keep_arrays=False``). Made by
    :func:`run_formation` and :func:`run_batch`; each parameter is an attribute of the same name.

    Parameters
    ----------
    t : ndarray of float, shape (n,), or None
        [s] time.
    state : ndarray of float, shape (n, N, 12), or None
        The true state of each vehicle, columns as in :class:`TrackingResult`.
    measured : ndarray of float, shape (n, N, 12), or None
        What each vehicle's sensors read.
    reference : ndarray of float, shape (n, N, 12), or None
        The reference each vehicle tracks.
    control : ndarray of float, shape (n, N, 4), or None
        As in :class:`TrackingResult`, per vehicle.
    rotor_speed : ndarray of float, shape (n, N, 4), or None
        [rad/s] per vehicle.
    lam : ndarray of float, shape (n, N, 4), or None
        Each vehicle relative to the current leader (eq 2; x y z [m], psi [rad]); NaN for the leader.
    lam_ref : ndarray of float, shape (n, N, 4), or None
        Its reference, in the same columns.
    leader : ndarray of int, shape (n,), or None
        0-based index of the leader.
    separation : ndarray of float, shape (n,), or None
        [m] the smallest distance between two vehicles.
    failsafe : ndarray of bool, shape (n, N), or None
        True while a vehicle's link failsafe holds it in place.
    diverged : bool
        The run was stopped early: a state not finite, a tilt beyond 80 deg or a tracking error beyond
        1000 m (docs/algorithm.md section 4).
    diverged_at : float or None
        [s] when it diverged; None: it did not.
    failed_leader : int or None
        1-based vehicle number of the leader that failed; None: no failure.
    new_leader : int or None
        1-based vehicle number of the leader after the failure; None: no failure.
    metrics : FormationMetrics
        The run's metrics (:class:`~quadform.metrics.FormationMetrics`, see :mod:`quadform.metrics`).
    preset : str
        The preset's name or the scenario file.
    predictor : str
        ``formation.predictor`` as run: ``"paper"`` (eq 10-12), ``"none"`` or ``"smith"``.
    core : FormationScenario
        The compiled scenario that was run; :attr:`scenario` gives it as plain dicts.
    gate_rejections : int
        As in :class:`TrackingResult`, summed over the vehicles.
    gate_reinits : int
        As in :class:`TrackingResult`, summed over the vehicles.
    """

    t: _Floats | None
    state: _Floats | None
    measured: _Floats | None
    reference: _Floats | None
    control: _Floats | None
    rotor_speed: _Floats | None
    lam: _Floats | None
    lam_ref: _Floats | None
    leader: NDArray[np.intc] | None
    separation: _Floats | None
    failsafe: NDArray[np.bool_] | None
    diverged: bool
    diverged_at: float | None
    failed_leader: int | None
    new_leader: int | None
    metrics: FormationMetrics
    preset: str
    predictor: str  #: formation.predictor as run: "paper" (eq 10-12), "none" or "smith"
    core: _core.FormationScenario = field(repr=False)  #: the compiled scenario that was run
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

    Parameters
    ----------
    kind : {"tracking", "formation"}
        Which scenario: ``_core.TrackingScenario`` or ``_core.FormationScenario``.
    preset : {"paper", "tuned", "robust"} or path
        A preset shipped in the package or a scenario TOML file.
    overrides : dict, optional
        Fields by dotted path, applied last.
    tau_scale : float
        Multiplies every vehicle's link delay (a formation scenario), >= 0.
    validate : bool
        False skips the ranges and stability checks of the whole scenario (:func:`run_batch` runs them on its
        threads); names and types are checked still.

    Returns
    -------
    scenario : TrackingScenario or FormationScenario
        A new compiled scenario.
    name : str
        `preset` as text.

    Raises
    ------
    ScenarioError
        An unreadable or invalid file, an unknown path, a wrong type or a value out of range.
    """
    base, path = _preset_base(kind, preset)
    return _variant(kind, base, path, overrides, tau_scale, validate), str(preset)


def _preset_base(kind: str, preset: str | Path) -> tuple[Any, Path]:
    """The parsed and checked compiled scenario of a preset or file (shared: copy it), and the file's path."""
    path = preset_path(kind, preset).resolve()
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise ScenarioError(f"{path.name}: cannot be read: {exc.strerror or exc}") from None
    return _base(kind, source_files(path, data)), path


def _variant(kind: str, base: Any, path: Path, overrides: Mapping[str, Any] | None, tau_scale: float,
             validate: bool) -> Any:
    """A copy of `base` (of the file `path`) with `overrides` and `tau_scale`, validated if asked (:func:`scenario`)."""
    obj = KINDS[kind](base)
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
    return obj


def tracking_scenario(preset: str | Path = "paper", eso: bool = True,
                      overrides: Mapping[str, Any] | None = None) -> tuple[_core.TrackingScenario, str]:
    """The validated compiled scenario of a tracking run, and the name of its source.

    Parameters
    ----------
    preset : {"paper", "tuned", "robust"} or path
        A preset shipped in the package or a scenario TOML file.
    eso : bool
        Sets ``control.eso``.
    overrides : dict, optional
        Fields by dotted path, applied last.

    Returns
    -------
    scenario : TrackingScenario
        The compiled scenario, validated.
    name : str
        `preset` as text.

    Raises
    ------
    ScenarioError
        As :func:`scenario`.
    """
    sc: _core.TrackingScenario
    sc, name = scenario("tracking", preset, {"control.eso": eso, **as_overrides(overrides)})
    return sc, name


def formation_scenario(preset: str | Path = "paper", predictor: bool | str | None = None,
                       leader_failure_at: float | None = None, overrides: Mapping[str, Any] | None = None,
                       tau_scale: float = 1.0) -> tuple[_core.FormationScenario, str]:
    """The validated compiled scenario of a formation run, and the name of its source.

    Parameters
    ----------
    preset : {"paper", "tuned", "robust"} or path
        A preset shipped in the package or a scenario TOML file.
    predictor : {"paper", "none", "smith"}, bool, optional
        Sets ``formation.predictor`` (None: the preset's).
    leader_failure_at : float, optional
        [s] sets ``events.leader_failure_at``.
    overrides : dict, optional
        Fields by dotted path, applied last.
    tau_scale : float
        Multiplies every vehicle's link delay.

    Returns
    -------
    scenario : FormationScenario
        The compiled scenario, validated.
    name : str
        `preset` as text.

    Raises
    ------
    ScenarioError
        As :func:`scenario`.
    """
    flags: dict[str, Any] = {} if predictor is None else {"formation.predictor": predictor}
    if leader_failure_at is not None:
        flags["events.leader_failure_at"] = leader_failure_at
    sc: _core.FormationScenario
    sc, name = scenario("formation", preset, {**flags, **as_overrides(overrides)}, tau_scale)
    return sc, name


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
        The time series, the metrics and the flags of the run.

    Raises
    ------
    ScenarioError
        (a ValueError) A bad preset, unknown path, wrong type or value out of range, naming the path and the
        allowed range.

    Examples
    --------
    >>> r = run_tracking("paper", eso=True, overrides={"plant.mass": 1.2})  # doctest: +SKIP
    >>> r.metrics["axes"]["x"]["p2p_ss"], r.diverged  # doctest: +SKIP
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
        The time series, the metrics and the flags of the run.

    Raises
    ------
    ScenarioError
        (a ValueError) A bad preset, unknown path, wrong type or value out of range, naming the path and the
        allowed range, or a bad `threads`.

    Examples
    --------
    >>> f = run_formation("tuned", leader_failure_at=20.0, overrides={"vehicles.1.delay": 0.3})  # doctest: +SKIP
    >>> f.metrics["pairs"][0]["intervals"][1]["axes"]["x"]["t_within_fine"]  # doctest: +SKIP
    """
    check_threads(threads)
    sc, name = formation_scenario(preset, predictor, leader_failure_at, overrides, tau_scale)
    raw = _core.simulate_formation(sc, threads=threads or 0, keep_arrays=keep_arrays)
    return _formation_result(sc, name, raw)


def grid_formation(followers: int, spacing: float = 4.0, columns: int = 0) -> dict[str, list[dict[str, Any]]]:
    """Overrides that make any formation preset a large one, the same family at every size.

    A leader at the origin (yaw 0, no delay) and `followers` at rest on a grid behind it, `columns` per row,
    `spacing` apart, held as one interval from t = 0; link delays spread over 0.05 .. 0.15 s. Built by the
    library (``quadform::grid_formation``), as the C++ benchmarks build theirs.

    Parameters
    ----------
    followers : int
        Followers, >= 1.
    spacing : float
        [m] between neighbours on the grid.
    columns : int
        Followers per row, >= 0 (0: a square).

    Returns
    -------
    dict
        Overrides ``{"vehicles": [...], "schedule": [...]}`` for :func:`run_formation` (plain values).

    Raises
    ------
    ScenarioError
        `followers` or `columns` not an integer in range, or a `spacing` the library refuses.

    Examples
    --------
    >>> r = run_formation("tuned", overrides={**grid_formation(999), "sim.record_every": 10},
    ...                   threads=2)  # doctest: +SKIP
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
    """Refuses a thread count that is not an integer >= 1 or None (all cores), naming it.

    Parameters
    ----------
    threads : Any
        The value to check.

    Raises
    ------
    ScenarioError
        `threads` is neither None nor an integer >= 1 (a bool is refused).
    """
    if threads is not None and (isinstance(threads, bool) or not isinstance(threads, int) or threads < 1):
        raise ScenarioError(f"threads = {threads!r} is out of range: allowed an integer >= 1, or None (all cores)")


Progress = Callable[[int, int], object]  #: ``progress(done, total)``


@overload
def run_batch(kind: Literal["tracking"] = "tracking", preset: str | Path = "paper",
              overrides: Iterable[Mapping[str, Any]] = ({},), threads: int | None = None, keep_arrays: bool = True,
              progress: Progress | None = None) -> list[TrackingResult]: ...
@overload
def run_batch(kind: Literal["formation"], preset: str | Path = "paper",
              overrides: Iterable[Mapping[str, Any]] = ({},), threads: int | None = None, keep_arrays: bool = True,
              progress: Progress | None = None) -> list[FormationResult]: ...
@overload
def run_batch(kind: str, preset: str | Path = "paper",
              overrides: Iterable[Mapping[str, Any]] = ({},), threads: int | None = None, keep_arrays: bool = True,
              progress: Progress | None = None) -> list[TrackingResult] | list[FormationResult]: ...
def run_batch(
    kind: str = "tracking",
    preset: str | Path = "paper",
    overrides: Iterable[Mapping[str, Any]] = ({},),
    threads: int | None = None,
    keep_arrays: bool = True,
    progress: Progress | None = None,
) -> list[TrackingResult] | list[FormationResult]:
    """Many runs of one kind in the compiled engine at once, on a pool of threads with the GIL released.

    Parameters
    ----------
    kind : {"tracking", "formation"}
        Simulation 1 (:func:`run_tracking`) or Simulation 2 (:func:`run_formation`).
    preset : {"paper", "tuned", "robust"} or path
        A preset shipped in the package or a scenario TOML file, the same for every run.
    overrides : iterable of dict
        One run per dict, each as ``overrides`` of :func:`run_tracking` / :func:`run_formation` (dotted paths;
        ``control.eso`` and ``formation.predictor`` switch the ESOs and the predictor).
    threads : int, optional
        Worker threads; ``None`` uses every core; at most 64 are started. The results are identical whatever
        the number.
    keep_arrays : bool
        Each worker thread runs into one record that it reuses and computes the metrics in C++. True copies each
        run's rows into large blocks of memory (8 MB, or one run's arrays if larger, in huge pages where the
        system has them) that its arrays view: a block is freed with the last array that views it, so a result
        kept alone can hold the memory of a few other runs' arrays. False keeps no time series (the arrays are
        ``None``), so that very large batches fit in memory.
    progress : callable, optional
        Called as ``progress(done, total)`` after each chunk of runs.

    Returns
    -------
    list of TrackingResult or list of FormationResult
        One result per run, in the order of `overrides`.

    Raises
    ------
    ScenarioError
        A bad run (named by its index and field), refused before any run starts; this includes a run whose
        record would exceed ``sim.record_budget_mb``.
    RunError
        A run that failed in the engine (e.g. its memory could not be had): ``.run`` is its index, ``.reason``
        what failed; the other workers have stopped and the interpreter is usable.

    Examples
    --------
    >>> runs = run_batch("formation", "tuned", [{"vehicles.1.delay": d} for d in (0.1, 0.2, 0.3)],
    ...                  threads=2)  # doctest: +SKIP
    """
    if kind not in KINDS:
        raise ScenarioError(f"kind = {kind!r} is not one of: {', '.join(KINDS)}")
    check_threads(threads)
    # Names and types are checked here; the ranges and observer stability of every run in parallel, before any
    # run starts (so that a bad run is refused at once, not after the ones before it have flown).
    # The file is read and its cache key checked once for the batch, not once per run (that was most of the
    # serial part of a large batch: 0.3 ms a run on a VM, where the file system's calls are slow).
    base, path = _preset_base(kind, preset)
    runs = [(_variant(kind, base, path, o, 1.0, False), str(preset)) for o in overrides]
    try:
        _core.validate_batch([sc for sc, _ in runs], threads or 0)
    except ValueError as exc:
        raise ScenarioError(f"{preset_path(kind, preset).name}: {exc}") from None
    if kind == "tracking":
        return _run_chunks(kind, preset, runs, _core.simulate_tracking_batch, _tracking_result, threads, keep_arrays,
                           progress)
    return _run_chunks(kind, preset, runs, _core.simulate_formation_batch, _formation_result, threads, keep_arrays,
                       progress)


_Result = TypeVar("_Result", TrackingResult, FormationResult)


def _run_chunks(kind: str, preset: str | Path, runs: list[tuple[Any, str]], simulate: Callable[..., list[Any]],
                convert: Callable[[Any, str, dict[str, Any]], _Result], threads: int | None, keep_arrays: bool,
                progress: Progress | None) -> list[_Result]:
    """The body of :func:`run_batch`: `runs` (scenario, name), checked, in chunks of BATCH_CHUNK."""
    results: list[_Result] = []
    for start in range(0, len(runs), BATCH_CHUNK):
        chunk = runs[start:start + BATCH_CHUNK]
        # The metrics are computed in C++ on the workers: without arrays, nothing is recorded per run.
        try:
            raws = simulate([sc for sc, _ in chunk], threads or 0, validate=False, keep_arrays=keep_arrays)
        except _core.RunError as exc:  # numbered in this chunk: renumber in the batch, name the source
            # .run and .reason are set on the exception where it is raised (bindings); the generated stub
            # (_core.pyi) has a bare RunError, hence getattr
            run: int = start + getattr(exc, "run")
            raise run_error(f"{preset_path(kind, preset).name}: run {run}", run, getattr(exc, "reason")) from None
        results.extend(convert(sc, name, raw) for (sc, name), raw in zip(chunk, raws))
        if progress is not None:
            progress(len(results), len(runs))
    return results


RunError = _core.RunError  #: a run that failed in the engine (e.g. out of memory); ``.run``, ``.reason``


def run_error(where: str, run: int, reason: str) -> RunError:
    """A RunError ``"<where>: <reason>"`` for run number `run` (0-based) of a batch.

    Parameters
    ----------
    where : str
        What ran, e.g. ``"tuned.toml: run 3"``: the message's start.
    run : int
        The run's index in its batch (0-based), set as ``.run``.
    reason : str
        What failed, set as ``.reason``.

    Returns
    -------
    RunError
        The exception, not raised.
    """
    error = RunError(f"{where}: {reason}")
    # the generated stub (_core.pyi) does not list the attributes the bindings give a RunError
    setattr(error, "run", run)
    setattr(error, "reason", reason)
    return error


def _tracking_result(sc: _core.TrackingScenario, name: str, raw: dict[str, Any]) -> TrackingResult:
    """A TrackingResult of the engine's dict `raw` (``_core.simulate_tracking``) of scenario `sc`."""
    # raw["metrics"] is the engine's untyped dict; tests/test_metrics_types.py checks it against the schema
    metrics = cast(TrackingMetrics, {"preset": name, "eso": sc.control.eso, **raw["metrics"]})  # from the engine
    return TrackingResult(
        t=raw["t"], state=raw["state"], measured=raw["measured"], reference=raw["reference"], control=raw["control"],
        rotor_speed=raw["rotor_speed"], disturbance_estimate_x=raw["disturbance_estimate_x"],
        diverged=raw["diverged"], diverged_at=raw["diverged_at"], metrics=metrics, preset=name,
        eso=sc.control.eso, core=sc, gate_rejections=raw["gate_rejections"], gate_reinits=raw["gate_reinits"],
    )


def _formation_result(sc: _core.FormationScenario, name: str, raw: dict[str, Any]) -> FormationResult:
    """A FormationResult of the engine's dict `raw` (``_core.simulate_formation``) of scenario `sc`."""
    fp = sc.formation
    h = fp.station_period(sc.sim.control_period)  # the pair controllers' period
    failed = raw["failed_leader"] + 1 if raw["failed_leader"] >= 0 else None
    new = raw["new_leader"] + 1 if raw["new_leader"] >= 0 else None
    # raw["metrics"] is the engine's untyped dict; tests/test_metrics_types.py checks it against the schema
    metrics = cast(FormationMetrics, {
        "preset": name, "predictor": fp.predictor, **raw["metrics"],  # computed by the compiled engine
        "failed_leader": failed, "failed_at": raw["failed_at"], "leader_after_failure": new,
        "formation_internal_multiplier": [fp.internal_loop_multiplier(c, h) for c in range(4)],
    })
    per_vehicle = ("state", "measured", "reference", "control", "rotor_speed", "lam", "lam_ref")
    shaped: dict[str, _Floats | None]
    failsafe: NDArray[np.bool_] | None
    if raw["t"] is None:  # a batch run without its arrays
        shaped = dict.fromkeys(per_vehicle)
        failsafe = None
    else:
        n, nv = raw["t"].size, raw["vehicles"]
        shaped = {k: raw[k].reshape(n, nv, -1) for k in per_vehicle}
        failsafe = raw["failsafe"].astype(bool)
    return FormationResult(
        t=raw["t"], state=shaped["state"], measured=shaped["measured"], reference=shaped["reference"],
        control=shaped["control"], rotor_speed=shaped["rotor_speed"], lam=shaped["lam"], lam_ref=shaped["lam_ref"],
        leader=raw["leader"], separation=raw["separation"],
        failsafe=failsafe, diverged=raw["diverged"],
        diverged_at=raw["diverged_at"], failed_leader=failed, new_leader=new, metrics=metrics, preset=name,
        predictor=fp.predictor, core=sc, gate_rejections=raw["gate_rejections"], gate_reinits=raw["gate_reinits"],
    )
