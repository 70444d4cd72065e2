"""Benchmarks measured from Python on this machine, in one run: ``python -m quadform.bench [--json FILE]``.

What is measured (every number is a wall-clock time on this machine; nothing here asserts on times):

(a) Simulation 2 with the tuned gains: ``quadform.run_formation("tuned")`` (compiled run + metrics), the raw
    compiled loop ``quadform._core.simulate_formation`` (no metrics), and the NumPy reference
    ``quadform.reference.simulate_formation`` on the same scenario; medians and the ratio.
(b) One vehicle's control period (controller + plant over 10 ms): quadform through a compiled loop (a whole
    Simulation 1 run divided by its 3000 steps, and the Google Benchmark number from ``--cpp-json`` when
    given), against RotorPy's ``SE3Control`` + ``Multirotor`` stepped the same 10 ms from Python exactly as
    RotorPy's simulator steps them (one ``controller.update`` and one ``vehicle.step(state, control, 0.01)``
    per period; crazyflie parameters; a different vehicle and controller, so only the cost is compared).
    RotorPy is the optional extra ``bench`` (``pip install rotorpy``); without it the row says so.
(c) ``quadform.run_batch`` throughput on 1 and 2 threads for a batch of N Simulation-1 runs, and the speed-up;
    the same for 40 tuned Simulation-2 runs.
(d) 10,000 Simulation-1 runs through ``run_batch`` (all cores; skipped with ``--quick``).
(e) A leader and 100 followers for 50 s, the tuned gains, from Python (``run_formation`` with overrides).
(f) Swarm scale: the tuned grid formation (``quadform.grid_formation``) of 10, 100, 1,000 and 10,000 vehicles for
    10 s, recording every 10th row, no arrays kept, on 1 and 2 threads of one run, each count in a fresh
    interpreter for its peak resident memory.

The machine (CPU model, cores, NumPy version) is printed with the table. ``--quick`` is a smoke mode
(shorter runs, fewer repeats) for the test suite: its numbers are not comparable with a full run.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time
import warnings
from pathlib import Path
from typing import Any, Callable

import numpy as np

from ._help import plain

# Targets of issue 4, shown beside the numbers (never asserted).
TARGETS = {
    "adrc_step_ns": 10.0,
    "closed_loop_step_us": 0.5,
    "sim2_python_ms": 10.0,
    "sim2_vs_reference": 300.0,
    "step_vs_rotorpy": 300.0,
    "batch_speedup": 1.7,
    "batch_arrays_speedup": 1.8,      # issue 13: run_batch with its default keep_arrays=True
    "batch_10000_s": 30.0,
    "formation_100_s": 1.0,
    "step_vs_rotorpy_truth": 1000.0,   # issue 13: RotorPy (motors, drag) / quadform's truth world
    "swarm_cost_ratio": 1.3,          # issue 13: per vehicle-step at 10,000 vehicles / at 10
    "swarm_threads_speedup": 1.7,     # issue 13: 1000 vehicles, 2 threads / 1
    "swarm_peak_mb": 1000.0,          # issue 13: 10,000 vehicles, 10 s, record_every = 10
    "swarm_headline_s": 5.0,          # issue 13: 10,000 vehicles, 10 s of flight, 2 cores, with metrics
}

# Google Benchmark names (cpp/bench) shown in the table, with the ADRC-step target where it applies.
_CPP_ROWS = [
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
    ("BM_Simulation1", "Simulation 1 (simulate_tracking, 3000 steps)", None),
    ("BM_Simulation2Tuned", "Simulation 2 tuned (simulate_formation, 3 vehicles x 5000 steps)", None),
    ("BM_Formation100Followers/followers:100", "101 vehicles x 5000 steps (simulate_formation)", None),
    *[(f"BM_Swarm/vehicles:{n}/threads:{t}/real_time", f"swarm: {n:,} vehicles, {t} thread{'s' if t > 1 else ''}, "
       f"{2 if n >= 10000 else 10} s, record_every 10 (FormationSimulation rerun)", None)
      for n in (10, 100, 1000, 10000) for t in (1, 2)],
]


# ---------------------------------------------------------------------------------------------------------
# Helpers


def _times(fn: Callable[[], Any], repeats: int, warmup: int = 1) -> list[float]:
    for _ in range(warmup):
        fn()
    out = []
    for _ in range(max(1, repeats)):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return out


def _median(fn: Callable[[], Any], repeats: int, warmup: int = 1) -> float:
    return statistics.median(_times(fn, repeats, warmup))


def _machine() -> dict:
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            for line in f:
                if line.lower().startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    try:
        usable = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        usable = os.cpu_count() or 1
    import quadform

    return {
        "cpu": cpu,
        "cores": os.cpu_count() or 1,
        "cores_usable": usable,
        "numpy": np.__version__,
        "python": platform.python_version(),
        "platform": platform.platform(),
        "quadform": quadform.__version__,
        "rotorpy": _rotorpy_version(),
    }


def _rotorpy_version() -> str | None:
    try:
        from importlib.metadata import PackageNotFoundError, version
    except ImportError:  # pragma: no cover
        return None
    try:
        return version("rotorpy")
    except PackageNotFoundError:
        return None


def _fmt_time(seconds: float | None) -> str:
    if seconds is None:
        return "-"
    if seconds >= 1.0:
        return f"{seconds:.3g} s"
    if seconds >= 1e-3:
        return f"{seconds * 1e3:.3g} ms"
    if seconds >= 1e-6:
        return f"{seconds * 1e6:.3g} us"
    return f"{seconds * 1e9:.3g} ns"


def _fmt_ratio(x: float | None) -> str:
    return "-" if x is None else f"{x:,.0f}x" if x >= 100 else f"{x:.3g}x"


def _met(ok: bool | None) -> str:
    return "-" if ok is None else ("yes" if ok else "**no**")


def big_formation_overrides(followers: int, duration: float) -> dict:
    """Overrides on the tuned formation preset: the library's grid formation, 10 followers per row, 4 m apart
    (the same scenario as cpp/bench's BM_Formation100Followers)."""
    from .api import grid_formation

    return {**grid_formation(followers, 4.0, 10), "sim.duration": float(duration)}


# ---------------------------------------------------------------------------------------------------------
# (a) Simulation 2


def bench_simulation2(quick: bool) -> dict:
    import quadform
    from quadform import _core, api, reference

    duration = 2.0 if quick else 50.0
    overrides = {"sim.duration": duration} if quick else None
    repeats, ref_repeats = (2, 1) if quick else (15, 2)
    result = quadform.run_formation("tuned", overrides=overrides)
    scenario, _ = api.formation_scenario("tuned", overrides=overrides)
    t_py = _median(lambda: quadform.run_formation("tuned", overrides=overrides), repeats)
    t_raw = _median(lambda: _core.simulate_formation(scenario), repeats)
    t_ref = _median(lambda: reference.simulate_formation(result.scenario), ref_repeats, warmup=0)
    steps = int(round(duration / result.scenario["sim"]["control_period"]))
    return {
        "duration_s": duration,
        "vehicles": len(result.scenario["vehicles"]),
        "steps": steps,
        "diverged": bool(result.diverged),
        "repeats": repeats,
        "reference_repeats": ref_repeats,
        "run_formation_s": t_py,
        "raw_compiled_s": t_raw,
        "reference_s": t_ref,
        "reference_vs_run_formation": t_ref / t_py,
        "reference_vs_raw_compiled": t_ref / t_raw,
    }


# ---------------------------------------------------------------------------------------------------------
# (b) One vehicle's control period


def _google_benchmark(cpp: dict, name: str) -> float | None:
    """Real time of one iteration of benchmark `name` in seconds, or None."""
    for b in cpp.get("benchmarks", []):
        if b.get("name") == name and b.get("run_type", "iteration") == "iteration" and "error_occurred" not in b:
            scale = {"ns": 1e-9, "us": 1e-6, "ms": 1e-3, "s": 1.0}[b.get("time_unit", "ns")]
            return float(b["real_time"]) * scale
    return None


def bench_rotorpy(periods: int) -> dict:
    """RotorPy's SE3Control + Multirotor (crazyflie parameters, its defaults: aerodynamics on, RK45 through
    scipy's solve_ivp), stepped as rotorpy.simulate does: per 10 ms period the wind (none) is set, one
    vehicle.step(state, control, t_step) and one controller.update(t, state, flat). From rest at the origin
    to a hover setpoint at (0.5, 0.3, 0.3) m."""
    h = 0.01
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            from rotorpy.controllers.quadrotor_control import SE3Control
            from rotorpy.trajectories.hover_traj import HoverTraj
            from rotorpy.vehicles.crazyflie_params import quad_params
            from rotorpy.vehicles.multirotor import Multirotor

            vehicle = Multirotor(quad_params)
            controller = SE3Control(quad_params)
            trajectory = HoverTraj(x0=np.array([0.5, 0.3, 0.3]))
            state = {k: np.array(v, dtype=float) for k, v in vehicle.initial_state.items()}
            t = 0.0
            control = controller.update(t, state, trajectory.update(t))
            warm = 5
            t0 = 0.0
            for k in range(warm + periods):
                if k == warm:
                    t0 = time.perf_counter()
                t += h
                state["wind"] = np.zeros(3)
                state = vehicle.step(state, control, h)
                control = controller.update(t, state, trajectory.update(t))
            elapsed = time.perf_counter() - t0
    except ImportError as exc:
        return {"available": False, "note": f"rotorpy not importable ({exc}); pip install rotorpy"}
    except Exception as exc:  # a RotorPy version with another API: the row says so, the run goes on
        return {"available": False, "note": f"rotorpy failed: {type(exc).__name__}: {exc}"}
    return {
        "available": True,
        "version": _rotorpy_version(),
        "periods": periods,
        "per_step_s": elapsed / periods,
        "final_position": [float(x) for x in state["x"]],
        "note": "crazyflie (27 g) with SE3Control, RK45; quadform's vehicle is Table 1's (1 kg) with ADRC",
    }


def bench_step(quick: bool, cpp: dict) -> dict:
    from quadform import _core, api

    scenario, _ = api.tracking_scenario("paper")
    steps = int(round(scenario.sim.duration / scenario.sim.control_period))
    t_sim1 = _median(lambda: _core.simulate_tracking(scenario), 3 if quick else 30)
    per_loop = t_sim1 / steps
    per_gb = _google_benchmark(cpp, "BM_ClosedLoopPerVehicle")
    per_truth = _google_benchmark(cpp, "BM_ClosedLoopPerVehicleTruthWorld")
    rp = bench_rotorpy(10 if quick else 300)
    out = {
        "sim1_steps": steps,
        "sim1_compiled_s": t_sim1,
        "quadform_sim1_loop_per_step_s": per_loop,
        "quadform_google_benchmark_per_step_s": per_gb,
        "rotorpy": rp,
        "rotorpy_vs_sim1_loop": None,
        "rotorpy_vs_google_benchmark": None,
        "quadform_truth_world_google_benchmark_per_step_s": per_truth,
        "rotorpy_vs_truth_world": None,
    }
    if rp.get("available"):
        out["rotorpy_vs_sim1_loop"] = rp["per_step_s"] / per_loop
        if per_gb:
            out["rotorpy_vs_google_benchmark"] = rp["per_step_s"] / per_gb
        if per_truth:  # RotorPy's Multirotor models its motors and drag by default: like against like
            out["rotorpy_vs_truth_world"] = rp["per_step_s"] / per_truth
    return out


# ---------------------------------------------------------------------------------------------------------
# (c), (d) run_batch


def _batch_overrides(n: int, kind: str = "tracking") -> list[dict]:
    """N different runs: Simulation 1 over a mass of 0.95 .. 1.05 kg, Simulation 2 over vehicle 2's delay of
    0.10 .. 0.20 s."""
    if kind == "tracking":
        return [{"plant.mass": 0.95 + 0.1 * i / max(n - 1, 1)} for i in range(n)]
    return [{"vehicles.1.delay": round(0.10 + 0.10 * i / max(n - 1, 1), 2)} for i in range(n)]


def _run_batch(n: int, threads: int | None, kind: str = "tracking", keep_arrays: bool = False) -> float:
    import quadform

    overrides = _batch_overrides(n, kind)
    t0 = time.perf_counter()
    results = quadform.run_batch(kind=kind, preset="paper" if kind == "tracking" else "tuned", overrides=overrides,
                                 threads=threads, keep_arrays=keep_arrays)
    elapsed = time.perf_counter() - t0
    if len(results) != n:
        raise RuntimeError(f"run_batch returned {len(results)} results for {n} runs")
    return elapsed


def bench_batch(n: int, quick: bool, kind: str = "tracking", keep_arrays: bool = False) -> dict:
    import quadform

    if not hasattr(quadform, "run_batch"):
        return {"available": False, "runs": n, "note": "run_batch not available"}
    repeats = 1 if quick else 3
    try:
        _run_batch(min(n, 4), 1, kind, keep_arrays)  # warm-up
        t1 = statistics.median(_run_batch(n, 1, kind, keep_arrays) for _ in range(repeats))
        t2 = statistics.median(_run_batch(n, 2, kind, keep_arrays) for _ in range(repeats))
    except Exception as exc:  # the row says what failed; the benchmark goes on
        return {"available": False, "runs": n, "note": f"run_batch failed: {type(exc).__name__}: {exc}"}
    out = {
        "available": True, "runs": n, "repeats": repeats, "keep_arrays": keep_arrays, "threads_1_s": t1,
        "threads_2_s": t2, "runs_per_s_1": n / t1, "runs_per_s_2": n / t2, "speedup_2_vs_1": t1 / t2,
    }
    if kind != "tracking" or keep_arrays:
        return out
    try:
        out.update(_batch_breakdown(n))
    except Exception as exc:  # private pieces that may change: the breakdown is informative only
        out["breakdown_note"] = f"breakdown not measured: {type(exc).__name__}: {exc}"
    return out


def _batch_breakdown(n: int) -> dict:
    """Where a 1-thread batch's time goes, from the pieces run_batch is made of: building the N scenarios in
    Python (serial), validating them, the N compiled runs without arrays (what the thread pool divides), the
    results (serial)."""
    from quadform import _core, api

    overrides = _batch_overrides(n)
    t0 = time.perf_counter()
    runs = [api.scenario("tracking", "paper", o, validate=False) for o in overrides]
    t_build = time.perf_counter() - t0
    scenarios = [sc for sc, _ in runs]
    t0 = time.perf_counter()
    _core.validate_batch(scenarios, 1)
    t_validate = time.perf_counter() - t0
    t0 = time.perf_counter()
    raws = _core.simulate_tracking_batch(scenarios, 1, validate=False, keep_arrays=False)
    t_sim = time.perf_counter() - t0
    t0 = time.perf_counter()
    for (sc, name), raw in zip(runs, raws):
        api._tracking_result(sc, name, raw)
    t_results = time.perf_counter() - t0
    return {"serial_build_scenarios_s": t_build, "serial_validate_s": t_validate,
            "serial_compiled_runs_s": t_sim, "serial_metrics_results_s": t_results}


def bench_batch_10000(quick: bool) -> dict:
    import quadform

    n = 10_000
    if quick:
        return {"available": False, "runs": n, "note": "skipped (--quick)"}
    if not hasattr(quadform, "run_batch"):
        return {"available": False, "runs": n, "note": "run_batch not available"}
    try:
        t = _run_batch(n, None)
    except Exception as exc:
        return {"available": False, "runs": n, "note": f"run_batch failed: {type(exc).__name__}: {exc}"}
    return {"available": True, "runs": n, "threads": None, "seconds": t, "runs_per_s": n / t}


# ---------------------------------------------------------------------------------------------------------
# (e) 100 followers


def bench_formation_100(quick: bool) -> dict:
    import quadform
    from quadform import _core, api

    followers, duration = (10, 5.0) if quick else (100, 50.0)
    overrides = big_formation_overrides(followers, duration)
    repeats = 1 if quick else 3
    result = quadform.run_formation("tuned", overrides=overrides)
    scenario, _ = api.formation_scenario("tuned", overrides=overrides)
    t_py = _median(lambda: quadform.run_formation("tuned", overrides=overrides), repeats, warmup=0)
    t_raw = _median(lambda: _core.simulate_formation(scenario), repeats, warmup=0)
    steps = int(round(duration / result.scenario["sim"]["control_period"]))
    vehicles = followers + 1
    return {
        "followers": followers,
        "duration_s": duration,
        "steps": steps,
        "repeats": repeats,
        "diverged": bool(result.diverged),
        "min_separation_m": float(result.metrics["min_separation"]),
        "run_formation_s": t_py,
        "raw_compiled_s": t_raw,
        "raw_per_vehicle_step_s": t_raw / (steps * vehicles),
    }


# ---------------------------------------------------------------------------------------------------------
# (f) swarm scale

_SWARM_CHILD = """
import json, resource, sys, time
import quadform
n, duration, threads, repeats = int(sys.argv[1]), float(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4])
overrides = {**quadform.grid_formation(n - 1), "sim.duration": duration, "sim.record_every": 10}
best = None
for _ in range(repeats):
    t0 = time.perf_counter()
    r = quadform.run_formation("tuned", overrides=overrides, threads=threads, keep_arrays=False)
    dt = time.perf_counter() - t0
    best = dt if best is None else min(best, dt)
# VmHWM: this process's own peak (ru_maxrss keeps the parent's across exec on Linux).
hwm = [line.split()[1] for line in open("/proc/self/status") if line.startswith("VmHWM:")]
peak = float(hwm[0]) / 1024.0 if hwm else resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
print(json.dumps({"wall_s": best, "diverged": bool(r.diverged), "pairs": len(r.metrics["pairs"]), "peak_mb": peak}))
"""


def _swarm_run(vehicles: int, duration: float, threads: int, repeats: int) -> dict:
    """One count in a fresh interpreter (so that its peak resident memory is its own): the tuned grid
    formation (quadform.grid_formation, square, 4 m), recording every 10th row, no arrays kept, best of
    `repeats` wall times of run_formation (scenario built, run, metrics)."""
    import subprocess

    done = subprocess.run([sys.executable, "-c", _SWARM_CHILD, str(vehicles), str(duration), str(threads),
                           str(repeats)], capture_output=True, text=True, timeout=3600)
    if done.returncode != 0:
        return {"available": False, "note": (done.stderr.strip().splitlines() or ["failed"])[-1]}
    out = json.loads(done.stdout.strip().splitlines()[-1])
    steps = int(round(duration / 0.01)) + 1
    out.update(available=True, vehicles=vehicles, duration_s=duration, threads=threads, repeats=repeats,
               per_vehicle_step_s=out["wall_s"] / (steps * vehicles))
    return out


def bench_swarm(quick: bool) -> dict:
    """Issue 13: 10 .. 10,000 vehicles on 1 and 2 threads (10 s of flight; best of 3, 1 at 10,000)."""
    counts = (10, 100) if quick else (10, 100, 1000, 10000)
    duration = 1.0 if quick else 10.0
    rows = []
    for n in counts:
        for threads in (1, 2):
            repeats = 1 if quick or n >= 10000 else 3
            rows.append(_swarm_run(n, duration, threads, repeats))
    return {"duration_s": duration, "rows": rows}


# ---------------------------------------------------------------------------------------------------------
# Report


def _targets(r: dict) -> list[dict]:
    """Each target of issue 4 with the measured value (None when not measured) and whether it is met (None when
    not measured, and always in the quick mode, whose shortened runs are not what the targets are about)."""
    rows = []

    def add(name: str, value: float | None, target: float, at_most: bool, unit: str) -> None:
        met = None if value is None or r["quick"] else (value <= target if at_most else value >= target)
        rows.append({"name": name, "value": value, "target": target, "at_most": at_most, "unit": unit, "met": met})

    cpp = r["cpp"]
    for key, label, kind in _CPP_ROWS:
        if kind == "adrc":
            v = cpp.get(key, {}).get("time_s")
            add(f"C++ {label}", None if v is None else v * 1e9, TARGETS["adrc_step_ns"], True, "ns")
        elif kind == "adrc_td3":
            v = cpp.get(key, {}).get("per_td")
            add(f"C++ {label}", None if v is None else v * 1e9, TARGETS["adrc_step_ns"], True, "ns per TD")
    v = cpp.get("BM_ClosedLoopPerVehicleTruthWorld", {}).get("time_s")
    add("C++ closed loop per vehicle per control period, truth world on", None if v is None else v * 1e6,
        TARGETS["closed_loop_step_us"], True, "us")
    v = r["per_vehicle_step"]["quadform_google_benchmark_per_step_s"]
    add("C++ closed loop per vehicle per control period", None if v is None else v * 1e6,
        TARGETS["closed_loop_step_us"], True, "us")
    s2 = r["simulation2"]
    if s2["duration_s"] == 50.0:
        add("Simulation 2 (tuned) from Python", s2["run_formation_s"] * 1e3, TARGETS["sim2_python_ms"], True, "ms")
    add("Simulation 2: NumPy reference / run_formation", s2["reference_vs_run_formation"],
        TARGETS["sim2_vs_reference"], False, "x")
    add("per-vehicle step: RotorPy / quadform", r["per_vehicle_step"]["rotorpy_vs_sim1_loop"],
        TARGETS["step_vs_rotorpy"], False, "x")
    add("per-vehicle step, motors and drag on in both: RotorPy / quadform truth world",
        r["per_vehicle_step"]["rotorpy_vs_truth_world"], TARGETS["step_vs_rotorpy_truth"], False, "x")
    b = r["batch"]
    add(f"run_batch {b['runs']} runs: 2 threads / 1 thread", b.get("speedup_2_vs_1"), TARGETS["batch_speedup"], False,
        "x")
    ba = r["batch_arrays"]
    add(f"run_batch {ba['runs']} runs with their arrays: 2 threads / 1 thread", ba.get("speedup_2_vs_1"),
        TARGETS["batch_arrays_speedup"], False, "x")
    add("10,000 Simulation-1 runs through run_batch", r["batch_10000"].get("seconds"), TARGETS["batch_10000_s"], True,
        "s")
    f = r["formation_100"]
    if f["followers"] == 100:
        add("100-follower 50 s formation from Python", f["run_formation_s"], TARGETS["formation_100_s"], True, "s")
    sw = {(x["vehicles"], x["threads"]): x for x in r["swarm"]["rows"] if x.get("available")}
    if (10, 1) in sw and (10000, 1) in sw:
        add("swarm: per vehicle-step at 10,000 vehicles / at 10 (1 thread)",
            sw[10000, 1]["per_vehicle_step_s"] / sw[10, 1]["per_vehicle_step_s"], TARGETS["swarm_cost_ratio"], True,
            "x")
    if (1000, 1) in sw and (1000, 2) in sw:
        add("swarm: 1000 vehicles, 2 threads / 1", sw[1000, 1]["wall_s"] / sw[1000, 2]["wall_s"],
            TARGETS["swarm_threads_speedup"], False, "x")
    if (10000, 2) in sw:
        add("swarm: 10,000 vehicles, 10 s, peak resident memory", sw[10000, 2]["peak_mb"], TARGETS["swarm_peak_mb"],
            True, "MB")
        add("swarm: 10,000 vehicles, 10 s of flight, 2 threads, wall", sw[10000, 2]["wall_s"],
            TARGETS["swarm_headline_s"], True, "s")
    return rows


def _cpp_rows(cpp_json: dict) -> dict:
    out = {}
    for key, label, _ in _CPP_ROWS:
        t = _google_benchmark(cpp_json, key)
        if t is None:
            continue
        row: dict[str, Any] = {"label": label, "time_s": t}
        for b in cpp_json.get("benchmarks", []):
            if b.get("name") == key:
                for counter in ("per_step", "per_vehicle_step", "per_td", "items_per_second"):
                    if counter in b:
                        row[counter] = float(b[counter])
        out[key] = row
    return out


def markdown(r: dict) -> str:
    m = r["machine"]
    lines = [
        f"Machine: {m['cpu']}, {m['cores']} cores ({m['cores_usable']} usable), Python {m['python']}, "
        f"NumPy {m['numpy']}, quadform {m['quadform']}, RotorPy {m['rotorpy'] or 'not installed'}"
        + (" -- QUICK smoke mode: shortened runs, numbers not comparable" if r["quick"] else ""),
        "",
        "| measurement | value | target | met |",
        "|---|---|---|---|",
    ]
    targets = {t["name"]: t for t in r["targets"]}

    def row(label: str, value: str, target_name: str | None = None) -> None:
        t = targets.get(target_name) if target_name else None
        if t is None:
            lines.append(f"| {label} | {value} | | |")
        else:
            sign = "<=" if t["at_most"] else ">="
            unit = t["unit"]
            tgt = f"{sign} {t['target']:g}{unit if unit == 'x' else ' ' + unit}"
            lines.append(f"| {label} | {value} | {tgt} | {_met(t['met'])} |")

    for key, label, kind in _CPP_ROWS:
        c = r["cpp"].get(key)
        if c is None:
            continue
        value = _fmt_time(c["time_s"])
        per = {"per_step": "step", "per_vehicle_step": "vehicle-step", "per_td": "TD"}
        for counter, what in per.items():
            if counter in c:
                value += f" ({_fmt_time(c[counter])} per {what})"
        name = f"C++ {label}" if kind in ("adrc", "adrc_td3") else {
            "closed_loop": "C++ closed loop per vehicle per control period",
            "closed_loop_truth": "C++ closed loop per vehicle per control period, truth world on"}.get(kind)
        row(f"C++ (Google Benchmark): {label}", value, name)
    if not r["cpp"]:
        lines.append("| C++ (Google Benchmark) | not measured (no --cpp-json; scripts/bench.sh runs it) | | |")

    s2 = r["simulation2"]
    tag = f"Simulation 2 tuned ({s2['vehicles']} vehicles, {s2['duration_s']:g} s)"
    row(f"{tag}: quadform.run_formation (median of {s2['repeats']})", _fmt_time(s2["run_formation_s"]),
        "Simulation 2 (tuned) from Python")
    row(f"{tag}: compiled loop _core.simulate_formation, no metrics", _fmt_time(s2["raw_compiled_s"]))
    row(f"{tag}: NumPy reference (median of {s2['reference_repeats']})", _fmt_time(s2["reference_s"]))
    row(f"{tag}: reference / run_formation", _fmt_ratio(s2["reference_vs_run_formation"]),
        "Simulation 2: NumPy reference / run_formation")
    row(f"{tag}: reference / compiled loop", _fmt_ratio(s2["reference_vs_raw_compiled"]))

    st = r["per_vehicle_step"]
    row("per-vehicle control period (controller + plant, 10 ms): quadform, Simulation 1 compiled loop / "
        f"{st['sim1_steps']} steps", _fmt_time(st["quadform_sim1_loop_per_step_s"]))
    rp = st["rotorpy"]
    if rp.get("available"):
        row(f"per-vehicle control period: RotorPy {rp['version']} SE3Control + Multirotor.step, 10 ms "
            f"(mean of {rp['periods']}; {rp['note']})", _fmt_time(rp["per_step_s"]))
        row("per-vehicle control period: RotorPy / quadform (compiled loop)", _fmt_ratio(st["rotorpy_vs_sim1_loop"]),
            "per-vehicle step: RotorPy / quadform")
        if st["rotorpy_vs_google_benchmark"] is not None:
            row("per-vehicle control period: RotorPy / quadform (Google Benchmark)",
                _fmt_ratio(st["rotorpy_vs_google_benchmark"]))
        if st["rotorpy_vs_truth_world"] is not None:
            row("per-vehicle control period, motors and drag on in both: RotorPy / quadform's truth world "
                "(Google Benchmark)", _fmt_ratio(st["rotorpy_vs_truth_world"]),
                "per-vehicle step, motors and drag on in both: RotorPy / quadform truth world")
    else:
        row("per-vehicle control period: RotorPy", rp["note"], "per-vehicle step: RotorPy / quadform")

    b = r["batch"]
    bname = f"run_batch {b['runs']} runs: 2 threads / 1 thread"
    if b.get("available"):
        row(f"run_batch, {b['runs']} Simulation-1 runs, 1 thread", f"{b['runs_per_s_1']:,.0f} runs/s "
            f"({_fmt_time(b['threads_1_s'])})")
        row(f"run_batch, {b['runs']} Simulation-1 runs, 2 threads", f"{b['runs_per_s_2']:,.0f} runs/s "
            f"({_fmt_time(b['threads_2_s'])})")
        row("run_batch speed-up, 2 threads vs 1", _fmt_ratio(b["speedup_2_vs_1"]), bname)
        if "serial_compiled_runs_s" in b:
            parts = ("serial_build_scenarios_s", "serial_validate_s", "serial_compiled_runs_s",
                     "serial_metrics_results_s")
            row(f"the same {b['runs']} runs, 1 thread: scenarios built in Python / validated / compiled runs "
                "(no arrays) / results", " / ".join(_fmt_time(b[k]) for k in parts))
    else:
        row(f"run_batch, {b['runs']} Simulation-1 runs, 1 and 2 threads", b["note"], bname)
    ba = r["batch_arrays"]
    ba_name = f"run_batch {ba['runs']} runs with their arrays: 2 threads / 1 thread"
    if ba.get("available"):
        row(f"run_batch, {ba['runs']} Simulation-1 runs with their arrays (keep_arrays=True), 1 / 2 threads",
            f"{_fmt_time(ba['threads_1_s'])} / {_fmt_time(ba['threads_2_s'])} ({_fmt_ratio(ba['speedup_2_vs_1'])})",
            ba_name)
    else:
        row(f"run_batch, {ba['runs']} Simulation-1 runs with their arrays", ba["note"], ba_name)
    bf = r["batch_formation"]
    bf_name = f"run_batch, {bf['runs']} tuned Simulation-2 runs (keep_arrays=False), 1 / 2 threads"
    if bf.get("available"):
        row(bf_name, f"{_fmt_time(bf['threads_1_s'])} / {_fmt_time(bf['threads_2_s'])} "
            f"({_fmt_ratio(bf['speedup_2_vs_1'])})")
    else:
        row(bf_name, bf["note"])
    b10 = r["batch_10000"]
    b10_name = "10,000 Simulation-1 runs through run_batch"
    if b10.get("available"):
        row(f"{b10_name} (all cores, keep_arrays=False)",
            f"{_fmt_time(b10['seconds'])} ({b10['runs_per_s']:,.0f} runs/s)", b10_name)
    else:
        row(b10_name, b10["note"], b10_name)

    f = r["formation_100"]
    ftag = f"leader + {f['followers']} followers, {f['duration_s']:g} s"
    row(f"{ftag}: quadform.run_formation (median of {f['repeats']}; diverged: {'yes' if f['diverged'] else 'no'}, "
        f"min separation {f['min_separation_m']:.3g} m)", _fmt_time(f["run_formation_s"]),
        "100-follower 50 s formation from Python")
    row(f"{ftag}: compiled loop _core.simulate_formation, no metrics",
        f"{_fmt_time(f['raw_compiled_s'])} ({_fmt_time(f['raw_per_vehicle_step_s'])} per vehicle-step)")

    for x in r["swarm"]["rows"]:
        if not x.get("available"):
            row("swarm (tuned grid formation)", x["note"])
            continue
        row(f"swarm: {x['vehicles']:,} vehicles, {x['duration_s']:g} s, {x['threads']} thread"
            f"{'s' if x['threads'] > 1 else ''} (run_formation, record_every 10, no arrays; best of {x['repeats']})",
            f"{_fmt_time(x['wall_s'])} ({_fmt_time(x['per_vehicle_step_s'])} per vehicle-step, peak "
            f"{x['peak_mb']:,.0f} MB{', DIVERGED' if x['diverged'] else ''})")
    for t in r["targets"]:
        if t["name"].startswith("swarm:"):
            row(t["name"], f"{t['value']:.3g} {t['unit']}", t["name"])
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m quadform.bench", description=plain(__doc__.split("\n\n")[0]))
    parser.add_argument("--json", metavar="FILE", help="write every number as JSON to FILE")
    parser.add_argument("--cpp-json", metavar="FILE", default=None,
                        help="Google Benchmark JSON of cpp/bench (quadform_bench --benchmark_out=FILE) to include")
    parser.add_argument("--quick", action="store_true", help="fast smoke mode (shortened runs, few repeats)")
    parser.add_argument("--threads-batch", metavar="N", type=int, default=200,
                        help="Simulation-1 runs in the 1-vs-2-thread run_batch comparison (default 200)")
    args = parser.parse_args(argv)
    if args.threads_batch < 1:
        parser.error("--threads-batch must be at least 1")

    cpp_json: dict = {}
    if args.cpp_json:
        try:
            cpp_json = json.loads(Path(args.cpp_json).read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            print(f"bench: cannot read {args.cpp_json}: {exc}; C++ rows left out", file=sys.stderr)
    n_batch = min(args.threads_batch, 10) if args.quick else args.threads_batch

    t_start = time.perf_counter()
    r: dict[str, Any] = {"machine": _machine(), "quick": bool(args.quick)}
    r["cpp"] = _cpp_rows(cpp_json)
    r["simulation2"] = bench_simulation2(args.quick)
    r["per_vehicle_step"] = bench_step(args.quick, cpp_json)
    r["batch"] = bench_batch(n_batch, args.quick)
    r["batch_arrays"] = bench_batch(n_batch, args.quick, keep_arrays=True)
    r["batch_formation"] = bench_batch(4 if args.quick else 40, args.quick, "formation")
    r["batch_10000"] = bench_batch_10000(args.quick)
    r["formation_100"] = bench_formation_100(args.quick)
    r["swarm"] = bench_swarm(args.quick)
    r["targets"] = _targets(r)
    r["elapsed_s"] = time.perf_counter() - t_start

    print(markdown(r))
    text = json.dumps(r, indent=2, allow_nan=False)
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(text + "\n", encoding="utf-8")
        print(f"\n(JSON: {args.json})")
    else:
        print()
        print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
