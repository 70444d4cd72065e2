"""The robustness study (``quadform study robustness``): the paper's ADRC against the controllers people would
fly instead, on the same seeded draws of vehicles and weather (a paired comparison).

Each draw is one real vehicle (or fleet) and one day's weather, none of which the controllers are told:

* the truth: mass x U(0.7, 1.3), inertia x U(0.5, 1.5) per axis, thrust coefficient x U(0.9, 1.1), each
  vehicle of a formation within +-U(0, 0.1) of those factors (``truth.spread``), motor time constant U(0, 40) ms,
  rigid-body dynamics, drag U(0.02, 0.05) N s^2/m^2 (0.5 rho C_d A of a 1 kg quadrotor);
* the wind: Dryden turbulence from light to moderate (sigma_w U(0.77, 1.54) m/s, MIL-HDBK-1797) on a mean wind
  of U(0, 5) m/s from a uniform direction, through the drag; the paper's gusts on top (in a formation each
  vehicle its own phase, ``disturbance.independent``);
* small sensor noise: U(0, 1) x (5 mm, 2 cm/s, 0.2 deg, 1 deg/s) on position, velocity, attitude and rates;
* ``sim.seed``: the realisation of the spread, the turbulence and the noise.

Every controller of :data:`CONTROLLERS` flies every draw, on the batch engine (locally on every core, or one
chunk per dask task). Metrics per run: Simulation 1, the worse of the x and y steady-state peak-to-peak error
(t >= 15 s, the paper's gust metric), x's 2 % settling time, the largest tilt; Simulation 2, the worst time to
within 0.1 m over every switch (pair, interval, axis x y z), the worst last-5-s RMS, collisions.

``quadform study robustness [--sim tracking|formation|both] [--runs N] [--seed S] [--severity S] [--frontier]
[--threads N] [--dask ADDRESS] [--out DIR] [--resume] [--quiet]`` writes ``robustness_runs.csv`` (every run,
written as the runs finish like a sweep's table: a Ctrl-C keeps them and ``--resume`` runs only the rest),
``robustness_summary.json`` (per controller: median, 95th percentile and worst of each metric, divergence and
collision counts, the targets), ``robustness_<sim>.png`` (the distribution per controller) and
``robustness.md`` (the table); ``--frontier`` adds the study at severities 0.25, 0.5, 0.75 and 1 (every range
scaled, :func:`draws`), ``robustness_frontier.md`` / ``.json``. :func:`study` and :func:`frontier` return the
same data.
"""

from __future__ import annotations

import argparse
import contextlib
import csv
import json
import math
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from ._format import LENGTH, markdown_table, number
from .sweep import Axis, CsvTable, Grid, Progress, cell_value, run_grid

SIMS = ("tracking", "formation")

#: (name, preset, overrides): every controller flies every draw: the paper's ADRC with the tuned gains and without
#: its ESOs, the baselines with the gains of their tuning procedure (quadform.baselines), and each kind with the
#: robust presets' gains (the ADRC's found on the study's draws, the baselines' by the robust procedure).
CONTROLLERS: list[tuple[str, str, dict[str, Any]]] = [
    ("adrc (tuned)", "tuned", {}),
    ("adrc (tuned), no ESO", "tuned", {"control.eso": False}),
    ("ladrc (tuned)", "tuned", {"control.kind": "ladrc"}),
    ("pid (tuned)", "tuned", {"control.kind": "pid"}),
    ("adrc (robust)", "robust", {}),
    ("ladrc (robust)", "robust", {"control.kind": "ladrc"}),
    ("pid (robust)", "robust", {"control.kind": "pid"}),
]

SENSOR_LEVELS = {"sensors.position_std": 0.005, "sensors.velocity_std": 0.02, "sensors.attitude_std_deg": 0.2,
                 "sensors.rate_std_deg": 1.0}

#: Targets of the robust preset: Simulation 1's 95th percentile x/y p2p; Simulation 2's fraction of
#: draws with every switch within 0.1 m in 10 s and its 95th percentile worst last-5-s RMS.
TARGET_P2P = 0.05
TARGET_SWITCH_S = 10.0
TARGET_SWITCH_SHARE = 0.95
TARGET_RMS = 0.05

#: The metrics of each simulation: (key, label, unit), smaller is better for every one.
METRICS = {
    "tracking": [("xy_p2p", "x/y p2p (t >= 15 s)", "m"), ("x_settling", "x 2 % settling", "s"),
                 ("max_tilt_deg", "max tilt", "deg")],
    "formation": [("t_switch", "worst time to 0.1 m", "s"), ("rms_last5", "worst last-5-s RMS", "m"),
                  ("collisions", "collision rows", "")],
}


def draws(runs: int, seed: int = 0, severity: float = 1.0) -> list[dict[str, Any]]:
    """`runs` draws of the truth world (module docstring), the same for a seed on every machine. `severity`
    in (0, 1] scales every range about the nominal vehicle and calm air (the mismatch factors' half-widths, the
    motor lag, the spread, the turbulence, the mean wind, the noise) on the same underlying random numbers, so
    that draw i at severity 0.5 is draw i at severity 1 made half as far from the model."""
    if not 0.0 < severity <= 1.0:
        raise ValueError(f"severity = {severity!r} is out of range: allowed (0, 1]")
    rng = np.random.default_rng([seed, 0x51AD])
    s = float(severity)

    def around(u: float, half: float) -> float:  # 1 +- half, as U(1 - half, 1 + half) at severity 1
        return float((1.0 - half * s) + (2.0 * half * s) * u)

    out = []
    for i in range(runs):
        speed, heading, level = rng.uniform(0.0, 1.0), rng.uniform(0.0, 2 * math.pi), rng.uniform(0.0, 1.0)
        drag = float(rng.uniform(0.02, 0.05))
        mass, inertia, k_t = rng.uniform(0.0, 1.0), rng.uniform(0.0, 1.0, 3), rng.uniform(0.0, 1.0)
        spread, lag, turbulence = rng.uniform(0.0, 1.0), rng.uniform(0.0, 1.0), rng.uniform(0.0, 1.0)
        wind = 5.0 * s * speed
        d = {
            "truth.mass_scale": around(mass, 0.3),
            "truth.inertia_scale": [around(u, 0.5) for u in inertia],
            "truth.thrust_coefficient_scale": around(k_t, 0.1),
            "truth.spread": float(0.1 * s * spread),
            "truth.motor_time_constant": float(0.04 * s * lag),
            "truth.dynamics": "rigid_body",
            "truth.drag": [drag, drag, drag],
            "wind.model": "dryden",
            "wind.turbulence": float(s * (0.77 + 0.77 * turbulence)),
            "wind.mean": [float(wind * math.cos(heading)), float(wind * math.sin(heading)), 0.0],
            **{k: float(s * level * v) for k, v in SENSOR_LEVELS.items()},
            "sim.seed": int(seed) * 1_000_003 + i,
        }
        out.append(d)
    return out


def _run_metrics(sim: str, row: dict[str, Any]) -> dict[str, Any]:
    """The study's metrics of one run from its sweep row (None: not measured, e.g. diverged)."""
    if sim == "tracking":
        p2p = [row["x_p2p_ss"], row["y_p2p_ss"]]
        return {"diverged": row["diverged"], "xy_p2p": None if row["diverged"] or None in p2p else max(p2p),
                "x_settling": None if row["diverged"] else row["x_settling_time_2pct"],
                "max_tilt_deg": row["max_tilt_deg"], "ground_violation_at": row["ground_violation_at"]}
    return {"diverged": row["diverged"], "t_switch": None if row["diverged"] else row["t_within_coarse"],
            "rms_last5": None if row["diverged"] else row["rms_last5"], "collisions": row["collisions"],
            "ground_violation_at": row["ground_violation_at"]}


def _percentile(values: list[float | None], q: float) -> float:
    """The q-th percentile with a run that was not measured counted as worse than every other (inf)."""
    v = np.array([math.inf if x is None else float(x) for x in values])
    return float(np.percentile(v, q, method="higher")) if v.size else math.nan


def summarise(runs: list[dict[str, Any]]) -> dict[str, Any]:
    """Per simulation and controller: median, 95th percentile and worst of each metric, counts, targets."""
    out: dict[str, Any] = {}
    for sim in SIMS:
        mine = [r for r in runs if r["sim"] == sim]
        if not mine:
            continue
        out[sim] = {}
        for name, _, _ in CONTROLLERS:
            rows = [r for r in mine if r["controller"] == name]
            s: dict[str, Any] = {"runs": len(rows), "diverged": sum(r["diverged"] for r in rows),
                                 "ground_violations": sum(r["ground_violation_at"] is not None for r in rows)}
            for key, _, _ in METRICS[sim]:
                values = [r[key] for r in rows]
                s[key] = {"median": _percentile(values, 50), "p95": _percentile(values, 95),
                          "worst": _percentile(values, 100)}
            if sim == "tracking":
                s["meets_target"] = s["diverged"] == 0 and s["xy_p2p"]["p95"] <= TARGET_P2P
            else:
                s["runs_with_collisions"] = sum(r["collisions"] > 0 for r in rows)
                ok = [r["t_switch"] is not None and r["t_switch"] <= TARGET_SWITCH_S for r in rows]
                s["share_switches_within_10s"] = sum(ok) / len(rows)
                s["meets_target"] = (s["diverged"] == 0 and s["runs_with_collisions"] == 0
                                     and s["share_switches_within_10s"] >= TARGET_SWITCH_SHARE
                                     and s["rms_last5"]["p95"] <= TARGET_RMS)
            out[sim][name] = s
    return out


def study(sim: str = "both", runs: int = 200, seed: int = 0, threads: int | None = None, dask: Any = None,
          progress: Callable[[int, int], None] | None = None, severity: float = 1.0,
          table: str | Path | None = None, resume: bool = False) -> dict[str, Any]:
    """Run the study; returns ``{"sims", "runs_per_sim", "seed", "severity", "draws", "runs", "summary"}``: the
    draws, one dict per run (simulation, controller, draw index and its metrics) and :func:`summarise` of them.

    `table`: the CSV of every run (:func:`write_csv`) written as the runs finish, as a sweep's table
    (:class:`quadform.sweep.CsvTable`): the header first, each chunk's rows flushed, Ctrl-C raised as
    ``SweepInterrupted`` with the table holding the runs finished so far. With `resume` the runs already in it
    (checked: the same simulation, controller, draw and draw values at each row) are read back, not run again.
    """
    if sim not in (*SIMS, "both"):
        raise ValueError(f"--sim {sim!r}: allowed tracking, formation, both")
    if isinstance(runs, bool) or not isinstance(runs, int) or runs < 1:
        raise ValueError(f"--runs {runs!r} is out of range: allowed an integer >= 1")
    sims = SIMS if sim == "both" else (sim,)
    base = draws(runs, seed, severity)
    groups = [(s, name, preset, extra) for s in sims for name, preset, extra in CONTROLLERS]
    total = len(groups) * runs
    header = _csv_header(sims, base)
    key = ["sim", "controller", "draw", *base[0]]
    keys = [_csv_row({"sim": s, "controller": name, "draw": i}, base[i], key)
            for s, name, _, _ in groups for i in range(runs)]
    with (contextlib.nullcontext() if table is None else
          CsvTable(table, header, key, keys, resume=resume, parse=lambda _i, cells: _read_run(cells),
                   lineterminator="\r\n")) as out:
        rows: list[dict[str, Any]] = [] if out is None else list(out.done)
        resumed = len(rows)
        for g, (s, name, preset, extra) in enumerate(groups):
            first = min(max(resumed - g * runs, 0), runs)  # the draws of this controller already in the table
            if first == runs:
                continue
            overrides = [{**d, **extra, **({"disturbance.independent": True} if s == "formation" else {})}
                         for d in base[first:]]
            grid = Grid(s, preset, [Axis("draw", tuple(range(runs)))], [{"draw": i} for i in range(first, runs)],
                        overrides)

            def add(new: list[dict[str, Any]], s: str = s, name: str = name) -> None:
                mine = [{"sim": s, "controller": name, "draw": r["draw"], **_run_metrics(s, r)} for r in new]
                if out is not None:
                    out.append(_csv_row(r, base[r["draw"]], header) for r in mine)
                rows.extend(mine)

            cb = None if progress is None else (lambda done, _n, b=len(rows): progress(b + done, total))
            run_grid(grid, threads=threads, dask=dask, progress=cb, on_rows=add)
    return {"sims": list(sims), "runs_per_sim": runs, "seed": seed, "severity": severity, "draws": base,
            "runs": rows, "summary": summarise(rows)}


#: The severities of the frontier: the study's ranges scaled by each (1: the study itself).
SEVERITIES = (0.25, 0.5, 0.75, 1.0)


def frontier(sim: str = "both", runs: int = 200, seed: int = 0, threads: int | None = None, dask: Any = None,
             severities: tuple[float, ...] = SEVERITIES) -> list[dict[str, Any]]:
    """The study at each severity (:func:`draws`): where each controller meets the robust preset's targets.
    One row per severity: ``{"severity", "summary"}``."""
    return [{"severity": s, "summary": study(sim, runs, seed, threads, dask, severity=s)["summary"]}
            for s in severities]


def frontier_markdown(rows: list[dict[str, Any]]) -> str:
    """A table per simulation: a row per controller, per severity the headline metric and whether it meets."""
    parts = []
    for sim in SIMS:
        if sim not in rows[0]["summary"]:
            continue
        key, label, unit = METRICS[sim][0] if sim == "tracking" else METRICS[sim][1]
        head = ["controller"] + [f"severity {r['severity']:g}" for r in rows]
        table = []
        for name, _, _ in CONTROLLERS:
            cells = [name]
            for r in rows:
                s = r["summary"][sim][name]
                text = _metric_text(s[key]["p95"], unit)
                if s["diverged"]:
                    text += f", {s['diverged']} diverged"
                if sim == "formation":
                    text += f", {100 * s['share_switches_within_10s']:.0f} % switches <= 10 s"
                cells.append(text + (" (meets)" if s["meets_target"] else ""))
            table.append(cells)
        parts.append(f"### Simulation {1 if sim == 'tracking' else 2}: 95th percentile {label}, by severity\n\n"
                     + markdown_table(head, table))
    note = ("Severity scales every range of the draws about the nominal vehicle in calm air (mass +-30 % x s, "
            "inertia +-50 % x s, thrust coefficient +-10 % x s, spread 0.1 s, motor lag 40 ms x s, turbulence and "
            "mean wind x s, sensor noise x s), on the same random numbers. \"(meets)\": the robust preset's target.")
    return "\n".join(parts) + "\n" + note + "\n"


# ------------------------------------------------------------------------------------------------- output


def _metric_text(value: float | None, unit: str) -> str:
    """A metric as the tables write it (:func:`quadform._format.number`): a length in mm or m, another unit to
    0.1, a count as it is; "not met" for a percentile that falls on a diverged run (inf)."""
    if unit == "m":
        return number(value, **LENGTH, inf="not met")
    if unit:
        return number(value, unit=unit, decimals=1, inf="not met")
    return number(value, digits=6, inf="not met")


def markdown(data: dict[str, Any]) -> str:
    """One table per simulation: a row per controller, median / 95th percentile / worst of each metric."""
    parts = []
    for sim in data["sims"]:
        summary = data["summary"][sim]
        head = ["controller", "diverged"] + [f"{label}: median / p95 / worst" for _, label, _ in METRICS[sim]]
        head += ["switches <= 10 s", "meets target"] if sim == "formation" else ["meets target"]
        table = []
        for name, _, _ in CONTROLLERS:
            s = summary[name]
            cells = [name, f"{s['diverged']}/{s['runs']}"]
            for key, _, unit in METRICS[sim]:
                cells.append(" / ".join(_metric_text(s[key][q], unit) for q in ("median", "p95", "worst")))
            if sim == "formation":
                cells.append(f"{100 * s['share_switches_within_10s']:.0f} %")
            table.append([*cells, s["meets_target"]])
        if sim == "tracking":
            target = (f"Target (robust preset): no divergence, 95th percentile x/y p2p <= {TARGET_P2P * 1000:g} "
                      "mm. \"not met\": the percentile falls on a diverged run.")
        else:
            target = (f"Target (robust preset): no divergence or collision, every switch within 0.1 m in <= "
                      f"{TARGET_SWITCH_S:g} s in {100 * TARGET_SWITCH_SHARE:g} % of draws, 95th percentile "
                      f"worst last-5-s RMS <= {TARGET_RMS * 1000:g} mm.")
        parts.append(f"### Simulation {1 if sim == 'tracking' else 2} ({data['runs_per_sim']} draws, seed "
                     f"{data['seed']}, severity {data['severity']:g})\n\n{markdown_table(head, table)}\n{target}\n")
    return "\n".join(parts)


RUNS_CSV = "robustness_runs.csv"


def _csv_header(sims: Sequence[str], draws: list[dict[str, Any]]) -> list[str]:
    """The columns of the CSV of every run: simulation, controller, draw, the metrics, the draw's values."""
    metric_keys = ["diverged", "ground_violation_at"] + sorted({k for sim in sims for k, _, _ in METRICS[sim]})
    return ["sim", "controller", "draw", *metric_keys, *(draws[0] if draws else [])]


def _csv_cell(value: Any) -> str:
    """A value in the CSV of every run: empty for None, floats in full, a list as its numbers with spaces."""
    if value is None:
        return ""
    if isinstance(value, list):
        return " ".join(repr(x) for x in value)
    return repr(value) if isinstance(value, float) else str(value)


def _csv_row(run: dict[str, Any], draw: dict[str, Any], columns: list[str]) -> list[str]:
    """The cells of one run (empty for the metrics of the other simulation)."""
    return [_csv_cell(run[c] if c in run else draw.get(c)) for c in columns]


def _read_run(cells: dict[str, str]) -> dict[str, Any]:
    """One run of the study read back from its row of the CSV (the keys and values the study gives it)."""
    keys = ["diverged", *(k for k, _, _ in METRICS[cells["sim"]]), "ground_violation_at"]
    return {"sim": cells["sim"], "controller": cells["controller"], "draw": int(cells["draw"]),
            **{k: cell_value(k, cells[k]) for k in keys}}


def write_csv(data: dict[str, Any], path: Path) -> Path:
    """Every run: its simulation, controller, draw, the metrics, and the draw's truth and weather."""
    header = _csv_header(data["sims"], data["draws"])
    with path.open("w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(header)
        w.writerows(_csv_row(r, data["draws"][r["draw"]], header) for r in data["runs"])
    return path


def _json_safe(x: Any) -> Any:
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, dict):
        return {k: _json_safe(v) for k, v in x.items()}
    if isinstance(x, list):
        return [_json_safe(v) for v in x]
    return x


def summary_json(data: dict[str, Any]) -> str:
    """The summary (a percentile that falls on a diverged or unmeasured run is null)."""
    payload = {"sims": data["sims"], "runs_per_sim": data["runs_per_sim"], "seed": data["seed"],
               "severity": data["severity"],
               "controllers": [{"name": n, "preset": p, "overrides": o} for n, p, o in CONTROLLERS],
               "targets": {"tracking_p95_xy_p2p_m": TARGET_P2P, "formation_switch_s": TARGET_SWITCH_S,
                           "formation_switch_share": TARGET_SWITCH_SHARE, "formation_p95_rms_last5_m": TARGET_RMS},
               "summary": data["summary"]}
    return json.dumps(_json_safe(payload), indent=1, allow_nan=False) + "\n"


def plot(data: dict[str, Any], sim: str, path: Path) -> Path:
    """The cumulative distribution of each metric per controller (a diverged run never reaches the curve's top)."""
    from .plotting import agg_figure

    metrics = METRICS[sim]
    fig = agg_figure(figsize=(5 * len(metrics), 4), constrained_layout=True)
    axes = fig.subplots(1, len(metrics))
    for ax, (key, label, unit) in zip(np.atleast_1d(axes), metrics):
        for name, _, _ in CONTROLLERS:
            values = sorted(float(r[key]) for r in data["runs"] if r["sim"] == sim and r["controller"] == name
                            and r[key] is not None)
            n = sum(1 for r in data["runs"] if r["sim"] == sim and r["controller"] == name)
            if values:
                ax.step(values, np.arange(1, len(values) + 1) / n, where="post", label=name)
        if key in ("xy_p2p", "rms_last5"):
            ax.set_xscale("log")
            ax.axvline(TARGET_P2P if key == "xy_p2p" else TARGET_RMS, color="k", ls=":", lw=1)
        if key == "t_switch":
            ax.axvline(TARGET_SWITCH_S, color="k", ls=":", lw=1)
        ax.set_xlabel(f"{label} [{unit}]" if unit else label)
        ax.set_ylabel("fraction of draws")
        ax.set_ylim(0, 1.02)
        ax.grid(True, alpha=0.3)
    np.atleast_1d(axes)[0].legend(fontsize=8, loc="lower right")
    fig.suptitle(f"Simulation {1 if sim == 'tracking' else 2}: {data['runs_per_sim']} draws of vehicle and "
                 f"weather, every controller on the same draws (dotted: the robust preset's target)")
    fig.savefig(path, dpi=120)
    return path


def write(data: dict[str, Any], out: Path, runs_csv: bool = True) -> list[Path]:
    """Every file of the study into `out` (which exists and is writable); with `runs_csv` False, not the CSV of
    every run (written as the runs finished: ``study(table=out / RUNS_CSV)``), though it is listed."""
    files = [write_csv(data, out / RUNS_CSV) if runs_csv else out / RUNS_CSV]
    (out / "robustness_summary.json").write_text(summary_json(data), encoding="utf-8")
    (out / "robustness.md").write_text(markdown(data), encoding="utf-8")
    files += [out / "robustness_summary.json", out / "robustness.md"]
    files += [plot(data, sim, out / f"robustness_{sim}.png") for sim in data["sims"]]
    return files


def run_cli(args: argparse.Namespace) -> int:
    """``quadform study robustness``: the arguments parsed by :func:`quadform.study.main`."""
    bar = Progress(len(CONTROLLERS) * args.runs * (2 if args.sim == "both" else 1), quiet=args.quiet,
                   label="robustness")
    try:
        data = study(args.sim, args.runs, args.seed, args.threads, args.dask, progress=bar, severity=args.severity,
                     table=None if args.out is None else Path(args.out) / RUNS_CSV, resume=args.resume)
    finally:
        bar.close()
    print(markdown(data))
    files = write(data, Path(args.out), runs_csv=False) if args.out is not None else []
    if args.frontier:
        rows = frontier(args.sim, args.runs, args.seed, args.threads, args.dask)
        text = frontier_markdown(rows)
        print(text)
        if args.out is not None:
            (Path(args.out) / "robustness_frontier.md").write_text(text, encoding="utf-8")
            (Path(args.out) / "robustness_frontier.json").write_text(
                json.dumps(_json_safe(rows), indent=1, allow_nan=False) + "\n", encoding="utf-8")
            files += [Path(args.out) / "robustness_frontier.md", Path(args.out) / "robustness_frontier.json"]
    if files:
        print("written: " + ", ".join(str(f) for f in files))
    return 0
