"""How the baseline controllers' gains are chosen (``quadform study baselines``): a stated grid, searched on
Simulation 1 of the tuned preset, so that the baselines of the robustness study are tuned by a procedure anyone
can rerun, not by hand.

The procedure, for ``control.kind`` = ``"ladrc"`` and ``"pid"`` (docs/algorithm.md section 7):

1. Every point of the kind's grid (:data:`GRIDS`) flies Simulation 1 of the tuned preset (its reference, TDs and
   gusts) twice: on the nominal vehicle, and on the nominal vehicle with 20 ms motor lag and the robustness
   study's full sensor noise (so that a gain set which only works on a perfect vehicle does not win).
2. A point is admissible if neither run diverges and, on the nominal vehicle, x settles into its 2 % band
   within 1.2 x the tuned ADRC's settling time (measured in the same call).
3. The chosen point minimises the worse of the two runs' x/y peak-to-peak error over t >= 15 s (the paper's
   gust metric; ties go to the earlier point of the grid) among those that also fly the ideal Simulation 2 of
   the tuned preset: every switch within 0.1 m in 10 s, no collision (the points are checked best first).
   Without this, the stiffest position loops win Simulation 1 and fail the formation (a PID with
   kp_pos_xy = 6, kp_vel_xy = 12 never settles its switches: 1.1 m RMS, even with no link delay).

The tuned presets carry the chosen gains (``[control.ladrc]``, ``[control.pid]``), and a test reruns the
procedure and compares. The formation flies the same gains (fed-forward references, no retuning).

The robust presets' baseline gains come from the same grid and step 2, with the worlds of step 1 replaced by the
first :data:`ROBUST_DRAWS` draws of the robustness study (seed 0) and the score by the 95th percentile of their
x/y peak-to-peak errors (no draw may diverge): the baselines get the same chance to be made robust as the
ADRC's robust preset, on a subset of the draws it is judged on (``quadform study baselines --robust``).
"""

from __future__ import annotations

import itertools
import math
from typing import Any, NotRequired, TypedDict

from .api import TrackingResult, run_batch
from .metrics import worst_case
from .robustness import SENSOR_LEVELS

SETTLING_FACTOR = 1.2
LAG_S = 0.02
ROBUST_DRAWS = 20  #: the robust procedure's worlds: the first draws of the robustness study (seed 0)
FORMATION_SWITCH_S = 10.0  #: [s] step 3: every switch of the ideal Simulation 2 within 0.1 m in this time
FORMATION_BATCH = 8

#: Per kind: the grid axes, and how a point becomes the kind's section. Channels the metric does not score
#: (z, yaw) follow the scored ones (LADRC) or keep PX4's defaults (PID).
GRIDS: dict[str, dict[str, list[float]]] = {
    "ladrc": {"omega_c_xy": [1.0, 1.5, 2.0, 3.0, 4.0, 6.0], "ratio_xy": [2.0, 3.0, 5.0, 8.0],
              "omega_c_att": [8.0, 12.0, 16.0, 24.0], "ratio_att": [2.0, 3.0, 5.0]},
    "pid": {"kp_pos_xy": [0.95, 1.5, 2.5, 4.0, 6.0, 9.0], "kp_vel_xy": [1.8, 3.0, 5.0, 8.0, 12.0, 18.0],
            "ki_vel_xy": [0.4, 1.5, 4.0], "kp_att": [6.5, 10.0, 15.0, 22.0, 33.0],
            "kp_rate_rp": [25.0, 40.0, 60.0, 90.0]},
}


class TuningRow(TypedDict):
    """One grid point of the procedure (:func:`tune`); the formation keys only on the points step 3 flew."""

    point: dict[str, float]
    section: dict[str, float]
    p2p_nominal: float | None
    p2p_worlds: list[float | None]
    settling: float | None
    admissible: bool
    score: float | None
    formation_t_within_coarse: NotRequired[float | None]
    formation_ok: NotRequired[bool]


class Tuning(TypedDict):
    """What :func:`tune` returns."""

    kind: str
    robust: bool
    adrc_settling: float
    settling_max: float
    rows: list[TuningRow]
    best: TuningRow | None


def section(kind: str, point: dict[str, float]) -> dict[str, float]:
    """The ``control.<kind>`` fields of one grid point."""
    if kind == "ladrc":
        wc, wa = point["omega_c_xy"], point["omega_c_att"]
        return {"omega_c_xy": wc, "omega_o_xy": point["ratio_xy"] * wc, "omega_c_att": wa,
                "omega_o_att": point["ratio_att"] * wa, "omega_c_z": wa / 2, "omega_o_z": point["ratio_att"] * wa / 2,
                "omega_c_psi": wa / 2, "omega_o_psi": point["ratio_att"] * wa / 2}
    kr = point["kp_rate_rp"]
    # PX4's ratios on the rate loop: I / P = 0.2 / 0.15, D / P = 0.003 / 0.15 s.
    return {"kp_pos_xy": point["kp_pos_xy"], "kp_vel_xy": point["kp_vel_xy"], "ki_vel_xy": point["ki_vel_xy"],
            "kd_vel_xy": 0.2, "kp_pos_z": 1.0, "kp_vel_z": 4.0, "ki_vel_z": 2.0, "kd_vel_z": 0.0,
            "vel_int_max": 5.0, "kp_att": point["kp_att"], "kp_yaw": 2.8, "rate_max_deg": 220.0,
            "kp_rate_rp": kr, "ki_rate_rp": kr * 0.2 / 0.15, "kd_rate_rp": kr * 0.003 / 0.15, "kp_rate_yaw": 10.0,
            "ki_rate_yaw": 5.0, "kd_rate_yaw": 0.0, "rate_int_max": 30.0, "d_cutoff_hz": 20.0}


def point_of(kind: str, fields: dict[str, float]) -> dict[str, float]:
    """The grid point whose :func:`section` is `fields` (a preset's ``control.<kind>``)."""
    if kind == "ladrc":
        return {"omega_c_xy": fields["omega_c_xy"], "ratio_xy": fields["omega_o_xy"] / fields["omega_c_xy"],
                "omega_c_att": fields["omega_c_att"], "ratio_att": fields["omega_o_att"] / fields["omega_c_att"]}
    return {k: fields[k] for k in GRIDS["pid"]}


def points(kind: str) -> list[dict[str, float]]:
    axes = GRIDS[kind]
    return [dict(zip(axes, values)) for values in itertools.product(*axes.values())]


def _p2p(run: TrackingResult) -> float | None:
    if run.diverged:
        return None
    v: list[float | None] = [run.metrics["axes"][a]["p2p_ss"] for a in ("x", "y")]
    measured = [x for x in v if x is not None]
    return None if len(measured) < len(v) else max(measured)


def _worlds(robust: bool) -> list[dict[str, Any]]:
    """The worlds each grid point flies: the nominal vehicle first, then the lagging, noisy one (the tuned
    procedure) or the first ROBUST_DRAWS draws of the robustness study (the robust procedure)."""
    if robust:
        from .robustness import draws

        return [{}, *draws(ROBUST_DRAWS, seed=0)]
    return [{}, {"truth.motor_time_constant": LAG_S, **SENSOR_LEVELS}]


def tune(kind: str, threads: int | None = None, robust: bool = False,
         grid: list[dict[str, float]] | None = None) -> Tuning:
    """Run the procedure (module docstring) for `kind` over `grid` (default: the kind's whole grid); returns the
    reference ADRC run's settling time, one row per grid point (point, section, the nominal p2p, the score, the
    settling time, admissible) and the chosen row. `robust`: the robust presets' procedure."""
    if kind not in GRIDS:
        raise ValueError(f"kind {kind!r}: allowed {', '.join(GRIDS)}")
    adrc = run_batch("tracking", "tuned", [{}], threads=threads, keep_arrays=False)[0]
    adrc_settling = adrc.metrics["axes"]["x"]["settling_time_2pct"]
    if adrc_settling is None:  # the tuned preset's x always settles; the procedure has no bound without it
        raise RuntimeError("the tuned ADRC's x never settles into its 2 % band: no settling bound")
    settle_max = SETTLING_FACTOR * adrc_settling
    grid = points(kind) if grid is None else grid
    worlds = _worlds(robust)
    n = len(worlds)
    overrides = [{**w, "control.kind": kind, **{f"control.{kind}.{k}": v for k, v in section(kind, p).items()}}
                 for p in grid for w in worlds]
    runs = run_batch("tracking", "tuned", overrides, threads=threads, keep_arrays=False)
    rows: list[TuningRow] = []
    for i, p in enumerate(grid):
        mine = runs[n * i:n * (i + 1)]
        nominal = mine[0]
        settle = None if nominal.diverged else nominal.metrics["axes"]["x"]["settling_time_2pct"]
        p2p = [_p2p(r) for r in mine]
        measured = [x for x in p2p if x is not None]  # all of p2p when the point is admissible
        ok = len(measured) == len(p2p) and settle is not None and settle <= settle_max
        score: float | None
        if not ok:
            score = None
        elif robust:  # the 95th percentile over the draws (the nominal run only has to be admissible)
            score = sorted(measured[1:])[min(len(p2p) - 2, math.ceil(0.95 * (len(p2p) - 1)) - 1)]
        else:
            score = max(measured)
        rows.append({"point": p, "section": section(kind, p), "p2p_nominal": p2p[0], "p2p_worlds": p2p[1:],
                     "settling": settle, "admissible": ok, "score": score})
    # Step 3: the best-scoring admissible points (the rows with a score), in order, until one also flies the ideal
    # Simulation 2.
    scored = [(value, r) for r in rows if (value := r["score"]) is not None]
    admissible = [r for _, r in sorted(scored, key=lambda pair: pair[0])]  # stable: grid order
    best = None
    for start in range(0, len(admissible), FORMATION_BATCH):
        batch = admissible[start:start + FORMATION_BATCH]
        flights = run_batch("formation", "robust" if robust else "tuned",
                            [{"control.kind": kind, **{f"control.{kind}.{k}": v for k, v in r["section"].items()}}
                             for r in batch], threads=threads, keep_arrays=False)
        for r, f in zip(batch, flights):
            w = worst_case(f.metrics)
            r["formation_t_within_coarse"] = w["t_within_coarse"]
            r["formation_ok"] = (not f.diverged and f.metrics["collisions"] == 0 and w["t_within_coarse"] is not None
                                 and w["t_within_coarse"] <= FORMATION_SWITCH_S)
        best = next((r for r in batch if r["formation_ok"]), None)
        if best is not None:
            break
    return {"kind": kind, "robust": robust, "adrc_settling": adrc_settling,
            "settling_max": settle_max, "rows": rows, "best": best}


def neighbourhood(kind: str, point: dict[str, float]) -> list[dict[str, float]]:
    """`point` and its neighbours on the kind's grid (one step along one axis): what a local check reruns."""
    axes = GRIDS[kind]
    out = [dict(point)]
    for name, values in axes.items():
        i = values.index(point[name])
        for j in (i - 1, i + 1):
            if 0 <= j < len(values):
                out.append({**point, name: values[j]})
    return out


def toml_section(result: Tuning) -> str:
    """The chosen gains as the preset's TOML section."""
    best = result["best"]
    if best is None:
        return f"# no admissible point for {result['kind']}\n"
    lines = [f"[control.{result['kind']}]"]
    lines += [f"{k} = {v!r}" for k, v in best["section"].items()]
    return "\n".join(lines) + "\n"
