"""Smoke test of the benchmark script (the quadform.bench package): it runs in its quick mode and writes its JSON.

No time is checked against any threshold (benchmarks go in the table, not in tests); this only pins that the
script runs, with or without RotorPy and run_batch, and reports positive numbers under the expected keys.
"""

import json
import math
import sys

import quadform
import quadform.bench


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
    for key in ("run_formation_s", "run_formation_truth_world_s", "raw_compiled_s", "reference_s",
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
    assert [(x["truth"], x["vehicles"], x["threads"]) for x in swarm] == [
        (truth, n, t) for truth in (False, True) for n in (10, 100) for t in (1, 2)]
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
