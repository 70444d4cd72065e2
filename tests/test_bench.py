"""Smoke test of the benchmark script (the quadform.bench package): it runs in its quick mode and writes its JSON.

No time is checked against any threshold (benchmarks go in the table, not in tests); this only pins that the
script runs, with or without RotorPy and run_batch, and reports positive numbers under the expected keys.
"""

import json
import math
import sys

import pytest
import quadform
import quadform.bench
from quadform.bench.cpp import _cpp_rows, _limit


def _positive(x):
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) and x > 0


def test_quick_run_writes_the_expected_json(tmp_path, capsys):
    out = tmp_path / "b.json"
    assert quadform.bench.main(["--quick", "--json", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "| measurement | value | target | met |" in printed

    r = json.loads(out.read_text())
    assert r["quick"] is True
    m = r["machine"]
    assert m["cpu"] and _positive(m["cores"]) and m["numpy"]

    s2 = r["simulation2"]
    for key in ("run_formation_s", "run_formation_truth_world_s", "run_formation_truth_world_2_threads_s",
                "raw_compiled_s", "reference_s",
                "reference_vs_run_formation", "reference_vs_raw_compiled"):
        assert _positive(s2[key]), key
    assert s2["diverged"] is False and s2["truth_world_diverged"] is False

    st = r["per_vehicle_step"]
    assert _positive(st["quadform_sim1_loop_per_step_s"]) and _positive(st["sim1_compiled_s"])
    rp = st["rotorpy"]
    assert isinstance(rp["available"], bool)
    if rp["available"]:
        assert _positive(rp["per_step_s"]) and _positive(st["rotorpy_vs_sim1_loop"])
    else:
        assert "rotorpy" in rp["note"]

    for section in ("batch", "batch_arrays", "batch_formation", "batch_10000"):
        b = r[section]
        assert isinstance(b["available"], bool) and _positive(b["runs"])
        if not b["available"]:
            assert b["note"]
    assert r["batch_10000"]["available"] is False  # skipped in the quick mode
    for section in ("batch", "batch_arrays", "batch_formation"):
        if r[section]["available"]:
            for key in ("threads_1_s", "threads_2_s", "runs_per_s_1", "runs_per_s_2", "speedup_2_vs_1"):
                assert _positive(r[section][key]), (section, key)

    f = r["formation_100"]
    for key in ("run_formation_s", "raw_compiled_s", "raw_per_vehicle_step_s", "min_separation_m"):
        assert _positive(f[key]), key
    assert f["diverged"] is False

    swarm = r["swarm"]["rows"]
    assert [(x["truth"], x["lanes"], x["vehicles"], x["threads"]) for x in swarm] == [
        (truth, lanes, n, t) for truth, lanes in ((False, 1), (False, 4), (True, 1)) for n in (10, 100) for t in (1, 2)]
    for x in swarm:
        assert x["available"] is True and x["diverged"] is False and x["pairs"] == x["vehicles"] - 1, x
        for key in ("wall_s", "per_vehicle_step_s", "peak_mb"):
            assert _positive(x[key]), (x, key)

    assert all(t["met"] is None for t in r["targets"])  # the quick mode judges no target


def test_quick_run_without_rotorpy_and_run_batch(tmp_path, monkeypatch, capsys):
    # Hide RotorPy (also its cached submodules) and run_batch: the rows say so, the command still succeeds.
    for name in [n for n in sys.modules if n == "rotorpy" or n.startswith("rotorpy.")] or ["rotorpy"]:
        monkeypatch.setitem(sys.modules, name, None)
    monkeypatch.delattr(quadform, "run_batch", raising=False)
    out = tmp_path / "b.json"
    assert quadform.bench.main(["--quick", "--json", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "run_batch not available" in printed and "rotorpy not importable" in printed
    r = json.loads(out.read_text())
    assert r["per_vehicle_step"]["rotorpy"]["available"] is False
    assert r["batch"] == {"available": False, "runs": 10, "note": "run_batch not available"}
    assert _positive(r["simulation2"]["run_formation_s"]) and _positive(r["formation_100"]["run_formation_s"])


def _google_benchmark_json():
    """A Google Benchmark JSON with the rows the limit reads (times in ns, the peaks' FLOP/s counters)."""
    def bench(name, ns, **counters):
        return {"name": name, "run_type": "iteration", "real_time": ns, "time_unit": "ns", **counters}
    return {"benchmarks": [bench("BM_ClosedLoopPerVehicle", 600.0), bench("BM_ClosedLoopPerVehicleTruthWorld", 1400.0),
                           bench("BM_PeakFlopsAvx2Fma", 9000.0, flops=40e9), bench("BM_PeakFlopsBuild", 16000.0,
                                                                                      flops=20e9)]}


def test_the_limit_is_the_counted_work_at_the_measured_peaks():
    rows = _cpp_rows(_google_benchmark_json())
    flops = {"periods": 3000, "ideal": {"flops": 1500.0, "libm_flops": 700.0}, "truth": {"flops": 3000.0}}
    lim = _limit(rows, flops)
    assert lim["ideal"]["bound_avx2_fma_s"] == pytest.approx(1500.0 / 40e9, rel=1e-12)
    assert lim["ideal"]["bound_build_s"] == pytest.approx(1500.0 / 20e9, rel=1e-12)
    assert lim["ideal"]["measured_over_avx2_fma"] == pytest.approx(600e-9 / (1500.0 / 40e9), rel=1e-12)
    assert lim["truth"]["measured_over_build"] == pytest.approx(1400e-9 / (3000.0 / 20e9), rel=1e-12)
    assert lim["truth"]["benchmark"] == "BM_ClosedLoopPerVehicleTruthWorld"
    # Without the peaks there is no bound; without a count or a time, no row.
    no_peaks = _limit({k: v for k, v in rows.items() if not k.startswith("BM_Peak")}, flops)
    assert "bound_avx2_fma_s" not in no_peaks["ideal"] and no_peaks["ideal"]["measured_s"] == pytest.approx(600e-9)
    assert _limit(rows, {"ideal": {"flops": 0}}) == {} and _limit({}, flops) == {}


def test_quick_run_shows_the_limit_and_reports_an_unreadable_count(tmp_path, capsys):
    cpp, flops, out = tmp_path / "cpp.json", tmp_path / "flops.json", tmp_path / "b.json"
    cpp.write_text(json.dumps(_google_benchmark_json()))
    flops.write_text(json.dumps({"ideal": {"flops": 1500.0, "libm_flops": 700.0}}))
    assert quadform.bench.main(["--quick", "--json", str(out), "--cpp-json", str(cpp), "--flops-json",
                                str(flops)]) == 0
    printed = capsys.readouterr().out
    assert "the limit, ideal world (scripts/flops.sh): 1,500 FLOPs per vehicle-step, 700 of them in libm" in printed
    assert "37.5 ns at the core's AVX2+FMA peak (measured 16x it)" in printed
    assert set(json.loads(out.read_text())["limit"]) == {"ideal"}
    flops.write_text("{not json")
    assert quadform.bench.main(["--quick", "--json", str(out), "--flops-json", str(flops)]) == 0
    captured = capsys.readouterr()
    assert f"bench: cannot read {flops}" in captured.err and json.loads(out.read_text())["limit"] == {}
    flops.write_text("[1500]")
    assert quadform.bench.main(["--quick", "--json", str(out), "--cpp-json", str(cpp), "--flops-json",
                                str(flops)]) == 0
    captured = capsys.readouterr()
    assert f"bench: {flops} holds no JSON object" in captured.err and json.loads(out.read_text())["limit"] == {}


def _report_input(cpp: dict, swarm_rows: list) -> dict:
    """A full run's results with nothing measured but the given C++ rows and swarm rows (for report._targets)."""
    return {"quick": False, "cpp": cpp, "per_vehicle_step": {"quadform_google_benchmark_per_step_s": None,
                                                             "rotorpy_vs_sim1_loop": None,
                                                             "rotorpy_vs_truth_world": None},
            "simulation2": {"duration_s": 0.0, "reference_vs_run_formation": None},
            "batch": {"runs": 1}, "batch_arrays": {"runs": 1}, "batch_10000": {}, "formation_100": {"followers": 0},
            "swarm": {"rows": swarm_rows}}


def test_the_lanes_rows_put_the_best_lanes_beside_the_200_ns_target(tmp_path, capsys):
    from quadform.bench.report import TARGETS, _targets

    def bench(name, per):
        return {"name": name, "run_type": "iteration", "real_time": per * 2e6, "time_unit": "ns",
                "per_vehicle_step": per}
    cpp = _cpp_rows({"benchmarks": [bench("BM_SwarmLanes/vehicles:10000/lanes:1", 1.8e-6),
                                    bench("BM_SwarmLanes/vehicles:10000/lanes:2", 0.9e-6),
                                    bench("BM_SwarmLanes/vehicles:10000/lanes:4", 0.8e-6),
                                    bench("BM_SwarmLanes/vehicles:10000/lanes:8", 0.85e-6),
                                    bench("BM_SwarmLanesAvx2/vehicles:10000/lanes:8", 0.15e-6)]})
    r = _report_input(cpp, [])
    rows = {row["name"]: row for row in _targets(r)}
    sse2 = rows["lanes: per vehicle-step at 10,000 vehicles, one core, TrackingLanes<4> (SSE2)"]
    avx2 = rows["lanes: per vehicle-step at 10,000 vehicles, one core, TrackingLanes<8> (AVX2)"]
    assert sse2["value"] == pytest.approx(800.0) and sse2["met"] is False
    assert avx2["value"] == pytest.approx(150.0) and avx2["met"] is True
    assert sse2["target"] == avx2["target"] == TARGETS["swarm_lanes_ns"]
    # and the table shows them (a quick run given these C++ rows)
    cpp_file, out = tmp_path / "cpp.json", tmp_path / "b.json"
    cpp_file.write_text(json.dumps({"benchmarks": [bench("BM_SwarmLanesAvx2/vehicles:10000/lanes:8", 0.15e-6)]}))
    assert quadform.bench.main(["--quick", "--json", str(out), "--cpp-json", str(cpp_file)]) == 0
    assert "| lanes: per vehicle-step at 10,000 vehicles, one core, TrackingLanes<8> (AVX2) | 150 ns | <= 200 ns |" \
        in capsys.readouterr().out


def test_the_headline_is_the_fastest_way_flown_and_says_which():
    """The 10,000-vehicle, 2-thread rows one by one and in lanes: the headline and its memory come from the faster
    run, named; the cost ratio and thread speedup stay on the one-by-one rows; the C++ lanes swarm has its row."""
    from quadform.bench.cpp import _cpp_rows
    from quadform.bench.report import TARGETS, _targets

    def swarm(n, threads, lanes, wall, peak):
        return {"available": True, "truth": False, "lanes": lanes, "vehicles": n, "threads": threads, "wall_s": wall,
                "peak_mb": peak, "per_vehicle_step_s": wall / (1001 * n)}
    rows_in = [swarm(10, 1, 1, 0.012, 30), swarm(10000, 1, 1, 14.0, 600), swarm(10000, 2, 1, 8.8, 620),
               swarm(10000, 2, 4, 4.9, 640), swarm(10000, 1, 4, 9.0, 630)]
    def bench(name, per):
        return {"name": name, "run_type": "iteration", "real_time": 1.0, "time_unit": "ms", "per_vehicle_step": per}
    cpp = _cpp_rows({"benchmarks": [bench("BM_SwarmInLanes/vehicles:10000/threads:1/lanes:4/real_time", 0.9e-6),
                                    bench("BM_SwarmInLanes/vehicles:10000/threads:1/lanes:8/real_time", 1.1e-6),
                                    bench("BM_SwarmInLanes/vehicles:10000/threads:2/lanes:8/real_time", 0.1e-6),
                                    bench("BM_SwarmInLanesAvx2/vehicles:10000/threads:1/lanes:8/real_time", 0.5e-6)]})
    r = _report_input(cpp, rows_in)
    rows = {row["name"]: row for row in _targets(r)}
    head = rows["swarm: 10,000 vehicles, 10 s of flight, 2 threads, wall (sim.lanes = 4)"]
    assert head["value"] == 4.9 and head["met"] is True and head["target"] == TARGETS["swarm_headline_s"]
    assert rows["swarm: 10,000 vehicles, 10 s, peak resident memory (sim.lanes = 4)"]["value"] == 640
    ratio = rows["swarm: per vehicle-step at 10,000 vehicles / at 10 (1 thread)"]["value"]
    assert ratio == pytest.approx((14.0 / 1e4) / (0.012 / 10))  # the one-by-one rows, not the lanes'
    lanes = rows["swarm: per vehicle-step at 10,000 vehicles, one core (C++, blocks of 64, sim.lanes = 4, SSE2)"]
    assert lanes["value"] == pytest.approx(900.0) and lanes["met"] is False  # one core: not the 2-thread row
    avx2 = rows["swarm: per vehicle-step at 10,000 vehicles, one core (C++, blocks of 64, sim.lanes = 8, AVX2)"]
    assert avx2["value"] == pytest.approx(500.0)
    rows_in[3]["wall_s"] = 9.5  # slower in lanes: the one-by-one run is the headline
    names = {row["name"] for row in _targets(r)}
    assert "swarm: 10,000 vehicles, 10 s of flight, 2 threads, wall (one by one)" in names


def test_the_batch_speed_up_is_best_over_best_of_alternating_runs(monkeypatch):
    # Scripted wall times (no timing here): the 1- and 2-thread batches alternate after one warm-up, and the
    # speed-up is the best 1-thread time over the best 2-thread time, the medians' ratio beside it.
    from quadform.bench import engine
    from quadform.bench.report import _batch_ratio

    times = {1: iter([9.0, 1.0, 1.2, 1.4, 1.1, 1.3]), 2: iter([0.7, 0.9, 0.5, 0.8, 0.6])}
    calls = []

    def fake_run_batch(n, threads, kind="tracking", keep_arrays=False):
        calls.append((n, threads))
        return next(times[threads])

    monkeypatch.setattr(engine, "_run_batch", fake_run_batch)
    b = engine.bench_batch(200, False, keep_arrays=True)
    assert calls == [(4, 1)] + [(200, t) for _ in range(5) for t in (1, 2)]
    assert b["repeats"] == 5 and b["threads_1_s"] == 1.0 and b["threads_2_s"] == 0.5
    assert b["speedup_2_vs_1"] == pytest.approx(2.0)
    assert b["speedup_2_vs_1_median"] == pytest.approx(1.2 / 0.7)
    assert b["threads_1_s_all"] == [1.0, 1.2, 1.4, 1.1, 1.3]
    assert _batch_ratio(b) == "2x, best of 5 alternating; medians 1.71x"

