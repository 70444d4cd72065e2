"""Running a grid: each chunk of runs as one :func:`quadform.run_batch` call, locally or as a dask task, its rows
in the order of the grid and, with a table, written as they finish and resumed (:func:`run_grid`,
:func:`run_sweep`)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Mapping, TypeVar

from ..scenarios import ScenarioError
from .cells import _text, cell_value
from .checkpoint import CsvTable
from .grid import AxesLike, Grid, build_grid
from .progress import Progress

FORMATION_METRICS = ("t_within_coarse", "t_within_fine", "rms_last5", "overshoot", "min_separation", "collisions",
                     "ground_violation_at")
TRACKING_METRICS = ("x_p2p_ss", "y_p2p_ss", "z_p2p_ss", "x_settling_time_2pct", "max_tilt_deg", "ground_violation_at")
DEFAULT_CHUNK = 64

if TYPE_CHECKING:  # at run time imported where used: dask.distributed is optional, quadform.api loads the engine
    from distributed import Client, Future

    from ..api import FormationResult, TrackingResult

T = TypeVar("T")


def result_row(result: TrackingResult | FormationResult) -> dict[str, Any]:
    """The metrics row of one run (plain values: bool, float, None)."""
    from ..api import FormationResult
    from ..metrics import worst_case

    row: dict[str, Any] = {"diverged": bool(result.diverged),
                           "diverged_at": None if result.diverged_at is None else float(result.diverged_at)}
    if isinstance(result, FormationResult):
        w: Mapping[str, object] = worst_case(result.metrics)  # read by the names of FORMATION_METRICS
        for key in FORMATION_METRICS[:4]:
            row[key] = w[key]
        row["min_separation"] = result.metrics["min_separation"]
        row["collisions"] = result.metrics["collisions"]
    else:
        axes = result.metrics["axes"]
        row.update(x_p2p_ss=axes["x"]["p2p_ss"], y_p2p_ss=axes["y"]["p2p_ss"], z_p2p_ss=axes["z"]["p2p_ss"],
                   x_settling_time_2pct=axes["x"]["settling_time_2pct"], max_tilt_deg=result.metrics["max_tilt_deg"])
    row["ground_violation_at"] = result.metrics["ground_violation_at"]
    return row


def run_chunk(kind: str, preset: str, overrides: list[dict[str, Any]], threads: int | None = None,
              progress: Callable[[int, int], None] | None = None) -> list[dict[str, Any]]:
    """Run one chunk of a sweep as ONE :func:`quadform.run_batch` call and return its metrics rows (plain
    dicts, in the order of `overrides`). The function the dask workers run."""
    from ..api import run_batch

    results = run_batch(kind, preset, overrides=overrides, threads=threads, keep_arrays=False, progress=progress)
    return [result_row(r) for r in results]


def _chunks(items: list[T], size: int) -> list[list[T]]:
    return [items[i:i + size] for i in range(0, len(items), size)]


def _dask_client(address: Any) -> tuple[Client, bool]:
    try:
        import distributed
    except ImportError:
        raise ValueError("--dask needs dask.distributed, which is not installed: "
                         "pip install 'quadform[sweep]' (or \"dask[distributed]\")") from None
    if isinstance(address, distributed.Client):
        return address, False
    try:
        return distributed.Client(address, timeout="20s"), True
    except (OSError, TimeoutError, ValueError) as exc:
        raise ValueError(f"--dask {address}: cannot connect to the scheduler: "
                         f"{str(exc).splitlines()[0] if str(exc) else type(exc).__name__}") from None


def run_grid(grid: Grid, threads: int | None = None, chunk: int = DEFAULT_CHUNK, dask: Any = None,
             progress: Callable[[int, int], None] | None = None,
             on_rows: Callable[[list[dict[str, Any]]], None] | None = None,
             table: str | Path | None = None, resume: bool = False) -> list[dict[str, Any]]:
    """Run every point of `grid` and return one row per run: the axis values, then the metrics.

    `chunk` runs go to one :func:`run_batch` call (locally) or one dask task (`dask`: a scheduler address or
    a ``distributed.Client``); the rows are the same either way, in the order of the grid. `on_rows(rows)` is
    called with each chunk's rows once it and every chunk before it have finished (so in the order of the grid).

    `table`: a CSV file written as the runs finish (:class:`CsvTable`; the module docstring): the header before
    the first run, then each chunk's rows, flushed. An existing file is overwritten unless `resume`: then its rows
    (checked to be this grid's first points; ScenarioError naming the file and the difference if not) are read
    back instead of run, and the rest are appended. With a table, a KeyboardInterrupt leaves the rows finished so
    far in it and is raised as :class:`SweepInterrupted` (how many runs it holds).
    """
    if isinstance(chunk, bool) or not isinstance(chunk, int) or chunk < 1:
        raise ScenarioError(f"chunk = {chunk!r} is out of range: allowed an integer >= 1")
    if threads is not None and (isinstance(threads, bool) or not isinstance(threads, int) or threads < 1):
        raise ScenarioError(f"threads = {threads!r} is out of range: allowed an integer >= 1, or None (all cores)")
    if table is None:
        return _run_chunks(grid, threads, chunk, dask, progress, on_rows)
    cols = table_columns(grid)
    names = [a.name for a in grid.axes]

    def parse(i: int, cells: dict[str, str]) -> dict[str, Any]:
        return {**grid.points[i], **{c: cell_value(c, cells[c]) for c in cols[len(names):]}}

    keys = [[_text(p[n]) for n in names] for p in grid.points]
    with CsvTable(table, cols, names, keys, resume=resume, parse=parse) as out:
        rows = list(out.done)
        k, total = len(rows), len(grid.points)

        def write(new: list[dict[str, Any]]) -> None:
            out.append([_text(r[c]) for c in cols] for r in new)
            if on_rows is not None:
                on_rows(new)

        rest = Grid(grid.kind, grid.preset, grid.axes, grid.points[k:], grid.overrides[k:])
        cb = None if progress is None else (lambda done, _n: progress(k + done, total))
        return rows + _run_chunks(rest, threads, chunk, dask, cb, write)


def _run_chunks(grid: Grid, threads: int | None, chunk: int, dask: Any,
                progress: Callable[[int, int], None] | None,
                on_rows: Callable[[list[dict[str, Any]]], None] | None) -> list[dict[str, Any]]:
    """:func:`run_grid` without a table. A chunk that finishes before an earlier one (dask) is held until every
    chunk before it has finished, so that `on_rows` sees the rows in the order of the grid."""
    total = len(grid.overrides)
    parts = _chunks(grid.overrides, chunk)
    rows: list[dict[str, Any]] = []
    held: dict[int, list[dict[str, Any]]] = {}
    next_chunk = 0

    def finished(i: int, metrics: list[dict[str, Any]]) -> None:
        nonlocal next_chunk
        points = grid.points[i * chunk:i * chunk + len(parts[i])]
        if len(metrics) != len(points):
            raise RuntimeError(f"sweep: {len(metrics)} rows for the {len(points)} runs of chunk {i}")
        held[i] = [{**p, **m} for p, m in zip(points, metrics)]
        while next_chunk in held:
            new = held.pop(next_chunk)
            next_chunk += 1
            rows.extend(new)
            if on_rows is not None:
                on_rows(new)

    if dask is None:
        for i, part in enumerate(parts):
            cb = None if progress is None else (lambda done, _n, b=i * chunk: progress(b + done, total))
            finished(i, run_chunk(grid.kind, grid.preset, part, threads, cb))
    elif parts:
        client, own = _dask_client(dask)
        futures: list[Future[list[dict[str, Any]]]] = []
        try:
            from distributed import as_completed

            n = len(parts)
            futures = client.map(run_chunk, [grid.kind] * n, [grid.preset] * n, parts, [threads] * n, pure=False)
            index = {f.key: i for i, f in enumerate(futures)}
            done = 0
            for f in as_completed(futures):
                i = index[f.key]
                metrics = f.result()  # recomputed by the scheduler if the worker holding it was lost
                done += len(parts[i])
                if progress is not None:
                    progress(done, total)
                finished(i, metrics)
        except BaseException:
            if not own:  # the caller's cluster: drop the chunks no one will collect
                client.cancel(futures)
            raise
        finally:
            if own:
                client.close()
    if len(rows) != total:
        raise RuntimeError(f"sweep: {len(rows)} rows for {total} runs")
    return rows


def run_sweep(kind: str, preset: str | Path, axes: AxesLike, base: Mapping[str, Any] | None = None,
              threads: int | None = None, chunk: int = DEFAULT_CHUNK, dask: Any = None, quiet: bool = True,
              table: str | Path | None = None, resume: bool = False) -> list[dict[str, Any]]:
    """Build, check and run a grid (see :func:`build_grid`, :func:`run_grid`, which also says what `table` and
    `resume` do); the rows, one per run."""
    grid = build_grid(kind, preset, axes, base)
    bar = Progress(len(grid.overrides), quiet=quiet)
    try:
        return run_grid(grid, threads=threads, chunk=chunk, dask=dask, progress=bar, table=table, resume=resume)
    finally:
        bar.close()


def table_columns(grid: Grid) -> list[str]:
    """The columns of a grid's rows and table: the axes, then the metrics of its kind (as :func:`result_row`)."""
    metrics = FORMATION_METRICS if grid.kind == "formation" else TRACKING_METRICS
    return [*(a.name for a in grid.axes), "diverged", "diverged_at", *metrics]
