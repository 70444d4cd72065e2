"""The ground station at its own rate (``quadform study station-rate``; docs/algorithm.md section 5, "The
ground station's own period"). Table 2 gives no sample period; ``formation.period`` sets one.

The table runs Simulation 2 with the ground station at 5, 10, 20 and 50 ms (the vehicles at 10 ms) and
separates the two causes of the paper preset's failure by swapping the ``[control]`` section (the vehicles'
tracking controller, Table 1) between the paper and tuned formation presets:

* the pair ESO closed with law (9): with Table 2's ``beta_1 = 200`` at 10 ms its multiplier
  ``1 - h beta_1 - h k delta^(alpha-1)`` is -1.015 (outside the unit circle); at 5 ms it is -0.0075;
* Table 1's tracking gains, which do not follow the formation's references at any station period.

Each row gives the worst over both pairs, every interval and the axes x, y, z (time after a switch to stay
within 0.1 m, RMS over the last 5 s of each interval, overshoot), the x channel's multiplier and
``h beta_1`` at the station's period. Printed as markdown; with ``--out``, ``station_rate.md`` and
``station_rate.json``. The main job (``quadform paper``) prints the table too.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, TypedDict

from . import scenarios
from ._format import markdown_table
from .api import run_formation
from .metrics import worst_case

PERIODS = (0.005, 0.01, 0.02, 0.05)  #: [s] formation.period of the tuned rows (the vehicles at 0.01 s)
PAPER_PERIODS = (0.01, 0.005)  #: [s] formation.period of the paper rows


class Row(TypedDict):
    """One run of the table (:func:`row`): the worst over both pairs, every interval and the axes x, y, z (None
    for a diverged run), the x channel's multiplier and h beta_1 at the station's period [s]."""

    label: str
    preset: str
    overrides: dict[str, Any]
    period: float
    diverged: bool
    diverged_at: float | None
    t_within_coarse: float | None
    rms_last5: float | None
    overshoot: float | None
    multiplier_x: float
    h_beta_1: float


def _control(preset: str) -> dict[str, Any]:
    """The ``[control]`` section (the vehicles' tracking controller) of a formation preset."""
    control: dict[str, Any] = scenarios.load_document(scenarios.preset_path("formation", preset))["control"]
    return control


def cases() -> list[tuple[str, str, dict[str, Any]]]:
    """(label, preset, overrides) of every row: the paper preset, each of its two causes alone, the tuned one."""
    rows: list[tuple[str, str, dict[str, Any]]] = []
    for period in PAPER_PERIODS:
        ms = f"station {period * 1000:g} ms"
        rows += [(f"paper, {ms}", "paper", {"formation.period": period}),
                 (f"paper ground station + tuned tracking, {ms}", "paper",
                  {"formation.period": period, "control": _control("tuned")}),
                 (f"tuned ground station + paper tracking, {ms}", "tuned",
                  {"formation.period": period, "control": _control("paper")})]
    rows.append(("paper, vehicles and station at 5 ms", "paper", {"sim.control_period": 0.005}))
    rows += [(f"tuned, station {p * 1000:g} ms", "tuned", {"formation.period": p}) for p in PERIODS]
    return rows


def row(label: str, preset: str, overrides: dict[str, Any]) -> Row:
    """One Simulation 2 run and what the table shows of it."""
    r = run_formation(preset, overrides=overrides)
    w = worst_case(r.metrics)
    fp = r.core.formation
    period = fp.station_period(r.core.sim.control_period)
    return {"label": label, "preset": preset, "overrides": overrides, "period": period, "diverged": r.diverged,
            "diverged_at": r.metrics["diverged_at"], "t_within_coarse": None if r.diverged else w["t_within_coarse"],
            "rms_last5": None if r.diverged else w["rms_last5"], "overshoot": None if r.diverged else w["overshoot"],
            "multiplier_x": r.metrics["formation_internal_multiplier"][0], "h_beta_1": period * fp.beta_1[0]}


def study() -> list[Row]:
    return [row(*case) for case in cases()]


def markdown(rows: list[Row]) -> str:
    return markdown_table(["run (Simulation 2)", "diverged", "at [s]", "worst t to 0.1 m [s]", "worst last-5-s RMS [m]",
                   "worst overshoot [m]", "internal multiplier (x)", "h beta_1 (x)"],
                  [[r["label"], r["diverged"], r["diverged_at"], r["t_within_coarse"], r["rms_last5"], r["overshoot"],
                    r["multiplier_x"], r["h_beta_1"]] for r in rows])


def text(rows: list[Row]) -> str:
    return markdown(rows)


def write(rows: list[Row], out: Path) -> None:
    (out / "station_rate.md").write_text(text(rows))
    (out / "station_rate.json").write_text(json.dumps(rows, indent=1) + "\n")
