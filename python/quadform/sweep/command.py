"""``quadform sweep ...``: the command line of :mod:`quadform.sweep` (``grid`` and ``delay-margin``)."""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from .._help import plain
from ..scenarios import ScenarioError, parse_set
from .figure import plot
from .grid import Axis, parse_axis, preset_delays
from .margin import DELAY_MARGIN_PREDICTOR, DELAY_MARGIN_TAU_SCALES, delay_margin, delay_margin_text
from .output import _parquet_if_named, csv_path, markdown_table
from .runner import DEFAULT_CHUNK, FORMATION_METRICS, TRACKING_METRICS, run_sweep

DEFAULT_METRIC = {"formation": "rms_last5", "tracking": "x_p2p_ss"}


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
    doc = sys.modules[__package__].__doc__  # the package's docstring (None under python -OO)
    summary = None if doc is None else doc.split("\n\n")[0]
    p = argparse.ArgumentParser(prog="quadform sweep", description=plain(summary))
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


def _run_and_write(args: argparse.Namespace, kind: str,
                   axes: list[Axis]) -> tuple[list[dict[str, Any]], list[Path], Path, float]:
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


def _cmd_grid(args: argparse.Namespace) -> int:
    axes = [parse_axis(a) for a in args.axis]
    _check_metric(args.kind, args.metric)
    rows, files, png, elapsed = _run_and_write(args, args.kind, axes)
    print(markdown_table(rows), end="")
    print(f"{len(rows)} runs in {elapsed:.2f} s; table: {', '.join(map(str, files))}; plot: {png}")
    return 0


def _cmd_delay_margin(args: argparse.Namespace) -> int:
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
