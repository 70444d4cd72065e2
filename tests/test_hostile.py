"""Issue 12, hostile input: nothing aborts, records within a memory budget, one named line for what cannot be
flown. Every test here failed (an abort, a traceback, a wrong field blamed) before the fix it pins."""

import os
import subprocess
import sys

import numpy as np
import pytest
import quadform
from quadform import _core


def cli(*args):
    return subprocess.run([sys.executable, "-m", "quadform.cli", *args], capture_output=True, text=True, timeout=120)


def one_line(p, message):
    assert p.returncode == 2, p.stderr
    assert message in p.stderr
    assert "Traceback" not in p.stderr and len(p.stderr.strip().splitlines()) == 1


# -- class 1 and 2: nothing aborts; records within the budget ------------------------------------------------

def test_the_issues_batch_is_refused_up_front_with_the_size_and_the_budget():
    with pytest.raises(quadform.ScenarioError,
                       match=r"run 1: sim\.duration = 1e\+06 s at sim\.control_period = 0\.01 s needs a record of 36800 MB .*"
                             r"above the budget sim\.record_budget_mb = 2048"):
        quadform.run_batch("tracking", "paper", [{"sim.duration": 1}, {"sim.duration": 1e6}], threads=1,
                           keep_arrays=False)


def test_a_formation_record_grows_with_its_vehicles_and_the_count_is_bounded():
    with pytest.raises(quadform.ScenarioError, match=r"sim\.duration = 1e\+06 s at sim\.control_period = [0-9.e+-]+ s needs a record of .*3 vehicles"):
        quadform.run_formation("paper", overrides={"sim.duration": 1e6})
    with pytest.raises(quadform.ScenarioError, match=r"sim\.record_budget_mb = 0 is out of range: allowed \[1, 1e\+09\]"):
        quadform.run_tracking("paper", overrides={"sim.record_budget_mb": 0})


@pytest.mark.parametrize("keep_arrays", [False, True])
def test_a_run_whose_memory_cannot_be_had_is_a_named_error_and_the_interpreter_lives_on(keep_arrays):
    # 1e12 rows of 368 bytes (368 TB) are within a raised budget but beyond any address space: the allocation
    # throws on the worker thread (this aborted the interpreter with "double free" / std::terminate before).
    huge = {"sim.duration": 1e6, "sim.control_period": 1e-6, "sim.record_budget_mb": 1e9}
    with pytest.raises(quadform.RunError, match=r"tracking_paper\.toml: run 2: out of memory") as info:
        quadform.run_batch("tracking", "paper", [{"sim.duration": 1}] * 2 + [huge, {"sim.duration": 1}],
                           threads=2, keep_arrays=keep_arrays)
    assert info.value.run == 2 and "std::bad_alloc" in info.value.reason
    assert isinstance(info.value, RuntimeError)
    again = quadform.run_batch("tracking", "paper", [{"sim.duration": 1}], threads=2, keep_arrays=keep_arrays)
    assert not again[0].diverged


def test_a_failed_run_is_numbered_in_the_whole_batch_not_its_chunk():
    huge = {"sim.duration": 1e6, "sim.control_period": 1e-6, "sim.record_budget_mb": 1e9}
    runs = [{"sim.duration": 0.05}] * 70 + [huge]
    with pytest.raises(quadform.RunError, match=r"run 70: out of memory") as info:
        quadform.run_batch("tracking", "paper", runs, threads=1, keep_arrays=False)
    assert info.value.run == 70


def test_cli_refuses_a_record_beyond_the_budget_in_one_line():
    one_line(cli("tracking", "--set", "sim.duration=1e6"), "above the budget sim.record_budget_mb = 2048")


def test_threads_beyond_the_cap_still_run():
    runs = quadform.run_batch("tracking", "paper", [{"sim.duration": 0.1}] * 3, threads=10000, keep_arrays=False)
    assert len(runs) == 3


# -- class 3: one named line -----------------------------------------------------------------------------

@pytest.mark.parametrize(
    "kind, overrides, message",
    [
        ("tracking", {"sim.seed": 2**63}, r"sim\.seed = 9223372036854775808 cannot be held by this field: seed"),
        ("tracking", {"sim.plant_substeps": 2**31}, r"sim\.plant_substeps = 2147483648 cannot be held"),
        ("tracking", {"plant.mass": 10**400}, r"plant\.mass = 1000.* is beyond the largest double"),
        ("formation", {"events.link_outages": [[3, 20]]}, r"events\.link_outages = \[\[3, 20\]\] cannot be held.*vehicle, start, end"),
        ("formation", {"events.link_outages": [3, 0, 20]}, r"events\.link_outages = \[3, 0, 20\] cannot be held"),
        ("formation", {"leader.trajectory": "waypoints", "leader.waypoints": [[0, 1, 2], [1, 2, 3]]},
         r"leader\.waypoints = .* cannot be held.*\[\[t, x, y, z\]"),
        ("formation", {"schedule.1.lambda_x": [[1, 2], [3, 4]]}, r"schedule\[1\]\.lambda_x = .* cannot be held"),
        ("formation", {"vehicles.1.delay": 3.0}, r"vehicles\[1\]\.delay = 3 is out of range: allowed \[0, 2\.55\]"),
        ("formation", {"link.jitter_max": 2.5}, r"vehicles\[1\]\.delay = 0\.15 is out of range: allowed \[0, 0\.05\]"),
    ],
)
def test_values_the_engine_cannot_hold_are_named(kind, overrides, message):
    run = quadform.run_tracking if kind == "tracking" else quadform.run_formation
    with pytest.raises(quadform.ScenarioError, match=message):
        run("paper", overrides=overrides)


@pytest.mark.parametrize("overrides", [[("plant.mass", 1.2)], "plant.mass=1.2", 3])
def test_overrides_that_are_not_a_dict_are_named(overrides):
    with pytest.raises(quadform.ScenarioError, match="must be a dict of dotted paths"):
        quadform.run_tracking("paper", overrides=overrides)


def test_files_that_are_not_utf8_or_nest_too_deep_are_named(tmp_path):
    binary = tmp_path / "binary.toml"
    binary.write_bytes(b"[sim]\nduration = 1.0 # \xff\xfe\n")
    with pytest.raises(quadform.ScenarioError, match=r"binary\.toml: not UTF-8"):
        quadform.run_tracking(binary)
    deep = tmp_path / "deep.toml"
    deep.write_text("x = " + "[" * 100000 + "]" * 100000 + "\n")
    with pytest.raises(quadform.ScenarioError, match=r"deep\.toml: nested too deep"):
        quadform.run_tracking(deep)
    one_line(cli("tracking", "--preset", str(binary)), "not UTF-8")


def test_cli_output_that_cannot_be_written_is_one_line(tmp_path):
    existing = tmp_path / "a_file"
    existing.write_text("")
    one_line(cli("tracking", "--set", "sim.duration=1", "--out", str(existing)), str(existing))


def test_the_scenario_cache_sees_an_edit_that_keeps_the_modification_time(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text("[sim]\nduration = 1.0\n")
    first = quadform.run_tracking(path)
    stat = os.stat(path)
    path.write_text("[sim]\nduration = 2.0\n")
    os.utime(path, ns=(stat.st_atime_ns, stat.st_mtime_ns))
    assert os.stat(path).st_mtime_ns == stat.st_mtime_ns
    assert first.t[-1] == pytest.approx(1.0)
    assert quadform.run_tracking(path).t[-1] == pytest.approx(2.0)


def test_an_unvalidated_batch_of_invalid_scenarios_is_refused_not_run():
    bad = _core.TrackingScenario()
    bad.sim.plant_substeps = 0
    for keep_arrays in (False, True):
        with pytest.raises(ValueError, match=r"run 0: sim\.plant_substeps = 0 is out of range"):
            _core.simulate_tracking_batch([bad], 1, validate=False, keep_arrays=keep_arrays)
    fbad = _core.FormationScenario()
    fbad.vehicles = fbad.vehicles[:1]
    with pytest.raises(ValueError, match=r"run 0: vehicles has 1 entries"):
        _core.simulate_formation_batch([fbad], 1, validate=False, keep_arrays=False)


@pytest.mark.parametrize("period", [np.inf, np.nan, -1.0, 0.0])
def test_quadrotor_integrate_refuses_a_period_that_is_not_finite_and_positive(period):
    q = _core.Quadrotor(_core.QuadrotorParams())
    with pytest.raises(ValueError, match="period"):
        q.integrate(np.zeros(12), np.full(4, 200.0), 0.0, period)


# -- class 4: a sweep checks its output before the first run ------------------------------------------------

def test_a_sweep_checks_out_before_the_first_run(tmp_path, monkeypatch):
    from quadform import sweep

    def no_run(*args, **kwargs):
        raise AssertionError("a run started before --out was checked")

    monkeypatch.setattr(sweep.command, "run_sweep", no_run)  # where main looks it up
    existing = tmp_path / "a_file"
    existing.write_text("")
    with pytest.raises(quadform.ScenarioError, match=r"--out '.*a_file': cannot be written"):
        sweep.main(["grid", "--kind", "tracking", "--axis", "sim.seed=0,1", "--out", str(existing)])
    one_line(cli("sweep", "grid", "--kind", "tracking", "--axis", "sim.seed=0,1", "--out", str(existing / "x")),
             "cannot be written")
