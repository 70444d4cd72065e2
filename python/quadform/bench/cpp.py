"""The C++ rows of the benchmark: Google Benchmark's JSON of cpp/bench (``--cpp-json``) read into the report's
rows (:data:`_CPP_ROWS`, :func:`_cpp_rows`)."""

from __future__ import annotations

from typing import Any

# Google Benchmark names (cpp/bench) shown in the table, with the ADRC-step target where it applies.
_CPP_ROWS: list[tuple[str, str, str | None]] = [
    ("BM_Fal/alpha_x100:50/outer:1", "fal, alpha 0.5, abs(e) > delta", "adrc"),
    ("BM_Fal/alpha_x100:50/outer:0", "fal, alpha 0.5, abs(e) <= delta", "adrc"),
    ("BM_Fal/alpha_x100:65/outer:1", "fal, alpha 0.65, abs(e) > delta", "adrc"),
    ("BM_Fal/alpha_x100:65/outer:0", "fal, alpha 0.65, abs(e) <= delta", "adrc"),
    ("BM_FalFreeFunction/alpha_x100:50", "fal(e, alpha, delta) free function, alpha 0.5", None),
    ("BM_FalFreeFunction/alpha_x100:65", "fal(e, alpha, delta) free function, alpha 0.65", None),
    ("BM_Fhan", "fhan", "adrc"),
    ("BM_TdStep", "TD step (eq 11), one TD: a serial chain, its latency", "adrc"),
    ("BM_TdStepThreeInterleaved", "TD step, 3 independent TDs stepped together (time of 3)", "adrc_td3"),
    ("BM_Eso2Step", "ESO2 step (eq 23, Table 1)", "adrc"),
    ("BM_Eso3Step", "ESO3 step (eq 27, Table 1)", "adrc"),
    ("BM_TrackingControllerStepArranged", "TrackingController::step, arranged setpoint", None),
    ("BM_TrackingControllerStepFeedforward", "TrackingController::step, fed-forward setpoint", None),
    ("BM_PairControllerStep", "PairController::step", None),
    ("BM_PlantIntegrate", "Quadrotor::integrate, 1 RK4 sub-step of 10 ms, gusts", None),
    ("BM_ClosedLoopPerVehicle", "closed loop, one vehicle, one control period", "closed_loop"),
    ("BM_ClosedLoopPerVehicleTruthWorld", "closed loop, one vehicle, one control period, the whole truth world "
     "(rigid body, motor lag, drag, Dryden wind, sensors)", "closed_loop_truth"),
    *[(f"BM_TruthWorldLadder/effects:{n}", f"closed loop through Vehicle, the truth world's first {n} effects: {what}",
       None)
      for n, what in enumerate(("none (the ideal world)", "+ rigid body and +-10 % spread", "+ motor lag 20 ms",
                                "+ drag in a 2 m/s mean wind", "+ Dryden turbulence 0.77 m/s",
                                "+ noisy sensors (the whole truth world)"))],
    ("BM_Simulation1", "Simulation 1 (simulate_tracking, 3000 steps)", None),
    ("BM_Simulation2Tuned", "Simulation 2 tuned (simulate_formation, 3 vehicles x 5000 steps)", None),
    ("BM_Formation100Followers/followers:100", "101 vehicles x 5000 steps (simulate_formation)", None),
    *[(f"BM_Swarm/vehicles:{n}/threads:{t}/block:{b}/truth:{w}/real_time",
       f"swarm{', truth world on' if w else ''}: {n:,} vehicles, {t} thread{'s' if t > 1 else ''}, "
       f"{2 if n >= 10000 else 10} s, record_every 10, {'step by step' if b == 1 else f'blocks of {b} steps'} "
       "(FormationSimulation rerun)", None)
      for w, blocks in ((0, (1, 64)), (1, (64,))) for n in (10, 100, 1000, 10000) for t in (1, 2) for b in blocks],
    *[(f"BM_SwarmInLanes/vehicles:10000/threads:{t}/lanes:{n}/real_time",
       f"swarm: 10,000 vehicles, {t} thread{'s' if t > 1 else ''}, 2 s, record_every 10, blocks of 64 steps, "
       f"sim.lanes = {n} (FormationSimulation rerun)", None)
      for t in (1, 2) for n in (2, 4, 8)],
    *[(f"BM_SwarmInLanesAvx2/vehicles:10000/threads:{t}/lanes:{n}/real_time",
       f"swarm: 10,000 vehicles, {t} thread{'s' if t > 1 else ''}, 2 s, record_every 10, blocks of 64 steps, "
       f"sim.lanes = {n}, -mavx2 -mfma (FormationSimulation rerun)", None)
      for t in (1, 2) for n in (4, 8)],
    *[(f"BM_SwarmLanes/vehicles:10000/lanes:{n}",
       f"lanes: 10,000 vehicles of Simulation 1's family, one core, "
       f"{'scalar (TrackingController)' if n == 1 else f'TrackingLanes<{n}>'}, the build's flags (SSE2)", None)
      for n in (1, 2, 4, 8)],
    *[(f"BM_SwarmLanesAvx2/vehicles:10000/lanes:{n}",
       f"lanes: 10,000 vehicles of Simulation 1's family, one core, "
       f"{'scalar (TrackingController)' if n == 1 else f'TrackingLanes<{n}>'}, -mavx2 -mfma", None)
      for n in (1, 4, 8)],
    ("BM_PeakFlopsBuild", "peak double FLOP/s of the build's flags: 28 multiply-add chains, SSE2 mulpd + addpd",
     None),
    ("BM_PeakFlopsAvx2Fma", "peak double FLOP/s of the core: 12 x 4 chains of AVX2 FMA, vfmadd...pd (an FMA = 2 FLOPs)",
     None),
    ("BM_StreamTriad", "STREAM triad a = b + s c, 3 x 64 MB of doubles (24 bytes per element counted)", None),
]


def _google_benchmark(cpp: dict[str, Any], name: str) -> float | None:
    """Real time of one iteration of benchmark `name` in seconds, or None."""
    for b in cpp.get("benchmarks", []):
        if b.get("name") == name and b.get("run_type", "iteration") == "iteration" and "error_occurred" not in b:
            scale = {"ns": 1e-9, "us": 1e-6, "ms": 1e-3, "s": 1.0}[b.get("time_unit", "ns")]
            return float(b["real_time"]) * scale
    return None


def _cpp_rows(cpp_json: dict[str, Any]) -> dict[str, Any]:
    out = {}
    for key, label, _ in _CPP_ROWS:
        t = _google_benchmark(cpp_json, key)
        if t is None:
            continue
        row: dict[str, Any] = {"label": label, "time_s": t}
        for b in cpp_json.get("benchmarks", []):
            if b.get("name") == key:
                for counter in ("per_step", "per_vehicle_step", "per_td", "items_per_second", "flops",
                                "bytes_per_second"):
                    if counter in b:
                        row[counter] = float(b[counter])
        out[key] = row
    return out


#: (mode in flops.json, the closed-loop benchmark timed for it)
_LIMIT_MODES = (("ideal", "BM_ClosedLoopPerVehicle"), ("truth", "BM_ClosedLoopPerVehicleTruthWorld"))


def _limit(cpp_rows: dict[str, Any], flops: dict[str, Any]) -> dict[str, Any]:
    """Item 5's distance to the machine's limit: the FLOPs per vehicle-step counted by ``scripts/flops.sh``
    (``flops``, its JSON) against the core's peaks measured in the same C++ run (``BM_PeakFlopsAvx2Fma``, the
    build's own ``BM_PeakFlopsBuild``): the time the work would take at each peak (the compute bound) and the
    measured closed loop's multiple of it. Modes or peaks not measured are left out."""
    peaks = {name: cpp_rows.get(key, {}).get("flops") for name, key in
             (("avx2_fma", "BM_PeakFlopsAvx2Fma"), ("build", "BM_PeakFlopsBuild"))}
    out: dict[str, Any] = {}
    for mode, bench in _LIMIT_MODES:
        counted = flops.get(mode)
        measured = cpp_rows.get(bench, {}).get("time_s")
        if not isinstance(counted, dict) or not counted.get("flops") or measured is None:
            continue
        row: dict[str, Any] = {"flops": float(counted["flops"]), "libm_flops": counted.get("libm_flops"),
                               "benchmark": bench, "measured_s": measured}
        for name, peak in peaks.items():
            if peak:
                bound = row["flops"] / peak
                row[f"bound_{name}_s"] = bound
                row[f"measured_over_{name}"] = measured / bound
        out[mode] = row
    return out
