"""``quadform sweep``: grids on the batch engine, the table and plot, tau_scale, the delay-margin summary, the
dask path (same table as the local one) and one clear line for bad input."""

import csv
import json
import subprocess
import sys

import pytest
from quadform import api, cli, run_formation, sweep
from quadform.metrics import worst_case

SHORT = {"sim.duration": 5.0}
FORMATION_COLUMNS = ["diverged", "diverged_at", "t_within_coarse", "t_within_fine", "rms_last5", "overshoot",
                     "min_separation", "collisions", "ground_violation_at"]


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.reader(f))


@pytest.fixture(scope="module")
def formation_grid():
    axes = [("formation.k", [0.5, 0.7]), ("tau_scale", [1, 2])]
    return axes, sweep.run_sweep("formation", "tuned", axes, SHORT, threads=2, chunk=3)


def test_formation_grid_rows_csv_and_png(formation_grid, tmp_path):
    axes, rows = formation_grid
    assert [(r["formation.k"], r["tau_scale"]) for r in rows] == [(0.5, 1), (0.5, 2), (0.7, 1), (0.7, 2)]
    assert sweep.columns(rows) == ["formation.k", "tau_scale", *FORMATION_COLUMNS]
    csv_path, = sweep.write_table(rows, tmp_path / "grid.csv")
    table = read_csv(csv_path)
    assert table[0] == ["formation.k", "tau_scale", *FORMATION_COLUMNS]
    assert len(table) == 5 and table[1][:3] == ["0.5", "1", "false"]
    assert float(table[1][sweep.columns(rows).index("rms_last5")]) == rows[0]["rms_last5"]  # full precision
    png = sweep.plot(rows, sweep._as_axes(axes), "overshoot", tmp_path / "grid.png")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000
    with pytest.raises(ValueError, match="--metric 'nope'"):
        sweep.plot(rows, sweep._as_axes(axes), "nope", tmp_path / "x.png")


def test_rows_are_the_worst_case_of_the_single_runs(formation_grid):
    _, rows = formation_grid
    r = run_formation("tuned", overrides={**SHORT, "formation.k": [0.7] * 4}, tau_scale=2)
    w = worst_case(r.metrics)
    row = rows[3]
    assert row["diverged"] == r.diverged and row["min_separation"] == r.metrics["min_separation"]
    assert all(row[k] == w[k] for k in ("t_within_coarse", "t_within_fine", "rms_last5", "overshoot"))


def test_tracking_grid(tmp_path):
    axes = [("control.eso", [True, False]), ("sim.duration", [20.0, 30.0])]
    rows = sweep.run_sweep("tracking", "tuned", axes, threads=2)
    assert sweep.columns(rows) == ["control.eso", "sim.duration", "diverged", "diverged_at", "x_p2p_ss", "y_p2p_ss",
                                   "z_p2p_ss", "x_settling_time_2pct", "max_tilt_deg", "ground_violation_at"]
    assert len(rows) == 4 and not any(r["diverged"] for r in rows)
    assert rows[0]["x_p2p_ss"] < rows[2]["x_p2p_ss"]  # the ESO cuts the gust error
    sweep.write_table(rows, tmp_path / "t.csv")
    assert read_csv(tmp_path / "t.csv")[1][:2] == ["true", "20.0"]
    assert sweep.plot(rows, sweep._as_axes(axes), "x_p2p_ss", tmp_path / "t.png").stat().st_size > 10_000


def test_tau_scale_expands_into_the_vehicle_delays():
    delays = [v.delay for v in api.scenario("formation", "tuned")[0].vehicles]
    assert delays == [0.0, 0.15, 0.10]
    grid = sweep.build_grid("formation", "tuned", [("tau_scale", [0.5, 3]), ("seed", [7])], SHORT)
    assert grid.overrides[1] == {**SHORT, "vehicles.0.delay": 0.0, "vehicles.1.delay": 0.15 * 3,
                                 "vehicles.2.delay": 0.10 * 3, "sim.seed": 7}
    sc, _ = api.scenario("formation", "tuned", grid.overrides[1])
    ref, _ = api.formation_scenario("tuned", overrides=SHORT, tau_scale=3)  # the api's own tau_scale
    assert [v.delay for v in sc.vehicles] == [v.delay for v in ref.vehicles] and sc.sim.seed == 7
    # the delays scaled are those of the preset with the fixed overrides
    grid = sweep.build_grid("formation", "tuned", [("tau_scale", [2])], {"vehicles.1.delay": 0.2})
    assert grid.overrides[0]["vehicles.1.delay"] == 0.4


def test_a_number_on_an_array_axis_sets_every_entry():
    grid = sweep.build_grid("formation", "tuned", ["formation.k=0.6,[0.5,0.5,0.5,0.6]"])
    assert grid.overrides == [{"formation.k": [0.6] * 4}, {"formation.k": [0.5, 0.5, 0.5, 0.6]}]
    assert grid.points[0] == {"formation.k": 0.6}


def test_delay_margin_summary_on_hand_made_rows():
    def row(tau, pred, diverged=False, coarse=5.0):
        return {"tau_scale": tau, "formation.predictor": pred, "diverged": diverged, "t_within_coarse": coarse}

    rows = [row(0.5, True), row(1, True), row(2, True, coarse=None), row(3, True),  # fails at 2, recovers at 3
            row(0.5, False), row(1, False), row(2, False), row(3, False, diverged=True, coarse=4.0),
            ]
    s = sweep.delay_margin(rows[::-1])  # order does not matter
    assert s["true"]["delay_margin"] == 3 and s["true"]["stable_up_to"] == 1 and s["true"]["first_failure"] == 2
    assert s["false"]["delay_margin"] == 2 and s["false"]["stable_up_to"] == 2 and s["false"]["first_failure"] == 3
    assert [r["settles"] for r in s["false"]["runs"]] == [True, True, True, False]
    none = sweep.delay_margin([row(1, True, coarse=None), row(2, True, diverged=True)])
    assert none["true"] == {"delay_margin": None, "stable_up_to": None, "first_failure": 1,
                            "runs": [{"tau_scale": 1, "settles": False}, {"tau_scale": 2, "settles": False}]}
    assert sweep.delay_margin([row(1, False)])["false"]["first_failure"] is None
    text = sweep.delay_margin_text({"predictor": s}, [0.0, 0.15, 0.1])
    assert "predictor on : tau_scale 3 (longest delay 0.45 s)" in text and "only up to tau_scale 1" in text


def test_dask_gives_the_same_table_as_the_local_run(tmp_path):
    distributed = pytest.importorskip("distributed")
    axes = [("tau_scale", [1, 2.5]), ("formation.predictor", [True, False]), ("seed", [0])]
    base = {"sim.duration": 20.0}
    local = sweep.run_sweep("formation", "tuned", axes, base, threads=2, chunk=64)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster:
        remote = sweep.run_sweep("formation", "tuned", axes, base, threads=1, chunk=1, dask=cluster.scheduler_address)
        with distributed.Client(cluster) as client:
            remote3 = sweep.run_sweep("formation", "tuned", axes, base, threads=1, chunk=3, dask=client)
    assert remote == local and remote3 == local
    sweep.write_table(local, tmp_path / "a.csv")
    sweep.write_table(remote, tmp_path / "b.csv")
    assert (tmp_path / "a.csv").read_bytes() == (tmp_path / "b.csv").read_bytes()
    # the function the workers import returns plain rows
    rows = sweep.run_chunk("formation", "tuned", [{**base, "formation.predictor": False}], 1)
    assert isinstance(rows, list) and isinstance(rows[0], dict) and rows[0] == {
        k: v for k, v in local[1].items() if k not in ("tau_scale", "formation.predictor", "seed")}


@pytest.mark.parametrize(
    "axes, message",
    [
        (["nonsense"], "--axis 'nonsense': expected path=value"),
        (["formation.k="], "--axis 'formation.k=': expected path=value"),
        (["formation.k=0.5,oops"], "--axis 'formation.k=0.5,oops'"),
        (["formation.wings=1,2"], "axis formation.wings=1: formation_tuned.toml overrides: formation.wings: unknown key"),
        (["vehicles.7.delay=0.1"], "axis vehicles.7.delay=0.1: formation_tuned.toml overrides: vehicles.7: no such entry"),
        (["sim.duration=10,-1"], "axis sim.duration=-1"),
        (["tau_scale=1,-2"], "axis 'tau_scale': value -2 is out of range"),
        (["tau_scale=1", "vehicles.1.delay=0.2"], "cannot be combined with 'vehicles.1.delay'"),
        (["seed=1", "seed=2"], "axis 'seed' is given twice"),
        ([], "at least one axis"),
    ],
)
def test_bad_axes_are_value_errors_naming_them(axes, message):
    with pytest.raises(ValueError) as exc:
        sweep.build_grid("formation", "tuned", axes)
    assert message in str(exc.value)


def test_other_bad_input():
    with pytest.raises(ValueError, match="tau_scale' applies to formation runs only"):
        sweep.build_grid("tracking", "tuned", ["tau_scale=1,2"])
    with pytest.raises(ValueError, match="kind = 'hover'"):
        sweep.build_grid("hover", "tuned", ["seed=1"])
    grid = sweep.build_grid("tracking", "tuned", ["seed=1"])
    with pytest.raises(ValueError, match="chunk = 0"):
        sweep.run_grid(grid, chunk=0)
    with pytest.raises(ValueError, match="threads = 0"):
        sweep.run_grid(grid, threads=0)


def test_cli_grid_writes_table_and_plot(tmp_path, capsys):
    code = cli.main(["sweep", "grid", "--kind", "formation", "--preset", "tuned", "--set", "sim.duration=5",
                     "--axis", "formation.k=0.5,0.7", "--axis", "tau_scale=1,2", "--out", str(tmp_path),
                     "--metric", "overshoot", "--quiet"])
    assert code == 0
    table = read_csv(tmp_path / "sweep.csv")
    assert table[0][:2] == ["formation.k", "tau_scale"] and len(table) == 5
    assert (tmp_path / "sweep.png").stat().st_size > 10_000
    assert "| formation.k | tau_scale |" in capsys.readouterr().out


def test_cli_delay_margin_writes_the_summary(tmp_path, capsys):
    # shortened to 16 s so the test stays quick: the switch at 15 s never settles, so no margin anywhere
    code = cli.main(["sweep", "delay-margin", "--set", "sim.duration=16", "--out", str(tmp_path), "--quiet",
                     "--chunk", "5"])
    assert code == 0
    summary = json.loads((tmp_path / "delay_margin_summary.json").read_text())
    assert summary["tau_scales"] == [0.5, 1, 1.5, 2, 2.5, 3, 3.33, 4] and summary["runs"] == 24
    assert set(summary["predictor"]) == {"smith", "paper", "none"}
    assert summary["predictor"]["paper"]["delay_margin"] is None
    assert len(read_csv(tmp_path / "delay_margin.csv")) == 25
    assert "predictor none: none" in capsys.readouterr().out


def test_cli_bad_axis_is_one_line_and_exit_2():
    p = subprocess.run([sys.executable, "-m", "quadform.cli", "sweep", "grid", "--axis", "nonsense"],
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 2
    assert "--axis 'nonsense'" in p.stderr
    assert "Traceback" not in p.stderr and len(p.stderr.strip().splitlines()) == 1


def test_cli_forwards_bench_arguments(monkeypatch):
    import quadform.bench

    seen = []
    monkeypatch.setattr(quadform.bench, "main", lambda argv: seen.append(argv) or 0)
    assert cli.main(["bench", "--quick", "--json", "x.json"]) == 0
    assert seen == [["--quick", "--json", "x.json"]]


def test_dask_missing_is_a_one_line_value_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)  # import fails as if not installed
    grid = sweep.build_grid("tracking", "tuned", ["seed=1"])
    with pytest.raises(ValueError, match="--dask needs dask.distributed") as exc:
        sweep.run_grid(grid, dask="tcp://127.0.0.1:1")
    assert "\n" not in str(exc.value)


def test_progress_bar_only_on_a_terminal():
    import io

    class Tty(io.StringIO):
        def isatty(self):
            return True

    tty, pipe = Tty(), io.StringIO()
    for stream, quiet in ((tty, False), (pipe, False), (Tty(), True)):
        bar = sweep.Progress(10, quiet=quiet, stream=stream)
        bar(5, 10)
        bar(10, 10)
        bar.close()
    assert "5/10 runs" in tty.getvalue() and tty.getvalue().endswith("\n") and pipe.getvalue() == ""


def test_parquet_name_writes_the_csv_always(formation_grid, tmp_path):
    _, rows = formation_grid
    written = sweep.write_table(rows, tmp_path / "grid.parquet")
    assert written[0] == tmp_path / "grid.csv" and len(read_csv(written[0])) == 5
    try:
        import pyarrow.parquet as pq
    except ImportError:
        assert written == [tmp_path / "grid.csv"]
    else:
        assert pq.read_table(written[1]).to_pylist() == rows
