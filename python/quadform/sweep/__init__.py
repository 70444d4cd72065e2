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

The modules: :mod:`.grid` (the axes and the grid), :mod:`.runner` (running it in chunks, locally or on dask),
:mod:`.checkpoint` (the table written as the runs finish, resumed), :mod:`.cells` (a value as CSV text and back),
:mod:`.progress` (the progress bar), :mod:`.output` (CSV, Parquet, markdown), :mod:`.figure` (the plot),
:mod:`.margin` (the delay-margin verdict) and :mod:`.command` (``quadform sweep``).
"""

from .cells import cell_value
from .checkpoint import CsvTable, SweepInterrupted
from .command import DEFAULT_METRIC, build_parser, check_writable, main
from .figure import plot
from .grid import (
    SPECIAL_AXES,
    Axis,
    Grid,
    _as_axes,  # noqa: F401 (the tests use it)
    build_grid,
    grid_points,
    parse_axis,
    point_overrides,
    preset_delays,
)
from .margin import DELAY_MARGIN_PREDICTOR, DELAY_MARGIN_TAU_SCALES, delay_margin, delay_margin_text, settles
from .output import columns, csv_path, markdown_table, write_csv, write_parquet, write_table
from .progress import Progress
from .runner import (
    DEFAULT_CHUNK,
    FORMATION_METRICS,
    TRACKING_METRICS,
    result_row,
    run_chunk,
    run_grid,
    run_sweep,
    table_columns,
)

__all__ = [
    "SPECIAL_AXES", "FORMATION_METRICS", "TRACKING_METRICS", "DEFAULT_METRIC", "DEFAULT_CHUNK",
    "DELAY_MARGIN_TAU_SCALES", "DELAY_MARGIN_PREDICTOR", "Axis", "parse_axis", "preset_delays", "grid_points",
    "point_overrides", "Grid", "build_grid", "result_row", "run_chunk", "Progress", "run_grid", "run_sweep",
    "columns", "table_columns", "cell_value", "SweepInterrupted", "CsvTable", "write_csv", "write_parquet",
    "csv_path", "write_table", "plot", "markdown_table", "settles", "delay_margin", "delay_margin_text",
    "build_parser", "check_writable", "main",
]
