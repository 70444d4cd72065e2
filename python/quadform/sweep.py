"""``quadform sweep``: a grid of runs on the compiled batch engine, written as a table and a plot.

A grid is the cartesian product of named axes. Each axis is a dotted override path (``formation.k``,
``vehicles.1.delay``, ``control.eso``, ...) with a list of values, or one of the special axes

* ``tau_scale``: multiplies every vehicle's link delay of the preset (formation runs; expanded into
  ``vehicles.<i>.delay`` overrides, so it gives the same runs as ``run_formation(tau_scale=...)``);
* ``seed``: ``sim.seed``.

On an axis whose field is a fixed-size array (``formation.k``, one entry per channel x y z psi) a single
number sets every entry: ``formation.k=0.5,0.6`` runs k = [0.5]*4 and [0.6]*4 (a list value sets it as given).

The runs go to :func:`quadform.run_batch` in chunks, locally or, with ``--dask ADDRESS``, one chunk per
dask.distributed task (:func:`run_chunk`); the runs are deterministic, so the table is the same either way and
whatever the chunking. One row per run: the axis values, ``diverged``, ``diverged_at`` and

* formation runs: the worst case over every pair, interval and axis x, y, z (:func:`quadform.metrics.worst_case`)
  of ``t_within_coarse``, ``t_within_fine``, ``rms_last5``, ``overshoot``, and ``min_separation``;
* tracking runs: ``x_p2p_ss``, ``y_p2p_ss``, ``z_p2p_ss`` and ``x_settling_time_2pct``.

No work is lost. ``--out`` is checked before the first run. The table (``--out/<table>``, CSV) is written as the
runs finish (:class:`CsvTable`): the header before the first run, then each chunk's rows, flushed, in the order of
the grid. With dask, chunks finish out of order; a chunk that finishes early is held until every chunk before it
has finished, so that the file is always the grid's first runs and, once complete, the same byte for byte as a
table written at the end (there is no run-index column). A Ctrl-C leaves the rows of the chunks finished so far,
as complete lines, and says so on one line (exit 130); a killed process leaves them too, perhaps followed by an
incomplete line. ``--resume`` reads them back: the header must be the sweep's and each row's axis values those of
the grid's point at its place (else one line naming the file and the first difference, exit 2). It then runs the
rest and appends them, and a finished table runs nothing. Only the axis values are checked, so resume with the
same ``--kind``, ``--preset`` and ``--set``. Without ``--resume`` an existing table is overwritten. The chunks
held when a dask sweep is interrupted are lost and run again on resume. Parquet (``--table NAME.parquet``) is
written from every row at the end.

Commands (``quadform sweep ...``)::

    quadform sweep delay-margin [--out DIR] [--threads N] [--dask ADDRESS] [--chunk N] [--resume] [--quiet]
        [--metric M]
    quadform sweep grid --kind formation --preset tuned --axis formation.k=0.5,0.6,0.7 --axis tau_scale=1,2 \\
        [--axis seed=0,1,2] [--set sim.duration=20] [--out DIR] [--table NAME.csv|NAME.parquet] [--resume] ...

``delay-margin`` is the tuned Simulation 2 over tau_scale in 0.5..4 with each delay compensation
(``formation.predictor`` = smith, paper, none); its summary (the largest tau_scale at which the run does not
diverge and every switch settles within 0.1 m, per compensation) is printed and written beside the table as ``<table stem>_summary.json``.
"""

from __future__ import annotations

import argparse
import contextlib
import csv
import io
import itertools
import json
import math
import os
import signal
import sys
import tempfile
import threading
import time
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Iterable, Iterator, Mapping, Sequence

from ._help import plain
from .scenarios import ScenarioError, parse_set, toml_value

SPECIAL_AXES = ("tau_scale", "seed")
FORMATION_METRICS = ("t_within_coarse", "t_within_fine", "rms_last5", "overshoot", "min_separation", "collisions",
                     "ground_violation_at")
TRACKING_METRICS = ("x_p2p_ss", "y_p2p_ss", "z_p2p_ss", "x_settling_time_2pct", "max_tilt_deg", "ground_violation_at")
DEFAULT_METRIC = {"formation": "rms_last5", "tracking": "x_p2p_ss"}
DEFAULT_CHUNK = 64

#: the first sweep shipped: tuned Simulation 2, link delays x0.5 .. x4, each delay compensation
DELAY_MARGIN_TAU_SCALES = (0.5, 1, 1.5, 2, 2.5, 3, 3.33, 4)  #: 3.33: 0.5 s on vehicle 2
DELAY_MARGIN_PREDICTOR = ("smith", "paper", "none")  #: every formation.predictor


@dataclass(frozen=True)
class Axis:
    """One axis of a grid: a dotted override path (or ``tau_scale`` / ``seed``) and its values."""

    name: str
    values: tuple


def parse_axis(text: str) -> Axis:
    """``"formation.k=0.5,0.6,0.7"`` (the CLI's ``--axis``) as an Axis; the values are TOML values, like
    ``--set`` (numbers, true/false, quoted strings, lists: ``formation.k=[0.5,0.5,0.5,0.5],[0.7,0.7,0.7,0.7]``)."""
    path, sep, rest = text.partition("=")
    path = path.strip()
    if not sep or not path or not rest.strip():
        raise ScenarioError(f"--axis {text!r}: expected path=value,value,..., e.g. formation.k=0.5,0.6,0.7")
    try:
        values = toml_value(f"[{rest.strip()}]")
    except tomllib.TOMLDecodeError:
        raise ScenarioError(
            f"--axis {text!r}: {rest.strip()!r} is not a comma-separated list of numbers, true/false, "
            f"lists or quoted strings"
        ) from None
    return Axis(path, tuple(values))


def _as_axes(axes: Iterable[Axis | str | tuple[str, Sequence]] | Mapping[str, Sequence]) -> list[Axis]:
    if isinstance(axes, Mapping):
        axes = list(axes.items())
    out = []
    for a in axes:
        if isinstance(a, Axis):
            out.append(a)
        elif isinstance(a, str):
            out.append(parse_axis(a))
        else:
            name, values = a
            if isinstance(values, (str, bytes)) or not isinstance(values, Iterable):
                raise ScenarioError(f"axis {name!r}: expected a list of values, got {values!r}")
            out.append(Axis(str(name), tuple(values)))
    return out


def _check_axes(kind: str, axes: list[Axis]) -> None:
    if not axes:
        raise ScenarioError("a sweep needs at least one axis (--axis path=value,value,...)")
    seen: set[str] = set()
    for a in axes:
        if not a.name or any(not part for part in a.name.split(".")):
            raise ScenarioError(f"axis {a.name!r}: not a dotted path such as 'formation.k', nor tau_scale or seed")
        if a.name in seen:
            raise ScenarioError(f"axis {a.name!r} is given twice")
        seen.add(a.name)
        if not a.values:
            raise ScenarioError(f"axis {a.name!r} has no values")
    if "tau_scale" in seen:
        if kind != "formation":
            raise ScenarioError("axis 'tau_scale' applies to formation runs only (it scales the link delays)")
        clash = [a.name for a in axes if a.name == "vehicles" or a.name.startswith("vehicles.")]
        if clash:
            raise ScenarioError(f"axis 'tau_scale' sets every vehicle's delay; it cannot be combined with {clash[0]!r}")
        for v in next(a for a in axes if a.name == "tau_scale").values:
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not v >= 0.0 or not math.isfinite(v):
                raise ScenarioError(f"axis 'tau_scale': value {v!r} is out of range: allowed a number in [0, inf)")
    if "seed" in seen and "sim.seed" in seen:
        raise ScenarioError("axes 'seed' and 'sim.seed' are the same field; give one of them")


def preset_delays(preset: str | Path, base: Mapping[str, Any] | None = None) -> list[float]:
    """The link delay of every vehicle of a formation preset (with the fixed overrides `base`), in order."""
    from .api import scenario

    return [v.delay for v in scenario("formation", preset, dict(base or {}))[0].vehicles]


def grid_points(axes: list[Axis]) -> list[dict[str, Any]]:
    """The cartesian product of the axes, first axis slowest: one ``{axis name: value}`` per run."""
    return [dict(zip([a.name for a in axes], combo)) for combo in itertools.product(*[a.values for a in axes])]


def _array_sizes(kind: str, preset: str, base: Mapping[str, Any], names: Iterable[str]) -> dict[str, int]:
    """The axes whose field is a fixed-size array of numbers (``formation.k``: one per channel x y z psi), with
    its size; a single number on such an axis sets every entry (``formation.k=0.5`` is ``[0.5, 0.5, 0.5, 0.5]``)."""
    import numpy as np

    from .api import scenario

    obj = scenario(kind, preset, dict(base))[0]
    sizes = {}
    for name in names:
        value: Any = obj
        for part in name.split("."):
            if isinstance(value, list) and part.isdigit() and int(part) < len(value):
                value = value[int(part)]
            elif not isinstance(value, (list, np.ndarray)) and hasattr(type(value), part):
                value = getattr(value, part)
            else:
                value = None  # an unknown path: reported by the scenario check
                break
        if isinstance(value, np.ndarray) and value.ndim == 1:
            sizes[name] = int(value.size)
    return sizes


def point_overrides(point: Mapping[str, Any], base: Mapping[str, Any] | None = None,
                    delays: Sequence[float] | None = None,
                    array_sizes: Mapping[str, int] | None = None) -> dict[str, Any]:
    """The overrides of one grid point: the fixed ones `base`, then each axis (``tau_scale`` expanded into
    ``vehicles.<i>.delay = delays[i] * tau_scale``, ``seed`` into ``sim.seed``, a number on an axis of
    `array_sizes` repeated into a list of that size)."""
    out = dict(base or {})
    for name, value in point.items():
        if name == "tau_scale":
            if delays is None:
                raise ScenarioError("axis 'tau_scale' needs the preset's delays")
            for i, d in enumerate(delays):
                out[f"vehicles.{i}.delay"] = d * value
        elif name == "seed":
            out["sim.seed"] = value
        elif array_sizes and name in array_sizes and isinstance(value, (int, float)) and not isinstance(value, bool):
            out[name] = [value] * array_sizes[name]
        else:
            out[name] = value
    return out


@dataclass
class Grid:
    """A validated grid: the axes, one point and one overrides dict per run (same order)."""

    kind: str
    preset: str
    axes: list[Axis]
    points: list[dict[str, Any]]
    overrides: list[dict[str, Any]]


def build_grid(kind: str, preset: str | Path, axes, base: Mapping[str, Any] | None = None) -> Grid:
    """Expand and check a grid: every run's scenario is built (cheaply, without running it), so that a bad
    path, type or value is a ValueError naming the axis before anything runs."""
    from .api import KINDS, scenario

    if kind not in KINDS:
        raise ScenarioError(f"kind = {kind!r} is not one of: {', '.join(KINDS)}")
    axes = _as_axes(axes)
    _check_axes(kind, axes)
    preset = str(preset)
    base = dict(base or {})
    try:
        scenario(kind, preset, base)
    except ScenarioError as exc:
        raise ScenarioError(f"--set: {exc}") from None
    delays = preset_delays(preset, base) if any(a.name == "tau_scale" for a in axes) else None
    sizes = _array_sizes(kind, preset, base, [a.name for a in axes if a.name not in SPECIAL_AXES])
    # Check each value of each axis once (with the other axes at their first value), then every run.
    first = {a.name: a.values[0] for a in axes}
    for a in axes:
        for v in a.values:
            try:
                scenario(kind, preset, point_overrides({**first, a.name: v}, base, delays, sizes))
            except ScenarioError as exc:
                raise ScenarioError(f"axis {a.name}={_text(v)}: {exc}") from None
    points = grid_points(axes)
    overrides = [point_overrides(p, base, delays, sizes) for p in points]
    for p, o in zip(points, overrides):
        try:
            scenario(kind, preset, o)
        except ScenarioError as exc:
            where = ", ".join(f"{k}={_text(v)}" for k, v in p.items())
            raise ScenarioError(f"grid point {where}: {exc}") from None
    return Grid(kind, preset, axes, points, overrides)


def result_row(result) -> dict[str, Any]:
    """The metrics row of one run (plain values: bool, float, None)."""
    from .api import FormationResult
    from .metrics import worst_case

    row: dict[str, Any] = {"diverged": bool(result.diverged),
                           "diverged_at": None if result.diverged_at is None else float(result.diverged_at)}
    if isinstance(result, FormationResult):
        w = worst_case(result.metrics)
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


def run_chunk(kind: str, preset: str, overrides: list[dict], threads: int | None = None,
              progress: Callable[[int, int], None] | None = None) -> list[dict]:
    """Run one chunk of a sweep as ONE :func:`quadform.run_batch` call and return its metrics rows (plain
    dicts, in the order of `overrides`). The function the dask workers run."""
    from .api import run_batch

    results = run_batch(kind, preset, overrides=overrides, threads=threads, keep_arrays=False, progress=progress)
    return [result_row(r) for r in results]


class Progress:
    """A one-line progress bar on stderr; silent when stderr is not a terminal or when quiet."""

    def __init__(self, total: int, quiet: bool = False, stream=None, label: str = "sweep"):
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = not quiet and total > 0 and getattr(self.stream, "isatty", lambda: False)()
        self.total, self.label, self.start = total, label, time.perf_counter()

    def __call__(self, done: int, total: int | None = None) -> None:
        if not self.enabled:
            return
        total = total or self.total
        width = 30
        filled = int(width * done / total) if total else width
        elapsed = time.perf_counter() - self.start
        eta = f", {elapsed / done * (total - done):.0f} s left" if 0 < done < total else ""
        self.stream.write(f"\r{self.label} [{'#' * filled}{'.' * (width - filled)}] {done}/{total} runs, "
                          f"{elapsed:.1f} s{eta}   ")
        self.stream.flush()

    def close(self) -> None:
        if self.enabled:
            self.stream.write("\n")
            self.stream.flush()


def _chunks(items: list, size: int) -> list[list]:
    return [items[i:i + size] for i in range(0, len(items), size)]


def _dask_client(address: Any):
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
             on_rows: Callable[[list[dict]], None] | None = None,
             table: str | Path | None = None, resume: bool = False) -> list[dict]:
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

    def parse(i: int, cells: dict[str, str]) -> dict:
        return {**grid.points[i], **{c: cell_value(c, cells[c]) for c in cols[len(names):]}}

    keys = [[_text(p[n]) for n in names] for p in grid.points]
    with CsvTable(table, cols, names, keys, resume=resume, parse=parse) as out:
        rows = list(out.done)
        k, total = len(rows), len(grid.points)

        def write(new: list[dict]) -> None:
            out.append([_text(r[c]) for c in cols] for r in new)
            if on_rows is not None:
                on_rows(new)

        rest = Grid(grid.kind, grid.preset, grid.axes, grid.points[k:], grid.overrides[k:])
        cb = None if progress is None else (lambda done, _n: progress(k + done, total))
        return rows + _run_chunks(rest, threads, chunk, dask, cb, write)


def _run_chunks(grid: Grid, threads: int | None, chunk: int, dask: Any,
                progress: Callable[[int, int], None] | None,
                on_rows: Callable[[list[dict]], None] | None) -> list[dict]:
    """:func:`run_grid` without a table. A chunk that finishes before an earlier one (dask) is held until every
    chunk before it has finished, so that `on_rows` sees the rows in the order of the grid."""
    total = len(grid.overrides)
    parts = _chunks(grid.overrides, chunk)
    rows: list[dict] = []
    held: dict[int, list[dict]] = {}
    next_chunk = 0

    def finished(i: int, metrics: list[dict]) -> None:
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
        futures: list = []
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


def run_sweep(kind: str, preset: str | Path, axes, base: Mapping[str, Any] | None = None, threads: int | None = None,
              chunk: int = DEFAULT_CHUNK, dask: Any = None, quiet: bool = True,
              table: str | Path | None = None, resume: bool = False) -> list[dict]:
    """Build, check and run a grid (see :func:`build_grid`, :func:`run_grid`, which also says what `table` and
    `resume` do); the rows, one per run."""
    grid = build_grid(kind, preset, axes, base)
    bar = Progress(len(grid.overrides), quiet=quiet)
    try:
        return run_grid(grid, threads=threads, chunk=chunk, dask=dask, progress=bar, table=table, resume=resume)
    finally:
        bar.close()


# ---------------------------------------------------------------------------------------------------- output


def _text(value: Any) -> str:
    """A value as written in the CSV: TOML-like booleans, full-precision floats, empty for None."""
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, (list, tuple)):
        return json.dumps(list(value))
    return str(value)


def columns(rows: list[dict]) -> list[str]:
    cols: list[str] = []
    for r in rows:
        cols += [k for k in r if k not in cols]
    return cols


def table_columns(grid: Grid) -> list[str]:
    """The columns of a grid's rows and table: the axes, then the metrics of its kind (as :func:`result_row`)."""
    metrics = FORMATION_METRICS if grid.kind == "formation" else TRACKING_METRICS
    return [*(a.name for a in grid.axes), "diverged", "diverged_at", *metrics]


def cell_value(column: str, text: str) -> Any:
    """A metric's cell read back: None (empty), a bool (``true``/``false`` as :func:`_text` writes them, or
    ``True``/``False``), an int or a float (written with ``repr``, so read back exactly)."""
    if text == "":
        return None
    if text.lower() in ("true", "false"):
        return text.lower() == "true"
    try:
        return int(text)
    except ValueError:
        pass
    try:
        return float(text)
    except ValueError:
        raise ValueError(f"{column} = {text!r} is not a value this table holds (a number, true/false or empty)") \
            from None


class SweepInterrupted(KeyboardInterrupt):
    """A Ctrl-C during runs written to a table: `done` of the `total` runs are in `path` (whole rows), and
    ``--resume`` (``resume=True``) runs the rest."""

    def __init__(self, done: int, total: int, path: Path):
        super().__init__(f"interrupted after {done} of {total} runs; table: {path} (resume with --resume)")
        self.done, self.total, self.path = done, total, path


@contextlib.contextmanager
def _ctrl_c_held() -> Iterator[None]:
    """Hold a Ctrl-C (SIGINT) off until the block ends, then raise it, so that a table's rows are written and
    counted whole. Only in the main thread under Python's own handler; elsewhere the block runs as it is."""
    if (threading.current_thread() is not threading.main_thread()
            or signal.getsignal(signal.SIGINT) is not signal.default_int_handler):
        yield
        return
    caught: list[int] = []
    signal.signal(signal.SIGINT, lambda signum, _frame: caught.append(signum))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, signal.default_int_handler)
        if caught:
            raise KeyboardInterrupt


class CsvTable:
    """A CSV table written as its rows arrive, so that runs that have finished are never lost.

    Opening it writes the header, before any run, over any file there. With `resume` an existing file is read
    instead and appended to: its header must be `header` and row i's `key` columns must read `keys[i]` (the
    expected text, one list for every row of the complete table), else a ScenarioError names the file and the
    first difference; an incomplete last line (a process killed while writing) is dropped. :attr:`done` holds
    the rows read, as ``parse(i, {column: text})`` (a ValueError from it is a ScenarioError naming the file and
    the row). :meth:`append` writes rows in one write and flushes them with Ctrl-C held off, so the file holds
    whole lines and :attr:`rows` counts them. As a context manager it closes the file, and a KeyboardInterrupt
    inside is raised as :class:`SweepInterrupted`.
    """

    def __init__(self, path: str | Path, header: Sequence[str], key: Sequence[str], keys: Sequence[Sequence[str]],
                 resume: bool = False, parse: Callable[[int, dict[str, str]], Any] | None = None,
                 lineterminator: str = "\n"):
        self.path, self.header, self.total = Path(path), list(header), len(keys)
        self.lineterminator = lineterminator
        self.done: list = []
        appending = resume and self.path.exists() and self._read(list(key), keys, parse)
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._file = open(self.path, "a" if appending else "w", newline="", encoding="utf-8")
        except OSError as exc:
            raise ScenarioError(f"table {str(self.path)!r}: cannot be written: {exc.strerror or exc}") from None
        self.rows = len(self.done)
        if not appending:
            self._write([self.header])

    def _read(self, key: list[str], keys: Sequence[Sequence[str]],
              parse: Callable[[int, dict[str, str]], Any] | None) -> bool:
        """Check and read the file (see the class); False when it holds no whole line (start it again)."""
        where = f"--resume: {self.path}"
        try:
            data = self.path.read_bytes()
            whole = data.rfind(b"\n") + 1
            lines = list(csv.reader(io.StringIO(data[:whole].decode("utf-8"), newline="")))
        except (OSError, UnicodeDecodeError, csv.Error) as exc:
            raise ScenarioError(f"{where}: cannot be read as a CSV table: {getattr(exc, 'strerror', None) or exc}") \
                from None
        if not lines:
            return False
        head, *body = lines
        if head != self.header:
            raise ScenarioError(f"{where}: {_first_difference(head, self.header)}; the table is from another sweep")
        where_key = [self.header.index(k) for k in key]
        for i, (cells, want) in enumerate(zip(body, keys)):
            if len(cells) != len(self.header):
                raise ScenarioError(f"{where}: row {i + 1} has {len(cells)} cells for {len(self.header)} columns")
            diff = [(k, cells[j], w) for k, j, w in zip(key, where_key, want) if cells[j] != w]
            if diff:
                k, got, w = diff[0]
                more = f" (and {len(diff) - 1} more columns differ)" if len(diff) > 1 else ""
                raise ScenarioError(f"{where}: row {i + 1} has {k} = {got} where this sweep's run {i + 1} has "
                                    f"{k} = {w}{more}; the table is from another grid")
        if len(body) > len(keys):
            raise ScenarioError(f"{where}: {len(body)} rows, more than this sweep's {len(keys)} runs; "
                                f"the table is from another grid")
        for i, cells in enumerate(body):
            row = dict(zip(self.header, cells))
            try:
                self.done.append(row if parse is None else parse(i, row))
            except ValueError as exc:
                raise ScenarioError(f"{where}: row {i + 1}: {exc}") from None
        if whole < len(data):
            os.truncate(self.path, whole)
        return True

    def _write(self, rows: Iterable[Sequence[str]]) -> None:
        text = io.StringIO()
        csv.writer(text, lineterminator=self.lineterminator).writerows(rows)
        self._file.write(text.getvalue())
        self._file.flush()

    def append(self, rows: Iterable[Sequence[str]]) -> None:
        """Write `rows` (each the text of every column, in order) and flush them: whole lines, even on Ctrl-C."""
        rows = list(rows)
        with _ctrl_c_held():
            self._write(rows)
            self.rows += len(rows)

    def close(self) -> None:
        self._file.close()

    def __enter__(self) -> "CsvTable":
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        self.close()
        if isinstance(exc, KeyboardInterrupt) and not isinstance(exc, SweepInterrupted):
            raise SweepInterrupted(self.rows, self.total, self.path) from None


def _first_difference(got: list[str], want: list[str]) -> str:
    """Where a table's header departs from the expected one, in words."""
    if not got:
        return "its first line is empty"
    i = next((i for i, (a, b) in enumerate(zip(got, want)) if a != b), min(len(got), len(want)))
    if i < len(got) and i < len(want):
        return f"column {i + 1} is {got[i]!r} where this sweep's is {want[i]!r}"
    if i < len(want):
        return f"its columns end after {got[-1]!r} where this sweep's go on with {want[i]!r}"
    return f"column {i + 1} {got[i]!r} is not one of this sweep's {len(want)} columns"


def write_csv(rows: list[dict], path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    cols = columns(rows)
    with open(path, "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(cols)
        for r in rows:
            w.writerow([_text(r.get(c)) for c in cols])
    return path


def write_parquet(rows: list[dict], path: Path) -> Path | None:
    """Parquet through pyarrow when it is importable (lists written as JSON text); None otherwise."""
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return None
    cols = columns(rows)
    data = {}
    for c in cols:
        vals = [r.get(c) for r in rows]
        if any(isinstance(v, (list, tuple)) for v in vals):
            vals = [None if v is None else json.dumps(list(v)) if isinstance(v, (list, tuple)) else str(v)
                    for v in vals]
        data[c] = vals
    path.parent.mkdir(parents=True, exist_ok=True)
    pq.write_table(pa.table(data), path)
    return path


def csv_path(path: str | Path) -> Path:
    """The CSV of a table name: `path`, or its ``.csv`` sibling when `path` ends ``.parquet``."""
    path = Path(path)
    return path.with_suffix(".csv") if path.suffix == ".parquet" else path


def _parquet_if_named(rows: list[dict], path: Path) -> list[Path]:
    """The Parquet table when `path` ends ``.parquet`` and pyarrow is importable: ``[path]``; else nothing."""
    if path.suffix != ".parquet":
        return []
    if write_parquet(rows, path) is None:
        print(f"sweep: pyarrow is not installed; {path.name} not written (CSV only)", file=sys.stderr)
        return []
    return [path]


def write_table(rows: list[dict], path: str | Path) -> list[Path]:
    """The table as CSV (always: :func:`csv_path`) and as Parquet when `path` ends ``.parquet`` and pyarrow is
    importable. Returns the files written, CSV first."""
    return [write_csv(rows, csv_path(path)), *_parquet_if_named(rows, Path(path))]


def _number(v: Any) -> float:
    if v is None:
        return math.nan
    if isinstance(v, bool):
        return float(v)
    return float(v) if isinstance(v, (int, float)) else math.nan


def plot(rows: list[dict], axes: list[Axis], metric: str, path: str | Path, title: str | None = None) -> Path:
    """PNG of `metric` against the first axis, one line per combination of the other axes; a diverged run
    is marked with a red cross, a missing value (e.g. a time never reached) leaves a gap."""
    from .plotting import agg_figure

    axis_names = [a.name for a in axes]
    allowed = [c for c in columns(rows) if c not in axis_names]
    if metric not in allowed:
        raise ScenarioError(f"--metric {metric!r}: not a column of this sweep; one of: {', '.join(allowed)}")
    first = axes[0]
    numeric = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in first.values)
    xpos = {_text(v): (float(v) if numeric else float(i)) for i, v in enumerate(first.values)}
    others = axes[1:]
    fig = agg_figure(figsize=(7.5, 4.5))
    ax = fig.subplots()
    ys_all = []
    for combo in itertools.product(*[a.values for a in others]):
        key = dict(zip([a.name for a in others], combo))
        sel = [r for r in rows if all(_text(r[k]) == _text(v) for k, v in key.items())]
        xs = [xpos[_text(r[first.name])] for r in sel]
        ys = [_number(r.get(metric)) for r in sel]
        ys_all += [y for y in ys if math.isfinite(y)]
        label = ", ".join(f"{k}={_text(v)}" for k, v in key.items()) or None
        (line,) = ax.plot(xs, ys, marker="o", label=label)
        bad = [(x, y) for x, y, r in zip(xs, ys, sel) if r.get("diverged")]
        if bad:
            ax.plot([b[0] for b in bad], [b[1] for b in bad], "x", color="red", markersize=10, mew=2)
    positive = [y for y in ys_all if y > 0]
    if positive and len(positive) == len(ys_all) and max(positive) / min(positive) > 100:
        ax.set_yscale("log")
    if not numeric:
        ax.set_xticks(list(xpos.values()), list(xpos.keys()))
    ax.set_xlabel(first.name)
    ax.set_ylabel(metric)
    ax.grid(True, alpha=0.3)
    if others:
        ax.legend(fontsize=8)
    ax.set_title(title or f"{metric} vs {first.name}" + (" (x: diverged)" if any(r.get("diverged") for r in rows) else ""))
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    return path


def _fmt(v: Any) -> str:
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.4g}"
    if isinstance(v, (list, tuple)):
        return json.dumps(list(v))
    return str(v)


def markdown_table(rows: list[dict]) -> str:
    cols = columns(rows)
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    lines += ["| " + " | ".join(_fmt(r.get(c)) for c in cols) + " |" for r in rows]
    return "\n".join(lines) + "\n"


# ------------------------------------------------------------------------------------------- delay margin


def settles(row: Mapping[str, Any]) -> bool:
    """The delay-margin criterion: the run does not diverge and every switch settles within 0.1 m (the worst
    time to 0.1 m over every pair, interval and axis x, y, z is reached)."""
    return not row.get("diverged") and row.get("t_within_coarse") is not None


def delay_margin(rows: Iterable[Mapping[str, Any]], axis: str = "tau_scale",
                 by: str = "formation.predictor") -> dict:
    """Per value of `by` (the delay compensation), from the sweep's rows:

    * ``delay_margin``: the largest `axis` value whose run passes :func:`settles` (None: none does);
    * ``stable_up_to``: the largest value below which every run passes (None: the smallest fails), which is
      smaller than the margin when the loop fails at some delay and recovers at a larger one;
    * ``first_failure``: the smallest value whose run fails (None: none fails);
    * ``runs``: each value with its verdict, in increasing order.
    Keys of the result are ``by``'s values as text (``"smith"``, ``"paper"``, ``"none"``; a boolean sweep's
    ``"true"``, ``"false"``).
    """
    groups: dict[str, list[tuple[float, bool]]] = {}
    for r in rows:
        groups.setdefault(_text(r[by]), []).append((r[axis], settles(r)))
    out = {}
    for key, runs in groups.items():
        runs.sort(key=lambda p: p[0])
        ok = [s for s, good in runs if good]
        fail = [s for s, good in runs if not good]
        below = [s for s, good in runs if not fail or s < fail[0]]
        out[key] = {
            "delay_margin": max(ok) if ok else None,
            "stable_up_to": max(below) if below else None,
            "first_failure": fail[0] if fail else None,
            "runs": [{axis: s, "settles": good} for s, good in runs],
        }
    return out


def delay_margin_text(summary: dict, delays: Sequence[float]) -> str:
    longest = max(delays) if delays else 0.0
    lines = [f"delay margin (tuned Simulation 2; link delays {', '.join(f'{d:g}' for d in delays)} s scaled by "
             f"tau_scale; criterion: no divergence and every switch within 0.1 m):"]
    for key, s in summary["predictor"].items():
        name = "predictor on " if key == "true" else "predictor off" if key == "false" else f"predictor {key}"
        m = s["delay_margin"]
        text = "none (fails at every tau_scale)" if m is None else \
            f"tau_scale {m:g} (longest delay {longest * m:.3g} s)"
        extra = []
        if s["first_failure"] is not None:
            extra.append(f"first failure at tau_scale {s['first_failure']:g}")
        if m is not None and s["stable_up_to"] != m:
            extra.append(f"every run settles only up to tau_scale {_fmt(s['stable_up_to'])}")
        lines.append(f"  {name}: {text}" + (f"; {'; '.join(extra)}" if extra else ""))
    return "\n".join(lines)


# ------------------------------------------------------------------------------------------------ command


def _add_run_options(p: argparse.ArgumentParser, default_table: str) -> None:
    p.add_argument("--set", action="append", metavar="PATH=VALUE", help="a fixed override of every run")
    p.add_argument("--out", default="out/sweep", help="output folder (default: out/sweep)")
    p.add_argument("--table", default=default_table, metavar="NAME",
                   help=f"table file name in --out (default {default_table}); NAME.parquet also writes Parquet "
                        f"when pyarrow is installed (the CSV is always written)")
    p.add_argument("--threads", type=int, metavar="N", help="threads per run_batch call (default: every core)")
    p.add_argument("--dask", metavar="ADDRESS", help="run the chunks on this dask.distributed scheduler")
    p.add_argument("--chunk", type=int, default=DEFAULT_CHUNK, metavar="N",
                   help=f"runs per run_batch call / dask task (default {DEFAULT_CHUNK})")
    p.add_argument("--resume", action="store_true",
                   help="keep the rows already in the table (checked to be this grid's first runs), run the rest")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--metric", metavar="NAME", help="the column plotted against the first axis")


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="quadform sweep", description=plain(__doc__.split("\n\n")[0]))
    sub = p.add_subparsers(dest="sweep", required=True)
    d = sub.add_parser("delay-margin", help="tuned Simulation 2 over tau_scale 0.5..4, each delay compensation")
    d.add_argument("--preset", default="tuned", help="formation preset or file (default: tuned)")
    _add_run_options(d, "delay_margin.csv")
    g = sub.add_parser("grid", help="any grid of overrides")
    g.add_argument("--kind", choices=("formation", "tracking"), default="formation")
    g.add_argument("--preset", default="tuned", help="paper, tuned, or a scenario TOML file (default: tuned)")
    g.add_argument("--axis", action="append", required=True, metavar="PATH=V1,V2,...",
                   help="an axis of the grid (repeat for more); PATH is a dotted override path, tau_scale or seed")
    _add_run_options(g, "sweep.csv")
    return p


def check_writable(folder: Path, option: str = "--out") -> None:
    """Create `folder` and check that a file can be written in it, before any run (so that no work is lost)."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as exc:
        raise ScenarioError(f"{option} {str(folder)!r}: cannot be written: {exc.strerror or exc}") from None


def _run_and_write(args, kind: str, axes: list[Axis]) -> tuple[list[dict], list[Path], Path, float]:
    base = parse_set(args.set)
    out = Path(args.out)
    check_writable(out)
    t0 = time.perf_counter()
    rows = run_sweep(kind, args.preset, axes, base, threads=args.threads, chunk=args.chunk, dask=args.dask,
                     quiet=args.quiet, table=csv_path(out / args.table), resume=args.resume)
    elapsed = time.perf_counter() - t0
    files = [csv_path(out / args.table), *_parquet_if_named(rows, out / args.table)]
    png = plot(rows, axes, args.metric or DEFAULT_METRIC[kind], files[0].with_suffix(".png"),
               title=f"{kind} '{args.preset}': {args.metric or DEFAULT_METRIC[kind]} vs {axes[0].name}")
    return rows, files, png, elapsed


def _check_metric(kind: str, metric: str | None) -> None:
    allowed = ("diverged", "diverged_at", *(FORMATION_METRICS if kind == "formation" else TRACKING_METRICS))
    if metric is not None and metric not in allowed:
        raise ScenarioError(f"--metric {metric!r}: not a column of this sweep; one of: {', '.join(allowed)}")


def _cmd_grid(args) -> int:
    axes = [parse_axis(a) for a in args.axis]
    _check_metric(args.kind, args.metric)
    rows, files, png, elapsed = _run_and_write(args, args.kind, axes)
    print(markdown_table(rows), end="")
    print(f"{len(rows)} runs in {elapsed:.2f} s; table: {', '.join(map(str, files))}; plot: {png}")
    return 0


def _cmd_delay_margin(args) -> int:
    axes = [Axis("tau_scale", DELAY_MARGIN_TAU_SCALES), Axis("formation.predictor", DELAY_MARGIN_PREDICTOR)]
    for axis in axes:
        if axis.name in parse_set(args.set):
            raise ScenarioError(f"--set {axis.name}: the delay-margin sweep sets it itself (its axis); drop it")
    _check_metric("formation", args.metric)
    rows, files, png, elapsed = _run_and_write(args, "formation", axes)
    delays = preset_delays(args.preset, parse_set(args.set))
    summary = {
        "sweep": "delay-margin", "kind": "formation", "preset": str(args.preset), "overrides": parse_set(args.set),
        "criterion": "not diverged and worst t_within_coarse (every pair, interval, axis x y z) reached",
        "delays_s": delays, "tau_scales": list(DELAY_MARGIN_TAU_SCALES),
        "predictor": delay_margin(rows), "table": files[0].name, "runs": len(rows),
        "elapsed_s": round(elapsed, 3),
    }
    path = files[0].with_name(files[0].stem + "_summary.json")
    path.write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
    print(markdown_table(rows), end="")
    print(delay_margin_text(summary, delays))
    print(f"{len(rows)} runs in {elapsed:.2f} s; table: {', '.join(map(str, files))}; summary: {path}; plot: {png}")
    return 0


def main(argv: list[str] | None = None) -> int:
    """``quadform sweep ...``; a ValueError (bad axis, path, value) propagates (``quadform`` prints it on one
    line and exits 2), and so does a Ctrl-C as :class:`SweepInterrupted` (one line, exit 130)."""
    args = build_parser().parse_args(argv)
    return _cmd_delay_margin(args) if args.sweep == "delay-margin" else _cmd_grid(args)


if __name__ == "__main__":
    from .cli import main as quadform_main

    sys.exit(quadform_main(["sweep", *sys.argv[1:]]))
