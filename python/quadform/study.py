"""Studies on the truth world (``quadform study``): what each way the real vehicle differs from the
controller's model does to both simulations, and where the presets break; and the robustness study of the
paper's ADRC against linear ADRC and PID (``quadform study robustness``, :mod:`quadform.robustness`) and the
tuning procedure of those baselines (``quadform study baselines``, :mod:`quadform.baselines`); and the ground
station's feed-forward against station noise and turning leaders (``quadform study feedforward``,
:mod:`quadform.feedforward`); and the ground station at its own rate (``quadform study station-rate``,
:mod:`quadform.station_rate`).

``quadform study effects [--out DIR] [--threads N] [--seeds S]``

* the *effects* table: one row per effect (the ideal world; mass x0.7 / x1.3; inertia x0.5 / x1.5; motor lag
  20 / 40 ms; drag in still air; moderate Dryden wind; light sensor noise; rigid-body dynamics; all at once),
  for both presets: Simulation 1's steady-state peak-to-peak x/y error (the worse of x and y, t >= 15 s) and
  Simulation 2's worst last-5-s RMS formation error (every pair, interval and axis x, y, z), each with and
  without the tracking controllers' ESOs (``control.eso``; the ground station's formation ESO stays on).
  Effects that draw random numbers (wind, noise, the spread fleet) are run for seeds 0..S-1: the median and
  the worst are reported;
* the *frontier*: for the mass, inertia and thrust-coefficient factors and the motor time constant, the range of
  values over a grid, around the nominal one, for which each preset (with ESOs) still flies each simulation:
  not diverged and Simulation 1's x/y p2p (Simulation 2's worst RMS) within 0.1 m.

Every run goes through :func:`quadform.run_batch` (compiled, all cores, no arrays kept). The tables are printed
as markdown and, with ``--out``, written as ``effects.md`` and ``effects.json``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any, TypedDict

from . import baselines, feedforward, robustness, station_rate
from ._format import LENGTH, markdown_table, number
from ._help import plain
from .api import FormationResult, TrackingResult, run_batch
from .metrics import worst_case

#: Moderate turbulence of MIL-HDBK-1797 (W_20 = 30 kt: sigma_w = 1.54 m/s) on a 3 m/s mean wind, through drag.
DRAG = [0.1, 0.1, 0.1]
SENSOR_NOISE = {"sensors.position_std": 0.01, "sensors.velocity_std": 0.02, "sensors.attitude_std_deg": 0.5,
                "sensors.rate_std_deg": 1.0}
MODERATE_WIND = {"wind.model": "dryden", "wind.mean": [3.0, 0.0, 0.0], "wind.turbulence": 1.54, "truth.drag": DRAG}

#: (label, overrides, draws random numbers)
EFFECTS: list[tuple[str, dict[str, Any], bool]] = [
    ("ideal world (the paper's)", {}, False),
    ("mass x0.7", {"truth.mass_scale": 0.7}, False),
    ("mass x1.3", {"truth.mass_scale": 1.3}, False),
    ("inertia x0.5", {"truth.inertia_scale": [0.5, 0.5, 0.5]}, False),
    ("inertia x1.5", {"truth.inertia_scale": [1.5, 1.5, 1.5]}, False),
    ("motor lag 20 ms", {"truth.motor_time_constant": 0.02}, False),
    ("motor lag 40 ms", {"truth.motor_time_constant": 0.04}, False),
    ("drag 0.1 N s^2/m^2, still air", {"truth.drag": DRAG}, False),
    ("light wind (Dryden 0.77 m/s on 3 m/s, drag 0.1)", {**MODERATE_WIND, "wind.turbulence": 0.77}, True),
    ("moderate wind (Dryden 1.54 m/s on 3 m/s, drag 0.1)", MODERATE_WIND, True),
    ("sensor noise (1 cm, 2 cm/s, 0.5 deg, 1 deg/s)", SENSOR_NOISE, True),
    ("rigid-body dynamics", {"truth.dynamics": "rigid_body"}, False),
    ("fleet spread +-10 % (every factor)", {"truth.spread": 0.1}, True),
    ("all of: mass x1.3, inertia x1.5, lag 20 ms, wind, noise, rigid body",
     {"truth.mass_scale": 1.3, "truth.inertia_scale": [1.5, 1.5, 1.5], "truth.motor_time_constant": 0.02,
      **MODERATE_WIND, **SENSOR_NOISE, "truth.dynamics": "rigid_body"}, True),
]

#: (field, label, grid) of the frontier
FRONTIER: list[tuple[str, str, list[float]]] = [
    ("truth.mass_scale", "mass factor", [0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.2, 1.4, 1.6, 1.8, 2.0, 2.2, 2.4]),
    ("truth.inertia_scale", "inertia factor (all axes)", [0.1, 0.2, 0.3, 0.5, 0.7, 1.0, 1.5, 2.0, 3.0, 4.0, 6.0, 8.0]),
    ("truth.thrust_coefficient_scale", "thrust-coefficient factor",
     [0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.2, 1.4, 1.6, 1.8, 2.0]),
    ("truth.motor_time_constant", "motor time constant [s]",
     [0.0, 0.01, 0.02, 0.03, 0.04, 0.05, 0.06, 0.08, 0.1, 0.15, 0.2]),
]
FLIES = 0.1  #: [m] the frontier's bound on Simulation 1's p2p and Simulation 2's worst RMS

PRESETS = ("paper", "tuned")


def tracking_error(run: TrackingResult) -> float | None:
    """The worse of x and y steady-state peak-to-peak [m]; None for a diverged run or no window."""
    if run.diverged:
        return None
    values: list[float | None] = [run.metrics["axes"][a]["p2p_ss"] for a in ("x", "y")]
    measured = [v for v in values if v is not None]
    return None if len(measured) < len(values) else max(measured)


def formation_error(run: FormationResult) -> float | None:
    """The worst last-5-s RMS over every pair, interval and axis x, y, z [m]; None for a diverged run."""
    if run.diverged:
        return None
    rms: float | None = worst_case(run.metrics)["rms_last5"]
    return rms


#: One run of a cell: its error (:func:`tracking_error` or :func:`formation_error`) and when it diverged (or None).
_Run = tuple[float | None, float | None]


class Cell(TypedDict):
    """One cell of the effects table, over the seeds it ran (:func:`_value`)."""

    runs: int
    median: float | None  #: [m] of the errors measured; None: none was
    worst: float | None
    diverged: int
    not_measured: int  #: runs that did not diverge but have no error (no window)
    diverged_at: float | None  #: [s] the earliest divergence


class EffectRow(TypedDict):
    """One row of the effects table (:func:`effects`): its cells by ``"<kind>/<preset>/<eso|no_eso>"``."""

    effect: str
    overrides: dict[str, Any]
    cells: dict[str, Cell]


class FrontierRow(TypedDict):
    """One field, simulation and preset of the frontier (:func:`frontier`): each grid value's error and whether
    it flies."""

    field: str
    label: str
    kind: str
    preset: str
    grid: list[float]
    error: list[float | None]
    flies: list[bool]


def _value(runs: list[_Run]) -> Cell:
    """Over the seeds of one cell: the median and the worst error, how many diverged and the first time."""
    errors = sorted(r[0] for r in runs if r[0] is not None)
    diverged = [r[1] for r in runs if r[1] is not None]
    n = len(errors)
    median = None if n == 0 else (errors[n // 2] if n % 2 else 0.5 * (errors[n // 2 - 1] + errors[n // 2]))
    return {"runs": len(runs), "median": median, "worst": errors[-1] if errors else None,
            "diverged": len(diverged), "not_measured": len(runs) - n - len(diverged),
            "diverged_at": min(diverged) if diverged else None}


def _batch(kind: str, preset: str, overrides: list[dict[str, Any]], threads: int | None) -> list[_Run]:
    runs = run_batch(kind, preset, overrides, threads=threads, keep_arrays=False)
    return [(tracking_error(r) if isinstance(r, TrackingResult) else formation_error(r),
             r.diverged_at if r.diverged else None) for r in runs]


def effects(seeds: int = 5, threads: int | None = None) -> list[EffectRow]:
    """One dict per effect: ``{"effect", "overrides", ("tracking"|"formation", preset, eso): value}``."""
    cases = []  # (effect index, seed)
    for i, (_, _, random) in enumerate(EFFECTS):
        for seed in range(seeds if random else 1):
            cases.append((i, seed))
    rows: list[EffectRow] = [{"effect": label, "overrides": over, "cells": {}} for label, over, _ in EFFECTS]
    for kind in ("tracking", "formation"):
        for preset in PRESETS:
            for eso in (True, False):
                overrides = [{**EFFECTS[i][1], "control.eso": eso, "sim.seed": seed} for i, seed in cases]
                results = _batch(kind, preset, overrides, threads)
                for i, _ in enumerate(EFFECTS):
                    mine = [res for (j, _), res in zip(cases, results) if j == i]
                    rows[i]["cells"][f"{kind}/{preset}/{'eso' if eso else 'no_eso'}"] = _value(mine)
    return rows


def frontier(threads: int | None = None) -> list[FrontierRow]:
    """Per field, preset and simulation (ESOs on): whether each grid value flies (module docstring)."""
    out: list[FrontierRow] = []
    for field, label, grid in FRONTIER:
        values = [[v, v, v] if field == "truth.inertia_scale" else v for v in grid]
        for kind in ("tracking", "formation"):
            for preset in PRESETS:
                errors = [e for e, _ in _batch(kind, preset, [{field: v} for v in values], threads)]
                out.append({"field": field, "label": label, "kind": kind, "preset": preset, "grid": grid,
                            "error": errors, "flies": [e is not None and e <= FLIES for e in errors]})
    return out


def _length(x: float) -> str:
    """A length below 1 m in mm without its unit (the tables' note names it), from 1 m on in m."""
    return number(x, **LENGTH).removesuffix(" mm")


def _cell(value: Cell) -> str:
    parts = []
    median, worst = value["median"], value["worst"]
    if median is not None:  # then so is the worst
        parts.append(_length(median))
        if value["runs"] > 1 and worst is not None and worst > 1.05 * median:
            parts.append(f"(worst {_length(worst)})")
    if value["diverged"]:
        some = "" if value["diverged"] == value["runs"] else f" in {value['diverged']}/{value['runs']}"
        parts.append(f"diverges{some} ({value['diverged_at']:.1f} s)")
    return " ".join(parts) if parts else "-"


def _flying_range(row: FrontierRow) -> str:
    """The contiguous range of grid values around 1 (the nominal) that fly, and its neighbours that do not."""
    grid, flies = row["grid"], row["flies"]
    nominal = min(range(len(grid)), key=lambda i: abs(grid[i] - (0.0 if row["field"] == "truth.motor_time_constant"
                                                                 else 1.0)))
    if not flies[nominal]:
        return "does not fly at the nominal value"
    lo = hi = nominal
    while lo > 0 and flies[lo - 1]:
        lo -= 1
    while hi + 1 < len(grid) and flies[hi + 1]:
        hi += 1
    low = f"{grid[lo]:g}" + (f" (fails at {grid[lo - 1]:g})" if lo > 0 else " (grid edge)")
    high = f"{grid[hi]:g}" + (f" (fails at {grid[hi + 1]:g})" if hi + 1 < len(grid) else " (grid edge)")
    return f"{low} .. {high}"


def effects_markdown(rows: list[EffectRow], seeds: int) -> str:
    head = ["effect"] + [f"{p} S{s} {e}" for s in (1, 2) for p in PRESETS for e in ("ESO", "no ESO")]
    table = []
    for row in rows:
        cells = [row["cells"][f"{k}/{p}/{e}"] for k in ("tracking", "formation") for p in PRESETS
                 for e in ("eso", "no_eso")]
        table.append([row["effect"]] + [_cell(c) for c in cells])
    note = (f"S1: Simulation 1, the worse of x and y steady-state peak-to-peak error [mm] (t >= 15 s). S2: "
            f"Simulation 2, the worst last-5-s RMS formation error [mm] over every pair, interval and axis x, y, z. "
            f"ESO / no ESO: the vehicles' tracking ESOs (the ground station's stays on). Effects with random "
            f"numbers: the median over seeds 0..{seeds - 1} (the worst in brackets when it is 5 % worse).")
    return markdown_table(head, table) + "\n" + note + "\n"


def frontier_markdown(rows: list[FrontierRow]) -> str:
    columns = [(k, p) for k in ("tracking", "formation") for p in PRESETS]
    head = [f"{p} S{1 if k == 'tracking' else 2}" for k, p in columns]
    table = []
    for field, label, _ in FRONTIER:
        cells = [_flying_range(r) for k, p in columns for r in rows
                 if r["field"] == field and r["kind"] == k and r["preset"] == p]
        table.append([label, *cells])
    note = (f"The range of grid values around the nominal one that fly: the run does not diverge and Simulation 1's "
            f"x/y p2p (S1) or Simulation 2's worst last-5-s RMS (S2) is within {FLIES:g} m; ESOs on, the rest of "
            f"the world ideal; in brackets the first grid value beyond that fails.")
    return markdown_table(["true / nominal", *head], table) + "\n" + note + "\n"


def _positive_int(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"{text} is out of range: allowed an integer >= 1")
    return value


def _nonneg_int(text: str) -> int:
    value = int(text)
    if not 0 <= value < 2**62:
        raise argparse.ArgumentTypeError(f"{text} is out of range: allowed an integer in [0, 2^62)")
    return value


def _severity(text: str) -> float:
    value = float(text)
    if not 0.0 < value <= 1.0:
        raise argparse.ArgumentTypeError(f"{text} is out of range: allowed (0, 1]")
    return value


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="quadform study", description=plain(__doc__),
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="study", required=True)
    e = sub.add_parser("effects", help="what each truth-world effect does to both presets; where they break")
    e.add_argument("--out", help="write effects.md and effects.json into this folder")
    e.add_argument("--threads", type=_positive_int, help="worker threads (default: every core)")
    e.add_argument("--seeds", type=_positive_int, default=5, help="seeds of the random effects (default 5)")
    r = sub.add_parser("robustness", help="ADRC against linear ADRC and PID on seeded draws of vehicle and weather",
                       description=plain(robustness.__doc__), formatter_class=argparse.RawDescriptionHelpFormatter)
    r.add_argument("--sim", choices=("tracking", "formation", "both"), default="both",
                   help="which simulation (default both)")
    r.add_argument("--runs", type=_positive_int, default=200, help="draws per simulation (default 200)")
    r.add_argument("--seed", type=_nonneg_int, default=0, help="seed of the draws (default 0)")
    r.add_argument("--severity", type=_severity, default=1.0,
                   help="scale every range of the draws, (0, 1] (default 1: the study's ranges)")
    r.add_argument("--frontier", action="store_true", help="also run severities 0.25, 0.5, 0.75, 1")
    r.add_argument("--threads", type=_positive_int, help="worker threads (default: every core)")
    r.add_argument("--dask", metavar="ADDRESS", help="run the chunks on this dask.distributed scheduler")
    r.add_argument("--out", help="write the CSV, JSON, markdown and figures into this folder")
    r.add_argument("--resume", action="store_true",
                   help="keep the runs already in --out's robustness_runs.csv (checked to be this study's), run the rest")
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    f = sub.add_parser("feedforward", help="station noise and fast, turning leaders against the ground station's "
                       "feed-forward", description=plain(feedforward.__doc__),
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    f.add_argument("--out", help="write feedforward.md and feedforward.json into this folder")
    s = sub.add_parser("station-rate", help="the ground station at its own period (formation.period) and the "
                       "paper preset's two causes of failure", description=plain(station_rate.__doc__),
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    s.add_argument("--out", help="write station_rate.md and station_rate.json into this folder")
    b = sub.add_parser("baselines", help="rerun the tuning procedure of the linear ADRC and PID baselines",
                       description=plain(baselines.__doc__), formatter_class=argparse.RawDescriptionHelpFormatter)
    b.add_argument("--kind", choices=("ladrc", "pid", "both"), default="both", help="which baseline (default both)")
    b.add_argument("--threads", type=_positive_int, help="worker threads (default: every core)")
    b.add_argument("--robust", action="store_true", help="the robust presets' procedure (the study's first draws)")
    b.add_argument("--out", help="write baselines.json (every grid point) into this folder")
    args = p.parse_args(argv)
    out = Path(args.out) if args.out else None
    if getattr(args, "resume", False) and out is None:
        print("quadform study: error: --resume needs --out (the folder of the table to resume)", file=sys.stderr)
        return 2
    if out is not None:
        try:  # checked before any run
            out.mkdir(parents=True, exist_ok=True)
            (out / ".write_check").write_text("")
            (out / ".write_check").unlink()
        except OSError as exc:
            print(f"quadform study: error: --out {out}: cannot write there ({exc.strerror})", file=sys.stderr)
            return 2
    if args.study == "robustness":
        return robustness.run_cli(args)
    tables = {"feedforward": (feedforward, "feedforward"), "station-rate": (station_rate, "station_rate")}
    if args.study in tables:  # a study of one table: study(), text(), write() and its two files
        module, stem = tables[args.study]
        result = module.study()
        print(module.text(result))
        if out is not None:
            module.write(result, out)
            print(f"written to {out}/{stem}.md and {stem}.json")
        return 0
    if args.study == "baselines":
        kinds = ("ladrc", "pid") if args.kind == "both" else (args.kind,)
        results = [baselines.tune(k, args.threads, robust=args.robust) for k in kinds]
        for result in results:
            n_ok = sum(row["admissible"] for row in result["rows"])
            best = result["best"]
            print(f"{result['kind']}: {len(result['rows'])} grid points, {n_ok} admissible (x settles within "
                  f"{result['settling_max']:.2f} s = {baselines.SETTLING_FACTOR:g} x the tuned ADRC's "
                  f"{result['adrc_settling']:.2f} s)")
            if best is not None:
                p2p, score = best["p2p_nominal"], best["score"]
                assert p2p is not None and score is not None  # the chosen point is admissible: both measured
                print(f"  chosen {best['point']}: x/y p2p {p2p * 1000:.1f} mm nominal, score "
                      f"{score * 1000:.1f} mm; x settles in {best['settling']:.2f} s")
            print(baselines.toml_section(result))
        if out is not None:
            (out / "baselines.json").write_text(json.dumps(results, indent=1, allow_nan=False) + "\n")
            print(f"written to {out}/baselines.json")
        return 0
    rows = effects(args.seeds, args.threads)
    edges = frontier(args.threads)
    text = ("## What each effect does (Simulation 1 and 2, both presets)\n\n" + effects_markdown(rows, args.seeds)
            + "\n## Where each preset breaks\n\n" + frontier_markdown(edges))
    print(text)
    if out is not None:
        (out / "effects.md").write_text(text)
        payload: dict[str, Any] = {"seeds": args.seeds, "effects": rows, "frontier": edges}
        (out / "effects.json").write_text(json.dumps(payload, indent=1, allow_nan=False,
                                                     default=lambda x: None if math.isnan(x) else x) + "\n")
        print(f"written to {out}/")
    return 0


if __name__ == "__main__":
    sys.exit(main())
