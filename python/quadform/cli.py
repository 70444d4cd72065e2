"""The ``quadform`` command line: ``quadform tracking ...`` and ``quadform paper`` (the main job)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from .api import TrackingResult, run_tracking
from .scenarios import parse_set


def _save_series(result: TrackingResult, path: Path) -> None:
    np.savez_compressed(
        path, t=result.t, state=result.state, reference=result.reference, control=result.control,
        rotor_speed=result.rotor_speed,
    )


def _tracking_pair(preset: str, overrides: dict) -> tuple[TrackingResult, TrackingResult]:
    return run_tracking(preset, eso=True, overrides=overrides), run_tracking(preset, eso=False, overrides=overrides)


def _write_tracking(out: Path, preset: str, with_eso: TrackingResult, without_eso: TrackingResult) -> None:
    from .plotting import figure_tracking

    stem = Path(preset).stem
    out.mkdir(parents=True, exist_ok=True)
    figure_tracking(with_eso, without_eso, out / f"fig2_tracking_{stem}.png",
                    title=f"Simulation 1, preset '{stem}': with / without ESO")
    for r in (with_eso, without_eso):
        tag = "eso" if r.eso else "no_eso"
        _save_series(r, out / f"tracking_{stem}_{tag}.npz")
        (out / f"tracking_{stem}_{tag}.json").write_text(json.dumps(r.metrics, indent=2) + "\n")


def _cmd_tracking(args: argparse.Namespace) -> int:
    overrides = parse_set(args.set)
    with_eso, without_eso = _tracking_pair(args.preset, overrides)
    chosen = without_eso if args.no_eso else with_eso
    if args.out:
        _write_tracking(Path(args.out), args.preset, with_eso, without_eso)
    if args.json or not args.out:
        print(json.dumps(chosen.metrics, indent=2))
    return 0


def _fmt(x, digits=4) -> str:
    if x is None:
        return "-"
    if isinstance(x, bool):
        return "yes" if x else "no"
    return f"{x:.{digits}g}"


def tracking_table(results: list[TrackingResult]) -> str:
    """Markdown table of the Simulation-1 metrics, one row per run."""
    head = ("| preset | ESO | diverged | x p2p [m] | y p2p [m] | z p2p [m] | psi p2p [deg] | x settle [s] "
            "| z settle [s] | max tilt [deg] | thrust [N] |")
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for r in results:
        m, a = r.metrics, r.metrics["axes"]
        lines.append(
            f"| {r.preset} | {_fmt(r.eso)} | {_fmt(m['diverged'])} | {_fmt(a['x']['p2p_ss'])} | "
            f"{_fmt(a['y']['p2p_ss'])} | {_fmt(a['z']['p2p_ss'])} | {_fmt(a['psi']['p2p_ss'])} | "
            f"{_fmt(a['x']['settling_time_2pct'])} | {_fmt(a['z']['settling_time_2pct'])} | "
            f"{_fmt(m['max_tilt_deg'])} | {_fmt(m['thrust_min'])}..{_fmt(m['thrust_max'])} |"
        )
    return "\n".join(lines) + "\n"


def _cmd_paper(args: argparse.Namespace) -> int:
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    runs: list[TrackingResult] = []
    for preset in ("paper", "tuned"):
        with_eso, without_eso = _tracking_pair(preset, {})
        _write_tracking(out, preset, with_eso, without_eso)
        runs += [with_eso, without_eso]
    summary = "# quadform: the paper's simulations\n\n## Simulation 1: trajectory tracking\n\n" + tracking_table(runs)
    (out / "summary.md").write_text(summary)
    print(summary)
    print(f"figures, time series and metrics written to {out}/")
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="quadform", description=__doc__)
    sub = p.add_subparsers(dest="command", required=True)

    t = sub.add_parser("tracking", help="Simulation 1: one vehicle tracking a step with gusts")
    t.add_argument("--preset", default="paper", help="paper, tuned, or a scenario TOML file (default: paper)")
    t.add_argument("--scenario", dest="preset", help="a scenario TOML file (same as --preset FILE)")
    t.add_argument("--no-eso", action="store_true", help="report the run without ESO")
    t.add_argument("--set", action="append", metavar="PATH=VALUE", help="override a field, e.g. plant.mass=1.2")
    t.add_argument("--out", help="write the figure, time series and metrics into this folder")
    t.add_argument("--json", action="store_true", help="print the metrics as JSON")
    t.set_defaults(func=_cmd_tracking)

    a = sub.add_parser("paper", help="the main job: the paper's simulations, both presets, figures and metrics")
    a.add_argument("--out", default="out", help="output folder (default: out)")
    a.set_defaults(func=_cmd_paper)
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except ValueError as exc:  # bad input: one clear line, no traceback
        print(f"quadform: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
