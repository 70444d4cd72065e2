"""The baseline controllers (control.kind = "ladrc" | "pid", docs/algorithm.md section 7), their tuning procedure
and the robustness study (quadform study robustness)."""

from __future__ import annotations

import csv
import json

import pytest
from quadform import baselines, cli, robustness, run_batch, run_formation, run_tracking
from quadform.scenarios import PRESETS_DIR, load_document


@pytest.mark.parametrize("kind", ["ladrc", "pid"])
def test_each_baseline_reaches_the_setpoint_and_reports_the_same_metrics(kind):
    adrc = run_tracking("tuned")
    r = run_tracking("tuned", overrides={"control.kind": kind})
    assert not r.diverged
    last = r.t >= r.t[-1] - 5.0  # the gusts keep the vehicle moving: the mean over the last 5 s is at the setpoint
    assert abs(r.state[last, :3].mean(axis=0) - [3.0, 2.0, 2.0]).max() < 0.01
    assert r.metrics.keys() == adrc.metrics.keys()
    assert r.metrics["axes"].keys() == adrc.metrics["axes"].keys()
    # The bar: 2 % settling within 1.2 x the tuned ADRC's (the tuning procedure enforces it).
    assert r.metrics["axes"]["x"]["settling_time_2pct"] <= 1.2 * adrc.metrics["axes"]["x"]["settling_time_2pct"]
    # A different controller flies differently: the runs are not the ADRC's.
    assert abs(r.state - adrc.state).max() > 1e-3


@pytest.mark.parametrize("kind", ["ladrc", "pid"])
def test_cli_runs_each_kind(kind, capsys):
    assert cli.main(["tracking", "--preset", "tuned", "--set", f'control.kind="{kind}"', "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    text = json.dumps(out)
    assert "p2p_ss" in text and "settling_time_2pct" in text


def test_an_unknown_kind_is_one_named_line(capsys):
    assert cli.main(["tracking", "--set", 'control.kind="lqr"']) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "control.kind" in err and '"ladrc"' in err


def test_the_formation_flies_every_kind():
    for kind in ("ladrc", "pid"):
        r = run_formation("tuned", overrides={"control.kind": kind, "sim.duration": 20.0})
        assert not r.diverged and r.metrics["collisions"] == 0


def test_the_default_kind_is_the_papers_controller_bit_for_bit():
    a = run_tracking("tuned")
    b = run_tracking("tuned", overrides={"control.kind": "adrc",
                                         **{f"control.ladrc.{k}": 3.0 for k in ("omega_c_xy", "omega_c_z")}})
    assert (a.state == b.state).all()


def _preset_section(preset, kind):
    return load_document(PRESETS_DIR / f"{preset}.toml")["control"][kind]  # composed with its bases


@pytest.mark.parametrize("kind", ["ladrc", "pid"])
def test_the_tuned_presets_carry_the_gains_the_tuning_procedure_chooses(kind):
    result = baselines.tune(kind)
    best = result["best"]
    assert best is not None and best["admissible"] and best["formation_ok"]
    assert best["settling"] <= baselines.SETTLING_FACTOR * result["adrc_settling"]
    for preset in ("tracking_tuned", "formation_tuned"):
        assert _preset_section(preset, kind) == pytest.approx(best["section"], rel=1e-12), preset
    # The choice is the best admissible score that also flies the formation; better-scoring points were refused
    # there, and some points are not admissible at all: the procedure can say no.
    admissible = [r for r in result["rows"] if r["admissible"]]
    better = [r for r in admissible if r["score"] < best["score"]]
    assert all(r["formation_ok"] is False for r in better)
    assert len(admissible) < len(result["rows"])


@pytest.mark.parametrize("kind", ["ladrc", "pid"])
def test_the_robust_presets_baselines_are_the_best_of_their_neighbourhood(kind):
    """The robust procedure over the whole grid takes minutes (quadform study baselines --robust); here its
    choice is rerun against every neighbour on the grid, which it must beat (or they fail step 2 or 3)."""
    centre = baselines.point_of(kind, _preset_section("tracking_robust", kind))
    result = baselines.tune(kind, robust=True, grid=baselines.neighbourhood(kind, centre))
    assert result["best"] is not None and result["best"]["point"] == pytest.approx(centre, rel=1e-12)
    assert _preset_section("formation_robust", kind) == _preset_section("tracking_robust", kind)


@pytest.fixture(scope="module")
def small_study():
    return robustness.study("both", runs=3, seed=7, threads=2)


def test_the_study_is_paired_and_deterministic(small_study):
    again = robustness.study("both", runs=3, seed=7, threads=1)
    assert again["summary"] == small_study["summary"]
    assert again["runs"] == small_study["runs"]
    names = [c[0] for c in robustness.CONTROLLERS]
    assert len(small_study["runs"]) == 2 * len(names) * 3
    assert {(r["sim"], r["controller"]) for r in small_study["runs"]} == {(s, n) for s in robustness.SIMS
                                                                           for n in names}
    other = robustness.study("tracking", runs=3, seed=8, threads=2)
    assert other["draws"] != small_study["draws"]


def test_the_draws_cover_the_stated_ranges():
    ds = robustness.draws(200, seed=0)
    mass = [d["truth.mass_scale"] for d in ds]
    inertia = [v for d in ds for v in d["truth.inertia_scale"]]
    lag = [d["truth.motor_time_constant"] for d in ds]
    turb = [d["wind.turbulence"] for d in ds]
    assert 0.7 <= min(mass) < 0.72 and 1.28 < max(mass) <= 1.3
    assert 0.5 <= min(inertia) < 0.52 and 1.48 < max(inertia) <= 1.5
    assert 0.0 <= min(lag) < 0.002 and 0.038 < max(lag) <= 0.04
    assert 0.77 <= min(turb) and max(turb) <= 1.54
    assert len({d["sim.seed"] for d in ds}) == 200
    # every draw is a valid scenario of both simulations
    for kind in ("tracking", "formation"):
        run_batch(kind, "tuned", ds[:5], keep_arrays=False)


def test_the_study_writes_every_file(small_study, tmp_path):
    files = robustness.write(small_study, tmp_path)
    names = {f.name for f in files}
    assert names == {"robustness_runs.csv", "robustness_summary.json", "robustness.md", "robustness_tracking.png",
                     "robustness_formation.png"}
    with open(tmp_path / "robustness_runs.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == len(small_study["runs"])
    assert {r["controller"] for r in rows} == {c[0] for c in robustness.CONTROLLERS}
    summary = json.loads((tmp_path / "robustness_summary.json").read_text())
    for sim in ("tracking", "formation"):
        for name, _, _ in robustness.CONTROLLERS:
            s = summary["summary"][sim][name]
            assert s["runs"] == 3 and "meets_target" in s
    assert (tmp_path / "robustness_tracking.png").read_bytes()[:4] == b"\x89PNG"
    md = (tmp_path / "robustness.md").read_text()
    assert all(name in md for name, _, _ in robustness.CONTROLLERS)


def test_a_percentile_on_a_diverged_run_is_not_a_number():
    assert robustness._percentile([0.01, None, 0.02], 100) == float("inf")
    assert robustness._percentile([0.01, 0.03, 0.02], 50) == 0.02


def test_the_cli_checks_its_arguments_before_any_run(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("")
    assert cli.main(["study", "robustness", "--out", str(blocker / "x"), "--runs", "1"]) == 2
    assert "--out" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exc:
        cli.main(["study", "robustness", "--runs", "0"])
    assert exc.value.code == 2


def test_the_cli_writes_the_study(tmp_path, capsys):
    assert cli.main(["study", "robustness", "--sim", "tracking", "--runs", "2", "--quiet", "--out",
                     str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "Simulation 1" in out and (tmp_path / "robustness_summary.json").is_file()


def test_the_compiled_defaults_are_the_tuned_presets_baselines():
    from quadform import _core

    doc = load_document(PRESETS_DIR / "tracking_tuned.toml")
    for kind, struct in (("ladrc", _core.LadrcParams()), ("pid", _core.PidParams())):
        assert {k: getattr(struct, k) for k in doc["control"][kind]} == doc["control"][kind], kind


def _forty_draws(kind, preset, extra=None):
    """The study's measure of each of its first 40 draws (None: diverged) and the count diverged."""
    runs = run_batch(kind, preset, [{**d, **(extra or {})} for d in robustness.draws(40, seed=0)], keep_arrays=False)
    if kind == "tracking":
        values = [None if r.diverged else max(r.metrics["axes"][a]["p2p_ss"] for a in "xy") for r in runs]
    else:
        from quadform.metrics import worst_case
        values = [None if r.diverged else worst_case(r.metrics)["rms_last5"] for r in runs]
    return values, sum(r.diverged for r in runs)


def test_the_robust_presets_beat_the_tuned_ones_in_simulation_1_and_at_the_formations_median():
    """The robust presets' purpose, on 40 of the study's draws: in Simulation 1 no divergence and a 95th percentile
    far below the tuned preset's; in Simulation 2 a median far below it (the issue's targets are not met; the
    README shows the frontier; the formation's tail is the strict xfail below). Both still fly the ideal world:
    Simulation 1 settles as fast as the tuned preset."""
    robust, robust_div = _forty_draws("tracking", "robust")
    tuned, _ = _forty_draws("tracking", "tuned")
    assert robust_div == 0 and robustness._percentile(robust, 95) < 0.5 * robustness._percentile(tuned, 95)
    ideal_t, ideal_r = run_tracking("tuned"), run_tracking("robust")
    assert ideal_r.metrics["axes"]["x"]["settling_time_2pct"] <= 1.01 * ideal_t.metrics["axes"]["x"]["settling_time_2pct"]
    assert max(ideal_r.metrics["axes"][a]["p2p_ss"] for a in "xy") < 0.02
    robust_f, _ = _forty_draws("formation", "robust", {"disturbance.independent": True})
    tuned_f, _ = _forty_draws("formation", "tuned", {"disturbance.independent": True})
    assert robustness._percentile(robust_f, 50) < 0.1 * robustness._percentile(tuned_f, 50)
    from quadform.metrics import worst_case
    w = worst_case(run_formation("robust").metrics)
    assert w["t_within_coarse"] is not None and w["t_within_coarse"] < 6.0 and w["rms_last5"] < 0.005


@pytest.mark.xfail(strict=True, reason="since issue 13's normals the robust formation is blown away on draw 16 (a "
                   "4.4 m/s mean wind, 1.06 m/s of turbulence, 39 ms of motor lag; at 37 s) and its 95th percentile "
                   "is above the tuned one's (0.90 against 0.70 m): README, 'ADRC against the controllers people fly'")
def test_the_robust_formation_has_no_divergence_and_a_smaller_tail_than_the_tuned():
    """What the robust formation was chosen for, and no longer does on these draws: no divergence, and a 95th
    percentile below the tuned preset's (it did on the Box-Muller normals). Strict: if it holds again, this fails."""
    robust_f, div_f = _forty_draws("formation", "robust", {"disturbance.independent": True})
    tuned_f, _ = _forty_draws("formation", "tuned", {"disturbance.independent": True})
    assert div_f == 0 and robustness._percentile(robust_f, 95) < robustness._percentile(tuned_f, 95)
