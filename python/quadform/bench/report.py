"""The benchmark's report: its targets (:data:`TARGETS`, :func:`_targets`) and the markdown table of every number
(:func:`markdown`)."""

from __future__ import annotations

from functools import partial
from typing import Any

from .._format import cell, markdown_table, number
from .cpp import _CPP_ROWS

# The performance targets, shown beside the numbers (never asserted).
TARGETS = {
    "adrc_step_ns": 10.0,
    "closed_loop_step_us": 0.5,
    "sim2_python_ms": 10.0,
    "sim2_truth_python_ms": 12.0,     # the same with the whole truth world on (bench.engine.TRUTH_WORLD)
    "sim2_vs_reference": 300.0,
    "step_vs_rotorpy": 300.0,
    "batch_speedup": 1.7,
    "batch_arrays_speedup": 1.8,      # run_batch with its default keep_arrays=True
    "batch_10000_s": 30.0,
    "formation_100_s": 1.0,
    "step_vs_rotorpy_truth": 1000.0,   # RotorPy (motors, drag) / quadform's truth world
    "swarm_cost_ratio": 1.3,          # per vehicle-step at 10,000 vehicles / at 10
    "swarm_threads_speedup": 1.7,     # 1000 vehicles, 2 threads / 1
    "swarm_peak_mb": 1000.0,          # 10,000 vehicles, 10 s, record_every = 10
    "swarm_headline_s": 5.0,          # 10,000 vehicles, 10 s of flight, 2 cores, with metrics
    "swarm_lanes_ns": 200.0,          # per vehicle-step at 10,000 vehicles on one core (item 5: SIMD lanes)
}


#: a time and a ratio as the table writes them (``7.67 ms``, ``411x``, ``2,966x``)
_seconds = partial(number, digits=3, unit="s", prefixes="mun")
_ratio = partial(number, digits=3, unit="x", grouped=True)


def _batch_ratio(b: dict[str, Any]) -> str:
    """A batch's 2-thread speed-up: best time over best time, with how many and the medians' ratio beside."""
    text = _ratio(b["speedup_2_vs_1"])
    if "speedup_2_vs_1_median" in b and b.get("repeats", 1) > 1:
        text += f", best of {b['repeats']} alternating; medians {_ratio(b['speedup_2_vs_1_median'])}"
    return text


def _met(ok: bool | None) -> str:
    return "**no**" if ok is False else cell(ok)


def _targets(r: dict[str, Any]) -> list[dict[str, Any]]:
    """Each target of :data:`TARGETS` with the measured value (None when not measured) and whether it is met (None
    when not measured, and always in the quick mode, whose shortened runs are not what the targets are about)."""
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
        add("Simulation 2 (tuned) from Python, truth world on", s2["run_formation_truth_world_s"] * 1e3,
            TARGETS["sim2_truth_python_ms"], True, "ms")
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
    sw = {(x["vehicles"], x["threads"]): x for x in r["swarm"]["rows"]
          if x.get("available") and not x["truth"] and x.get("lanes", 1) == 1}
    # The headline and its memory: the fastest way this build flies 10,000 vehicles on 2 threads (one by one or
    # in lanes), named in the row.
    heads = [x for x in r["swarm"]["rows"] if x.get("available") and not x["truth"] and x["vehicles"] == 10000
             and x["threads"] == 2]
    head = min(heads, key=lambda x: x["wall_s"]) if heads else None
    if (10, 1) in sw and (10000, 1) in sw:
        add("swarm: per vehicle-step at 10,000 vehicles / at 10 (1 thread)",
            sw[10000, 1]["per_vehicle_step_s"] / sw[10, 1]["per_vehicle_step_s"], TARGETS["swarm_cost_ratio"], True,
            "x")
    if (1000, 1) in sw and (1000, 2) in sw:
        add("swarm: 1000 vehicles, 2 threads / 1", sw[1000, 1]["wall_s"] / sw[1000, 2]["wall_s"],
            TARGETS["swarm_threads_speedup"], False, "x")
    v = cpp.get("BM_Swarm/vehicles:10000/threads:1/block:64/truth:0/real_time", {}).get("per_vehicle_step")
    add("swarm: per vehicle-step at 10,000 vehicles, one core (C++, blocks of 64)", None if v is None else v * 1e9,
        TARGETS["swarm_lanes_ns"], True, "ns")
    for name, label in (("BM_SwarmLanes", "SSE2"), ("BM_SwarmLanesAvx2", "AVX2")):
        timed = {n: cpp[f"{name}/vehicles:10000/lanes:{n}"]["per_vehicle_step"] for n in (2, 4, 8)
                 if "per_vehicle_step" in cpp.get(f"{name}/vehicles:10000/lanes:{n}", {})}
        if timed:
            best = min(timed, key=lambda n: timed[n])
            add(f"lanes: per vehicle-step at 10,000 vehicles, one core, TrackingLanes<{best}> ({label})",
                timed[best] * 1e9, TARGETS["swarm_lanes_ns"], True, "ns")
    if head is not None:
        how = f"sim.lanes = {head['lanes']}" if head.get("lanes", 1) > 1 else "one by one"
        add(f"swarm: 10,000 vehicles, 10 s, peak resident memory ({how})", head["peak_mb"], TARGETS["swarm_peak_mb"],
            True, "MB")
        add(f"swarm: 10,000 vehicles, 10 s of flight, 2 threads, wall ({how})", head["wall_s"],
            TARGETS["swarm_headline_s"], True, "s")
    for name, label in (("BM_SwarmInLanes", "SSE2"), ("BM_SwarmInLanesAvx2", "AVX2")):
        timed = {n: cpp[f"{name}/vehicles:10000/threads:1/lanes:{n}/real_time"]["per_vehicle_step"] for n in (2, 4, 8)
                 if "per_vehicle_step" in cpp.get(f"{name}/vehicles:10000/threads:1/lanes:{n}/real_time", {})}
        if timed:
            best = min(timed, key=lambda n: timed[n])
            add(f"swarm: per vehicle-step at 10,000 vehicles, one core (C++, blocks of 64, sim.lanes = {best}, "
                f"{label})", timed[best] * 1e9, TARGETS["swarm_lanes_ns"], True, "ns")
    return rows


def markdown(r: dict[str, Any]) -> str:
    m = r["machine"]
    machine = (f"Machine: {m['cpu']}, {m['cores']} cores ({m['cores_usable']} usable), Python {m['python']}, "
               f"NumPy {m['numpy']}, quadform {m['quadform']}, RotorPy {m['rotorpy'] or 'not installed'}"
               + (" -- QUICK smoke mode: shortened runs, numbers not comparable" if r["quick"] else ""))
    table: list[list[str]] = []
    targets = {t["name"]: t for t in r["targets"]}

    def row(label: str, value: str, target_name: str | None = None) -> None:
        t = targets.get(target_name) if target_name else None
        if t is None:
            table.append([label, value, "", ""])
        else:
            sign = "<=" if t["at_most"] else ">="
            table.append([label, value, f"{sign} {number(t['target'], 6, t['unit'])}", _met(t["met"])])

    for key, label, kind in _CPP_ROWS:
        c = r["cpp"].get(key)
        if c is None:
            continue
        value = _seconds(c["time_s"])
        per = {"per_step": "step", "per_vehicle_step": "vehicle-step", "per_td": "TD"}
        for counter, what in per.items():
            if counter in c:
                value += f" ({_seconds(c[counter])} per {what})"
        if "flops" in c:
            value += f" ({c['flops'] / 1e9:.1f} GFLOP/s)"
        if "bytes_per_second" in c:
            value += f" ({c['bytes_per_second'] / 1e9:.1f} GB/s)"
        name = f"C++ {label}" if kind in ("adrc", "adrc_td3") else None if kind is None else {
            "closed_loop": "C++ closed loop per vehicle per control period",
            "closed_loop_truth": "C++ closed loop per vehicle per control period, truth world on"}.get(kind)
        row(f"C++ (Google Benchmark): {label}", value, name)
    if not r["cpp"]:
        row("C++ (Google Benchmark)", "not measured (no --cpp-json; scripts/bench.sh runs it)")
    for mode, x in r.get("limit", {}).items():
        where = "ideal world" if mode == "ideal" else "truth world"
        bounds = [f"{_seconds(x[f'bound_{p}_s'])} at the {what} (measured {_ratio(x[f'measured_over_{p}'])} it)"
                  for p, what in (("avx2_fma", "core's AVX2+FMA peak"), ("build", "build's own peak"))
                  if f"bound_{p}_s" in x]
        libm = "" if x.get("libm_flops") is None else f", {x['libm_flops']:,.0f} of them in libm"
        row(f"the limit, {where} (scripts/flops.sh): {x['flops']:,.0f} FLOPs per vehicle-step{libm}; "
            f"{x['benchmark']} against its compute bound",
            f"{_seconds(x['measured_s'])}; bound " + ", ".join(bounds))

    s2 = r["simulation2"]
    tag = f"Simulation 2 tuned ({s2['vehicles']} vehicles, {s2['duration_s']:g} s)"
    row(f"{tag}: quadform.run_formation (median of {s2['repeats']})", _seconds(s2["run_formation_s"]),
        "Simulation 2 (tuned) from Python")
    row(f"{tag}, truth world on (bench.engine.TRUTH_WORLD): quadform.run_formation (median of {s2['repeats']}"
        f"{'; DIVERGED' if s2['truth_world_diverged'] else ''})", _seconds(s2["run_formation_truth_world_s"]),
        "Simulation 2 (tuned) from Python, truth world on")
    if "run_formation_truth_world_2_threads_s" in s2:
        row(f"{tag}, truth world on: the same with threads=2 (its 3 vehicles shared between 2 threads)",
            _seconds(s2["run_formation_truth_world_2_threads_s"]))
    row(f"{tag}: compiled loop _core.simulate_formation, no metrics", _seconds(s2["raw_compiled_s"]))
    row(f"{tag}: NumPy reference (median of {s2['reference_repeats']})", _seconds(s2["reference_s"]))
    row(f"{tag}: reference / run_formation", _ratio(s2["reference_vs_run_formation"]),
        "Simulation 2: NumPy reference / run_formation")
    row(f"{tag}: reference / compiled loop", _ratio(s2["reference_vs_raw_compiled"]))

    st = r["per_vehicle_step"]
    row("per-vehicle control period (controller + plant, 10 ms): quadform, Simulation 1 compiled loop / "
        f"{st['sim1_steps']} steps", _seconds(st["quadform_sim1_loop_per_step_s"]))
    rp = st["rotorpy"]
    if rp.get("available"):
        row(f"per-vehicle control period: RotorPy {rp['version']} SE3Control + Multirotor.step, 10 ms "
            f"(mean of {rp['periods']}; {rp['note']})", _seconds(rp["per_step_s"]))
        row("per-vehicle control period: RotorPy / quadform (compiled loop)", _ratio(st["rotorpy_vs_sim1_loop"]),
            "per-vehicle step: RotorPy / quadform")
        if st["rotorpy_vs_google_benchmark"] is not None:
            row("per-vehicle control period: RotorPy / quadform (Google Benchmark)",
                _ratio(st["rotorpy_vs_google_benchmark"]))
        if st["rotorpy_vs_truth_world"] is not None:
            row("per-vehicle control period, motors and drag on in both: RotorPy / quadform's truth world "
                "(Google Benchmark)", _ratio(st["rotorpy_vs_truth_world"]),
                "per-vehicle step, motors and drag on in both: RotorPy / quadform truth world")
    else:
        row("per-vehicle control period: RotorPy", rp["note"], "per-vehicle step: RotorPy / quadform")

    b = r["batch"]
    bname = f"run_batch {b['runs']} runs: 2 threads / 1 thread"
    if b.get("available"):
        row(f"run_batch, {b['runs']} Simulation-1 runs, 1 thread", f"{b['runs_per_s_1']:,.0f} runs/s "
            f"({_seconds(b['threads_1_s'])})")
        row(f"run_batch, {b['runs']} Simulation-1 runs, 2 threads", f"{b['runs_per_s_2']:,.0f} runs/s "
            f"({_seconds(b['threads_2_s'])})")
        row("run_batch speed-up, 2 threads vs 1", _batch_ratio(b), bname)
        if "serial_compiled_runs_s" in b:
            parts = ("serial_build_scenarios_s", "serial_validate_s", "serial_compiled_runs_s",
                     "serial_metrics_results_s")
            row(f"the same {b['runs']} runs, 1 thread: scenarios built in Python / validated / compiled runs "
                "(no arrays) / results", " / ".join(_seconds(b[k]) for k in parts))
    else:
        row(f"run_batch, {b['runs']} Simulation-1 runs, 1 and 2 threads", b["note"], bname)
    ba = r["batch_arrays"]
    ba_name = f"run_batch {ba['runs']} runs with their arrays: 2 threads / 1 thread"
    if ba.get("available"):
        row(f"run_batch, {ba['runs']} Simulation-1 runs with their arrays (keep_arrays=True), 1 / 2 threads",
            f"{_seconds(ba['threads_1_s'])} / {_seconds(ba['threads_2_s'])} ({_batch_ratio(ba)})", ba_name)
    else:
        row(f"run_batch, {ba['runs']} Simulation-1 runs with their arrays", ba["note"], ba_name)
    bf = r["batch_formation"]
    bf_name = f"run_batch, {bf['runs']} tuned Simulation-2 runs (keep_arrays=False), 1 / 2 threads"
    if bf.get("available"):
        row(bf_name, f"{_seconds(bf['threads_1_s'])} / {_seconds(bf['threads_2_s'])} ({_batch_ratio(bf)})")
    else:
        row(bf_name, bf["note"])
    b10 = r["batch_10000"]
    b10_name = "10,000 Simulation-1 runs through run_batch"
    if b10.get("available"):
        row(f"{b10_name} (all cores, keep_arrays=False)",
            f"{_seconds(b10['seconds'])} ({b10['runs_per_s']:,.0f} runs/s)", b10_name)
    else:
        row(b10_name, b10["note"], b10_name)

    f = r["formation_100"]
    ftag = f"leader + {f['followers']} followers, {f['duration_s']:g} s"
    row(f"{ftag}: quadform.run_formation (median of {f['repeats']}; diverged: {'yes' if f['diverged'] else 'no'}, "
        f"min separation {f['min_separation_m']:.3g} m)", _seconds(f["run_formation_s"]),
        "100-follower 50 s formation from Python")
    row(f"{ftag}: compiled loop _core.simulate_formation, no metrics",
        f"{_seconds(f['raw_compiled_s'])} ({_seconds(f['raw_per_vehicle_step_s'])} per vehicle-step)")

    for x in r["swarm"]["rows"]:
        if not x.get("available"):
            row("swarm (tuned grid formation)", x["note"])
            continue
        lanes = f", sim.lanes = {x['lanes']}" if x.get("lanes", 1) > 1 else ""
        row(f"swarm{', truth world on' if x['truth'] else ''}{lanes}: {x['vehicles']:,} vehicles, "
            f"{x['duration_s']:g} s, "
            f"{x['threads']} thread{'s' if x['threads'] > 1 else ''} (run_formation, record_every 10, no arrays; "
            f"best of {x['repeats']})",
            f"{_seconds(x['wall_s'])} ({_seconds(x['per_vehicle_step_s'])} per vehicle-step, peak "
            f"{x['peak_mb']:,.0f} MB{', DIVERGED' if x['diverged'] else ''})")
    for t in r["targets"]:
        if t["name"].startswith(("swarm:", "lanes:")):
            value = ("not measured (no --cpp-json)" if t["value"] is None
                     else number(t["value"], 3, t["unit"], grouped=True))
            row(t["name"], value, t["name"])
    return f"{machine}\n\n" + markdown_table(["measurement", "value", "target", "met"], table).rstrip("\n")
