"""The ``quadform`` command line: ``tracking`` (Simulation 1), ``formation`` (Simulation 2), ``paper`` (the
main job: both simulations with both presets, the predictor study, the leader failure, the feed-forward study and a short robustness study), ``animate`` (a GIF or
MP4 of a run's time series, :mod:`quadform.animation`), ``sweep`` (grids of runs on the batch engine,
:mod:`quadform.sweep`), ``study`` (the truth world's effects and where the presets break,
:mod:`quadform.study`) and ``bench`` (:mod:`quadform.bench`)."""

from __future__ import annotations

import argparse
import importlib
import json
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Callable, Mapping

import numpy as np

from ._format import markdown_table, number
from ._help import plain
from .api import FormationResult, RunError, TrackingResult, grid_formation, run_formation, run_tracking
from .metrics import worst_case
from .scenarios import ScenarioError, parse_set
from .sweep import SweepInterrupted

if TYPE_CHECKING:  # at run time imported where used (matplotlib)
    from .animation import Series

ROBUSTNESS_RUNS = 20  #: draws per simulation of the main job's short robustness study
PREDICTOR_TAU_SCALES = (1.0, 2.0, 3.0, 3.33)  #: the delays of the predictor study, as multiples of the paper's
PREDICTORS = ("smith", "paper", "none")  #: formation.predictor in the predictor study
FAILURE_AT = 20.0                       #: [s] when the leader fails in the main job's failure run
PAPER_ANIMATION = "sim2_tuned.gif"      #: the main job's animation of the tuned Simulation 2
PAPER_FRAME_PERIOD = 0.2                #: [s] between its frames: 251 for the 50 s (about 15 s to render here)
PAPER_SPEED = 2.0                       #: played twice as fast as real time (10 fps, a 25-s loop)


def _save_series(result: TrackingResult | FormationResult, path: Path) -> None:
    """The time series of a run (``quadform animate`` reads it back, :func:`quadform.animation.load_series`):
    the arrays of the result (t, state, measured, reference, control, rotor_speed; a formation adds lam,
    lam_ref, leader, failsafe, separation) and what an animation needs besides: kind, preset, note (ESO or
    predictor), diverged_at (NaN if the run did not diverge), scenario (every field as run, JSON text)."""
    arrays = {k: getattr(result, k) for k in ("t", "state", "measured", "reference", "control", "rotor_speed")}
    formation = isinstance(result, FormationResult)
    if isinstance(result, FormationResult):
        arrays.update(lam=result.lam, lam_ref=result.lam_ref, leader=result.leader, failsafe=result.failsafe,
                      separation=result.separation)
        note = f"predictor {result.predictor}"
    else:
        note = "with ESO" if result.eso else "without ESO"
    diverged_at = np.nan if result.diverged_at is None else result.diverged_at
    arrays.update(kind=np.str_("formation" if formation else "tracking"), preset=np.str_(result.preset),
                  note=np.str_(note), diverged_at=np.float64(diverged_at),
                  scenario=np.str_(json.dumps(result.scenario)))
    np.savez_compressed(path, **arrays)


def _write_json(path: Path, metrics: Mapping[str, object]) -> None:
    path.write_text(json.dumps(metrics, indent=2) + "\n")


def _write_tracking(out: Path, stem: str, with_eso: TrackingResult, without_eso: TrackingResult) -> None:
    from .plotting import figure_tracking

    out.mkdir(parents=True, exist_ok=True)
    figure_tracking(with_eso, without_eso, out / f"fig2_tracking_{stem}.png",
                    title=f"Simulation 1, preset '{stem}': with / without ESO")
    for r in (with_eso, without_eso):
        tag = "eso" if r.eso else "no_eso"
        _save_series(r, out / f"tracking_{stem}_{tag}.npz")
        _write_json(out / f"tracking_{stem}_{tag}.json", r.metrics)


def _write_formation(out: Path, stem: str, result: FormationResult) -> None:
    from .plotting import figure_formation_errors, figure_formation_paths

    out.mkdir(parents=True, exist_ok=True)
    what = f"Simulation 2, '{stem}'" + ("" if not result.diverged else f" (diverged at {result.diverged_at:.2f} s)")
    figure_formation_errors(result, out / f"fig3_formation_errors_{stem}.png", title=f"{what}: formation errors")
    figure_formation_paths(result, out / f"fig4_formation_{stem}.png", title=f"{what}: positions")
    _save_series(result, out / f"formation_{stem}.npz")
    _write_json(out / f"formation_{stem}.json", result.metrics)


def _animation_options(args: argparse.Namespace, out: str, option: str) -> tuple[Path, float, float, float]:
    """The checked output and timing of an animation (before anything runs): ``(path, fps, speed, period)``."""
    from .animation import check_options

    return check_options(out, args.fps, args.speed, args.frame_period,
                         names={"out": option, "fps": "--fps", "speed": "--speed", "frame_period": "--frame-period"})


def _animate(source: TrackingResult | FormationResult | Series, path: Path, fps: float, speed: float,
             frame_period: float) -> None:
    from .animation import animate

    info = animate(source, path, fps=fps, speed=speed, frame_period=frame_period)
    print(f"quadform: wrote {info['path']}: {info['frames']} frames, one per {info['frame_period']:g} s at "
          f"{info['fps']:g} fps (x{info['speed']:g}), vehicles drawn x{info['vehicle_scale']:.3g}, "
          f"{info['seconds']:.1f} s to render", file=sys.stderr)


def _cmd_tracking(args: argparse.Namespace) -> int:
    anim = _animation_options(args, args.animate, "--animate") if args.animate else None
    overrides = parse_set(args.set)
    with_eso = run_tracking(args.preset, eso=True, overrides=overrides)
    without_eso = run_tracking(args.preset, eso=False, overrides=overrides)
    if args.out:
        _write_tracking(Path(args.out), Path(str(args.preset)).stem, with_eso, without_eso)
    if args.json or not args.out:
        print(json.dumps((without_eso if args.no_eso else with_eso).metrics, indent=2))
    if anim:
        _animate(without_eso if args.no_eso else with_eso, *anim)
    return 0


def _cmd_formation(args: argparse.Namespace) -> int:
    anim = _animation_options(args, args.animate, "--animate") if args.animate else None
    overrides = parse_set(args.set)
    if args.followers is not None:
        overrides = {**grid_formation(args.followers, args.spacing), **overrides}
    if args.threads < 0:
        raise ScenarioError(f"--threads = {args.threads} is out of range: allowed an integer >= 0 (0: every core)")
    result = run_formation(args.preset, predictor="none" if args.no_predictor else args.predictor,
                           leader_failure_at=args.leader_failure_at,
                           overrides=overrides, tau_scale=args.tau_scale, threads=args.threads or None,
                           keep_arrays=bool(args.out or anim))
    if args.out:
        _write_formation(Path(args.out), Path(str(args.preset)).stem, result)
    if args.json or not args.out:
        print(json.dumps(result.metrics, indent=2))
    if anim:
        _animate(result, *anim)
    return 0


def _cmd_animate(args: argparse.Namespace) -> int:
    from .animation import load_series

    anim = _animation_options(args, args.out, "--out")
    _animate(load_series(args.result, name="RESULT"), *anim)
    return 0


def tracking_table(results: list[TrackingResult]) -> str:
    """Markdown table of Simulation-1 metrics, one row per run."""
    rows = []
    for r in results:
        m, a = r.metrics, r.metrics["axes"]
        rows.append([r.preset, r.eso, m["diverged"], a["x"]["p2p_ss"], a["y"]["p2p_ss"], a["z"]["p2p_ss"],
                     a["psi"]["p2p_ss"], a["x"]["settling_time_2pct"], a["z"]["settling_time_2pct"],
                     m["max_tilt_deg"], f"{number(m['thrust_min'])}..{number(m['thrust_max'])}"])
    return markdown_table(["preset", "ESO", "diverged", "x p2p [m]", "y p2p [m]", "z p2p [m]", "psi p2p [deg]",
                           "x settle [s]", "z settle [s]", "max tilt [deg]", "thrust [N]"], rows)


def formation_table(runs: list[tuple[str, FormationResult, float]]) -> str:
    """Markdown table of Simulation-2 runs: the worst value over every pair, axis x, y, z and every interval
    that starts at or after the run's third element (0: all of them)."""
    rows = []
    for label, r, since in runs:
        w = worst_case(r.metrics, since=since)
        rows.append([label, r.diverged, r.diverged_at, w["t_within_coarse"], w["t_within_fine"], w["rms_last5"],
                     w["overshoot"], r.metrics["min_separation"]])
    return markdown_table(["run", "diverged", "at [s]", "worst t to 0.1 m [s]", "worst t to 0.02 m [s]",
                           "worst last-5-s RMS [m]", "worst overshoot [m]", "min separation [m]"], rows)


def _cmd_paper(args: argparse.Namespace) -> int:
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    parts = ["# quadform: the paper's simulations\n", "## Simulation 1: trajectory tracking\n"]
    tracking: list[TrackingResult] = []
    for preset in ("paper", "tuned"):
        pair = run_tracking(preset, eso=True), run_tracking(preset, eso=False)
        _write_tracking(out, preset, *pair)
        tracking += pair
    parts.append(tracking_table(tracking))

    parts.append("\n## Simulation 2: formation (tau = 0.15 s and 0.10 s)\n")
    formation = []
    for preset in ("paper", "tuned"):
        r = run_formation(preset)
        _write_formation(out, preset, r)
        formation.append((preset, r, 0.0))
    from .animation import animate

    tuned = next(r for preset, r, _ in formation if preset == "tuned")
    shown = animate(tuned, out / PAPER_ANIMATION, speed=PAPER_SPEED, frame_period=PAPER_FRAME_PERIOD)
    failure = run_formation("tuned", leader_failure_at=FAILURE_AT)
    _write_formation(out, "tuned_leader_failure", failure)
    formation.append((f"tuned, after the leader fails at {FAILURE_AT:g} s (new leader: vehicle {failure.new_leader})",
                      failure, FAILURE_AT))
    parts.append(formation_table(formation))
    parts.append(f"\nAnimation of the tuned run: {PAPER_ANIMATION} ({shown['frames']} frames, one per "
                 f"{PAPER_FRAME_PERIOD:g} s, x{PAPER_SPEED:g} real time; vehicles drawn "
                 f"x{shown['vehicle_scale']:.2g}).\n")
    print(f"quadform paper: {PAPER_ANIMATION} rendered in {shown['seconds']:.1f} s", file=sys.stderr)

    parts.append("\n## The delay compensation (formation.predictor), tuned preset\n")
    study = []
    for scale in PREDICTOR_TAU_SCALES:
        for predictor in PREDICTORS:
            r = run_formation("tuned", predictor=predictor, tau_scale=scale)
            study.append((f"tau x{scale:g}, predictor {predictor}", r, 0.0))
    parts.append(formation_table(study))

    from . import feedforward

    parts.append("\n## Station noise and the leaders (quadform study feedforward)\n")
    ff = feedforward.study()
    feedforward.write(ff, out)
    parts.append(feedforward.text(ff))

    from . import station_rate

    parts.append("\n## The ground station at its own rate (quadform study station-rate)\n")
    rates = station_rate.study()
    station_rate.write(rates, out)
    parts.append(station_rate.text(rates))

    # A short version of `quadform study robustness` (200 draws per simulation in the README).
    from . import robustness

    rob = robustness.study("both", runs=ROBUSTNESS_RUNS, seed=0)
    (out / "robustness").mkdir(exist_ok=True)
    robustness.write(rob, out / "robustness")
    parts.append(f"\n## Robustness: ADRC, linear ADRC and PID on {ROBUSTNESS_RUNS} seeded draws of vehicle and weather "
                 f"(short version; figures in robustness/)\n")
    parts.append(robustness.markdown(rob))
    summary = "\n".join(parts)
    (out / "summary.md").write_text(summary)
    print(summary)
    print(f"figures, time series and metrics written to {out}/")
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="quadform", description=plain(__doc__))
    sub = p.add_subparsers(dest="command", required=True)

    def common(s: argparse.ArgumentParser) -> None:
        s.add_argument("--preset", default="paper", help="paper, tuned, robust, or a scenario TOML file (default: paper)")
        s.add_argument("--scenario", dest="preset", help="a scenario TOML file (same as --preset FILE)")
        s.add_argument("--set", action="append", metavar="PATH=VALUE", help="override a field, e.g. plant.mass=1.2")
        s.add_argument("--out", help="write the figures, time series and metrics into this folder")
        s.add_argument("--json", action="store_true", help="print the metrics as JSON")

    def timing(s: argparse.ArgumentParser) -> None:
        s.add_argument("--fps", metavar="N", help="frames per second of the animation (default 10; speed = fps x "
                       "frame period, any two of the three)")
        s.add_argument("--speed", metavar="X", help="its speed-up over simulated time (default 1: real time)")
        s.add_argument("--frame-period", metavar="S", help="simulated seconds between its frames (default 0.1)")

    t = sub.add_parser("tracking", help="Simulation 1: one vehicle tracking a step with gusts")
    common(t)
    t.add_argument("--animate", metavar="FILE", help="render the run reported (with ESO, or without with "
                   "--no-eso) to FILE.gif or FILE.mp4 (MP4 needs ffmpeg)")
    timing(t)
    t.add_argument("--no-eso", action="store_true", help="report the run without ESO")
    t.set_defaults(func=_cmd_tracking)

    f = sub.add_parser("formation", help="Simulation 2: leader-follower formation with delays")
    common(f)
    compensation = f.add_mutually_exclusive_group()
    compensation.add_argument("--no-predictor", action="store_true",
                              help="switch the delay predictor off (--predictor none)")
    compensation.add_argument("--predictor", choices=("paper", "none", "smith"),
                              help="the delay compensation: paper (eq 10-12), none, smith (default: the preset's)")
    f.add_argument("--tau-scale", type=float, default=1.0, metavar="S", help="multiply every link delay by S")
    f.add_argument("--leader-failure-at", type=float, metavar="T", help="the leader fails at T seconds")
    f.add_argument("--animate", metavar="FILE", help="render the run to FILE.gif or FILE.mp4 (MP4 needs ffmpeg)")
    f.add_argument("--threads", type=int, default=1, metavar="N",
                   help="threads that share the run's vehicles (0: every core); the results are the same")
    f.add_argument("--followers", type=int, metavar="N", help="replace the preset's vehicles and schedule by a "
                   "leader and N followers on a square grid held as one formation (quadform.grid_formation)")
    f.add_argument("--spacing", type=float, default=4.0, metavar="M", help="the grid's spacing [m] (default 4)")
    timing(f)
    f.set_defaults(func=_cmd_formation)

    a = sub.add_parser("paper", help="the main job: both simulations, both presets, figures and metrics")
    a.add_argument("--out", default="out", help="output folder (default: out)")
    a.set_defaults(func=_cmd_paper)

    m = sub.add_parser("animate", help="a GIF or MP4 of a run's time series (the .npz that tracking/formation "
                       "--out write)")
    m.add_argument("result", metavar="RESULT.npz", help="a time series that quadform tracking/formation --out wrote")
    m.add_argument("--out", required=True, metavar="FILE", help="FILE.gif (Pillow) or FILE.mp4 (needs ffmpeg)")
    timing(m)
    m.set_defaults(func=_cmd_animate)

    # Commands with a parser of their own: every argument after the command name is forwarded to it.
    for name, module, text in (("sweep", "sweep", "grids of runs on the batch engine (quadform sweep --help)"),
                               ("study", "study", "the truth world's effects, ADRC against linear ADRC and PID, the "
                                         "baselines' tuning, the ground station's feed-forward (quadform study --help)"),
                               ("bench", "bench", "timings of the compiled engine (quadform bench --help)")):
        s = sub.add_parser(name, help=text, add_help=False)
        s.set_defaults(func=lambda args, m=module: importlib.import_module(f"quadform.{m}").main(args.rest))
    return p


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args, rest = parser.parse_known_args(argv)
    if args.command in ("sweep", "study", "bench"):
        args.rest = rest
    elif rest:
        parser.error(f"unrecognized arguments: {' '.join(rest)}")
    command: Callable[[argparse.Namespace], int] = args.func
    try:
        return command(args)
    except (ValueError, RunError, OSError) as exc:  # bad input, a run that failed in the engine, an output
        print(f"quadform: error: {exc}", file=sys.stderr)  # that cannot be written: one line, no traceback
        return 2
    except KeyboardInterrupt as exc:  # Ctrl-C: one line, no traceback; a sweep says what its table holds
        print(f"quadform {args.command}: {exc if isinstance(exc, SweepInterrupted) else 'interrupted'}",
              file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
