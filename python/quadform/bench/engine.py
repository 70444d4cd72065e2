"""The timings of quadform's engine from Python: (a) Simulation 2 against the NumPy reference, (c) and (d)
``run_batch`` on 1 and 2 threads and 10,000 runs, (e) a leader and 100 followers, (f) the swarm scale."""

from __future__ import annotations

import json
import statistics
import sys
import time
from typing import Any

from .timing import _median

#: The whole truth world on every vehicle (issue 13, item 4): rigid-body dynamics, motor lag 20 ms, drag 0.1, Dryden
#: wind (light turbulence 0.77 m/s on 2 m/s), each vehicle its own gust phase, a fleet drawn +-10 %, noisy sensors.
#: The same world as cpp/bench/truth_world.hpp's with_truth_world (the C++ truth-world rows).
TRUTH_WORLD: dict[str, Any] = {
    "truth.dynamics": "rigid_body", "truth.motor_time_constant": 0.02, "truth.drag": [0.1, 0.1, 0.1],
    "truth.spread": 0.1, "disturbance.independent": True, "wind.model": "dryden", "wind.mean": [2.0, 0.0, 0.0],
    "wind.turbulence": 0.77, "sensors.position_std": 0.005, "sensors.velocity_std": 0.02,
    "sensors.attitude_std_deg": 0.1, "sensors.rate_std_deg": 0.5,
}

# ---------------------------------------------------------------------------------------------------------
# (a) Simulation 2


def bench_simulation2(quick: bool) -> dict[str, Any]:
    import quadform
    from quadform import _core, api, reference

    duration = 2.0 if quick else 50.0
    overrides = {"sim.duration": duration} if quick else None
    repeats, ref_repeats = (2, 1) if quick else (15, 2)
    result = quadform.run_formation("tuned", overrides=overrides)
    scenario, _ = api.formation_scenario("tuned", overrides=overrides)
    t_py = _median(lambda: quadform.run_formation("tuned", overrides=overrides), repeats)
    truth = {**(overrides or {}), **TRUTH_WORLD}
    truth_diverged = bool(quadform.run_formation("tuned", overrides=truth, keep_arrays=False).diverged)
    t_truth = _median(lambda: quadform.run_formation("tuned", overrides=truth), repeats)
    t_truth_2 = _median(lambda: quadform.run_formation("tuned", overrides=truth, threads=2), repeats)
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
        "run_formation_truth_world_s": t_truth,
        "run_formation_truth_world_2_threads_s": t_truth_2,
        "truth_world_diverged": truth_diverged,
        "raw_compiled_s": t_raw,
        "reference_s": t_ref,
        "reference_vs_run_formation": t_ref / t_py,
        "reference_vs_raw_compiled": t_ref / t_raw,
    }


# ---------------------------------------------------------------------------------------------------------
# (c), (d) run_batch


def _batch_overrides(n: int, kind: str = "tracking") -> list[dict[str, Any]]:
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


def bench_batch(n: int, quick: bool, kind: str = "tracking", keep_arrays: bool = False) -> dict[str, Any]:
    """N runs of `kind` through run_batch on 1 and 2 threads, in alternating pairs (1, 2, 1, 2, ...: a drift of
    the host's speed meets both alike). The speed-up is the best 1-thread time over the best 2-thread time
    (best of 5 each, 1 with --quick: what the code can do when the host lets it); the medians' ratio beside."""
    import quadform

    if not hasattr(quadform, "run_batch"):
        return {"available": False, "runs": n, "note": "run_batch not available"}
    repeats = 1 if quick else 5
    t1s: list[float] = []
    t2s: list[float] = []
    try:
        _run_batch(min(n, 4), 1, kind, keep_arrays)  # warm-up
        for _ in range(repeats):
            t1s.append(_run_batch(n, 1, kind, keep_arrays))
            t2s.append(_run_batch(n, 2, kind, keep_arrays))
    except Exception as exc:  # the row says what failed; the benchmark goes on
        return {"available": False, "runs": n, "note": f"run_batch failed: {type(exc).__name__}: {exc}"}
    t1, t2 = min(t1s), min(t2s)
    out: dict[str, Any] = {
        "available": True, "runs": n, "repeats": repeats, "keep_arrays": keep_arrays, "threads_1_s": t1,
        "threads_2_s": t2, "runs_per_s_1": n / t1, "runs_per_s_2": n / t2, "speedup_2_vs_1": t1 / t2,
        "threads_1_s_all": t1s, "threads_2_s_all": t2s,
        "speedup_2_vs_1_median": statistics.median(t1s) / statistics.median(t2s),
    }
    if kind != "tracking" or keep_arrays:
        return out
    try:
        out.update(_batch_breakdown(n))
    except Exception as exc:  # private pieces that may change: the breakdown is informative only
        out["breakdown_note"] = f"breakdown not measured: {type(exc).__name__}: {exc}"
    return out


def _batch_breakdown(n: int) -> dict[str, Any]:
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


def bench_batch_10000(quick: bool) -> dict[str, Any]:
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


def big_formation_overrides(followers: int, duration: float) -> dict[str, Any]:
    """Overrides on the tuned formation preset: the library's grid formation, 10 followers per row, 4 m apart
    (the same scenario as cpp/bench's BM_Formation100Followers)."""
    from ..api import grid_formation

    return {**grid_formation(followers, 4.0, 10), "sim.duration": float(duration)}


def bench_formation_100(quick: bool) -> dict[str, Any]:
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
    separation = result.metrics["min_separation"]
    return {
        "followers": followers,
        "duration_s": duration,
        "steps": steps,
        "repeats": repeats,
        "diverged": bool(result.diverged),
        "min_separation_m": None if separation is None else float(separation),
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
world = json.loads(sys.argv[5])
overrides = {**quadform.grid_formation(n - 1), "sim.duration": duration, "sim.record_every": 10, **world}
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


def _swarm_run(vehicles: int, duration: float, threads: int, repeats: int, truth: bool = False,
               lanes: int = 1) -> dict[str, Any]:
    """One count in a fresh interpreter (so that its peak resident memory is its own): the tuned grid
    formation (quadform.grid_formation, square, 4 m), recording every 10th row, no arrays kept, best of
    `repeats` wall times of run_formation (scenario built, run, metrics); `truth`: with :data:`TRUTH_WORLD`;
    `lanes`: sim.lanes."""
    import subprocess

    world = json.dumps({**(TRUTH_WORLD if truth else {}), **({"sim.lanes": lanes} if lanes > 1 else {})})
    done = subprocess.run([sys.executable, "-c", _SWARM_CHILD, str(vehicles), str(duration), str(threads),
                           str(repeats), world], capture_output=True, text=True, timeout=3600)
    if done.returncode != 0:
        return {"available": False, "note": (done.stderr.strip().splitlines() or ["failed"])[-1]}
    out: dict[str, Any] = json.loads(done.stdout.strip().splitlines()[-1])
    steps = int(round(duration / 0.01)) + 1
    out.update(available=True, vehicles=vehicles, duration_s=duration, threads=threads, repeats=repeats, truth=truth,
               lanes=lanes, per_vehicle_step_s=out["wall_s"] / (steps * vehicles))
    return out


#: sim.lanes of the swarm's lanes rows: the vehicles in groups of 4 (two SSE2 instructions an operation), the
#: fastest of 2, 4 and 8 at 10,000 vehicles in this build (README, "Vehicles in SIMD lanes").
SWARM_LANES = 4


def bench_swarm(quick: bool) -> dict[str, Any]:
    """Swarm scale: 10 .. 10,000 vehicles on 1 and 2 threads (10 s of flight; best of 3, 1 at 10,000), in the
    ideal world one by one and in lanes (:data:`SWARM_LANES`), then with the whole truth world on
    (:data:`TRUTH_WORLD`; the lanes do not fly it)."""
    counts = (10, 100) if quick else (10, 100, 1000, 10000)
    duration = 1.0 if quick else 10.0
    rows = []
    for truth, lanes in ((False, 1), (False, SWARM_LANES), (True, 1)):
        for n in counts:
            for threads in (1, 2):
                repeats = 1 if quick or n >= 10000 else 3
                rows.append(_swarm_run(n, duration, threads, repeats, truth, lanes))
    return {"duration_s": duration, "rows": rows}
