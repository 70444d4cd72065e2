"""Issue 12, class 4 ("work lost"): a sweep's table is written as its runs finish, a Ctrl-C (in the runs' Python
or inside run_batch, in-process or as a real SIGINT) leaves a valid partial table and one line with exit 130,
``--resume`` completes it to the uninterrupted table byte for byte, refuses a table of another grid in one
line and runs nothing when the table is complete; a dask worker lost mid-sweep still gives every row."""

import csv
import os
import re
import signal
import subprocess
import sys
import time

import pytest
from quadform import ScenarioError, api, cli, robustness, sweep

#: 8 short formation runs in 4 chunks of 2
BASE = {"sim.duration": 2.0}
AXES = [("formation.k", [0.5, 0.6, 0.7, 0.8]), ("tau_scale", [1, 2])]
ARGS = ["sweep", "grid", "--kind", "formation", "--set", "sim.duration=2", "--axis", "formation.k=0.5,0.6,0.7,0.8",
        "--axis", "tau_scale=1,2", "--chunk", "2", "--threads", "1", "--quiet"]
INTERRUPTED = re.compile(r"quadform sweep: interrupted after (\d+) of (\d+) runs; table: (.+) \(resume with --resume\)")


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.reader(f))


def lines(data: bytes) -> list[bytes]:
    return data.splitlines(keepends=True)


@pytest.fixture(scope="module")
def full(tmp_path_factory):
    """The uninterrupted sweep's table (bytes) and rows."""
    out = tmp_path_factory.mktemp("full")
    assert cli.main([*ARGS, "--out", str(out)]) == 0
    rows = sweep.run_sweep("formation", "tuned", AXES, BASE, threads=1)
    return (out / "sweep.csv").read_bytes(), rows


def interrupt_after(monkeypatch, calls: int):
    """run_chunk raises KeyboardInterrupt on its call number `calls` + 1 (after `calls` chunks have run)."""
    real, seen = sweep.run_chunk, []

    def fake(*args, **kwargs):
        seen.append(len(args[2]))
        if len(seen) > calls:
            raise KeyboardInterrupt
        return real(*args, **kwargs)

    monkeypatch.setattr(sweep.runner, "run_chunk", fake)
    return seen


def counting(monkeypatch):
    """run_chunk counting the runs it is given."""
    real, runs = sweep.run_chunk, []

    def count(*args, **kwargs):
        runs.append(len(args[2]))
        return real(*args, **kwargs)

    monkeypatch.setattr(sweep.runner, "run_chunk", count)
    return runs


def one_interrupted_line(err: str, done: int, total: int, path) -> None:
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    m = INTERRUPTED.fullmatch(err.strip())
    assert m, err
    assert (int(m[1]), int(m[2]), m[3]) == (done, total, str(path))


def test_the_table_grows_chunk_by_chunk_and_ends_as_the_table_written_at_the_end(full, tmp_path):
    table, rows = full
    grid = sweep.build_grid("formation", "tuned", AXES, BASE)
    seen = []
    got = sweep.run_grid(grid, threads=1, chunk=3, table=tmp_path / "t.csv",
                         on_rows=lambda new: seen.append((len(new), (tmp_path / "t.csv").read_bytes())))
    assert got == rows and sweep.columns(rows) == sweep.table_columns(grid)
    # header, then 3 + 3 + 2 rows, each chunk flushed before the next one runs
    assert [n for n, _ in seen] == [3, 3, 2]
    assert [data for _, data in seen] == [b"".join(lines(table)[:1 + k]) for k in (3, 6, 8)]
    assert (tmp_path / "t.csv").read_bytes() == table
    sweep.write_csv(rows, tmp_path / "at_the_end.csv")
    assert (tmp_path / "at_the_end.csv").read_bytes() == table
    tracking = sweep.build_grid("tracking", "tuned", ["seed=0,1"], {"sim.duration": 1.0})
    assert sweep.columns(sweep.run_grid(tracking, threads=1)) == sweep.table_columns(tracking)


def test_ctrl_c_after_two_chunks_leaves_them_and_resume_completes_the_table(full, tmp_path, monkeypatch, capsys):
    table, _ = full
    seen = interrupt_after(monkeypatch, 2)
    assert cli.main([*ARGS, "--out", str(tmp_path)]) == 130
    assert seen == [2, 2, 2]
    path = tmp_path / "sweep.csv"
    one_interrupted_line(capsys.readouterr().err, 4, 8, path)
    assert path.read_bytes() == b"".join(lines(table)[:5])  # header and the first 4 rows, whole lines
    assert not (tmp_path / "sweep.png").exists()
    monkeypatch.undo()
    runs = counting(monkeypatch)
    assert cli.main([*ARGS, "--out", str(tmp_path), "--resume"]) == 0
    assert runs == [2, 2]  # only the runs not in the table
    assert path.read_bytes() == table
    out = capsys.readouterr().out
    assert "8 runs in" in out and out.count("| 0.5 | 1 |") == 1


def test_ctrl_c_inside_run_batch_is_handled_the_same(full, tmp_path, monkeypatch, capsys):
    table, _ = full
    real, calls = api.run_batch, []

    def run_batch(*args, **kwargs):  # as the compiled batch will: KeyboardInterrupt from inside the call
        calls.append(1)
        if len(calls) == 2:
            raise KeyboardInterrupt
        return real(*args, **kwargs)

    monkeypatch.setattr(api, "run_batch", run_batch)
    assert cli.main([*ARGS, "--out", str(tmp_path)]) == 130
    one_interrupted_line(capsys.readouterr().err, 2, 8, tmp_path / "sweep.csv")
    assert (tmp_path / "sweep.csv").read_bytes() == b"".join(lines(table)[:3])


def test_the_library_raises_sweep_interrupted_with_the_count(full, tmp_path, monkeypatch):
    table, rows = full
    interrupt_after(monkeypatch, 1)
    with pytest.raises(KeyboardInterrupt) as exc:
        sweep.run_sweep("formation", "tuned", AXES, BASE, threads=1, chunk=2, table=tmp_path / "t.csv")
    assert isinstance(exc.value, sweep.SweepInterrupted)
    assert (exc.value.done, exc.value.total, exc.value.path) == (2, 8, tmp_path / "t.csv")
    monkeypatch.undo()
    assert sweep.run_sweep("formation", "tuned", AXES, BASE, threads=1, chunk=5, table=tmp_path / "t.csv",
                           resume=True) == rows
    assert (tmp_path / "t.csv").read_bytes() == table


def test_resume_drops_an_incomplete_last_line(full, tmp_path, capsys):
    table, _ = full
    path = tmp_path / "sweep.csv"
    path.write_bytes(b"".join(lines(table)[:4]) + lines(table)[4][:17])  # killed while writing row 4
    assert cli.main([*ARGS, "--out", str(tmp_path), "--resume"]) == 0
    assert path.read_bytes() == table


def test_resume_of_a_complete_table_runs_nothing(full, tmp_path, monkeypatch, capsys):
    table, _ = full
    path = tmp_path / "sweep.csv"
    path.write_bytes(table)
    monkeypatch.setattr(sweep.runner, "run_chunk", lambda *a, **k: pytest.fail("a run started on a complete table"))
    assert cli.main([*ARGS, "--out", str(tmp_path), "--resume"]) == 0
    assert path.read_bytes() == table
    assert "8 runs in" in capsys.readouterr().out and (tmp_path / "sweep.png").stat().st_size > 10_000


def test_without_resume_an_existing_table_is_run_again_and_overwritten(full, tmp_path, monkeypatch):
    table, _ = full
    path = tmp_path / "sweep.csv"
    path.write_bytes(b"".join(lines(table)[:5]))
    runs = counting(monkeypatch)
    assert cli.main([*ARGS, "--out", str(tmp_path)]) == 0
    assert sum(runs) == 8 and path.read_bytes() == table


@pytest.mark.parametrize(
    "axes, message",
    [
        (["formation.k=0.5,0.65,0.7,0.8", "tau_scale=1,2"],
         "row 3 has formation.k = 0.6 where this sweep's run 3 has formation.k = 0.65; the table is from another grid"),
        (["formation.k=0.5,0.6,0.7,0.8", "seed=1,2"], "column 2 is 'tau_scale' where this sweep's is 'seed'"),
        (["formation.k=0.5", "tau_scale=1"], "4 rows, more than this sweep's 1 runs"),
    ],
)
def test_resume_refuses_a_table_of_another_grid_in_one_line(full, tmp_path, capsys, axes, message):
    table, _ = full
    path = tmp_path / "sweep.csv"
    path.write_bytes(b"".join(lines(table)[:5]))
    argv = ["sweep", "grid", "--kind", "formation", "--set", "sim.duration=2", *[a for x in axes for a in ("--axis", x)],
            "--out", str(tmp_path), "--quiet", "--resume"]
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and f"--resume: {path}: " in err and message in err, err
    assert path.read_bytes() == b"".join(lines(table)[:5])  # left as it was


def test_resume_refusal_from_the_command_line_is_one_line_exit_2(full, tmp_path):
    table, _ = full
    (tmp_path / "sweep.csv").write_bytes(table)
    p = subprocess.run([sys.executable, "-m", "quadform.cli", "sweep", "grid", "--set", "sim.duration=2",
                        "--axis", "formation.k=0.5,0.9", "--axis", "tau_scale=1,2", "--out", str(tmp_path),
                        "--resume"], capture_output=True, text=True, timeout=120)
    assert p.returncode == 2 and "Traceback" not in p.stderr and len(p.stderr.strip().splitlines()) == 1, p.stderr
    assert "row 3 has formation.k = 0.6 where this sweep's run 3 has formation.k = 0.9" in p.stderr


@pytest.mark.parametrize(
    "damage, message",
    [
        (lambda rows: rows[:2] + [rows[2].replace(b",false,", b",maybe,", 1)],
         "row 2: diverged = 'maybe' is not a value this table holds"),
        (lambda rows: rows[:2] + [b"0.5,2,false\n"], "row 2 has 3 cells for 11 columns"),
        (lambda rows: [b"\n"] + rows[1:], "its first line is empty"),
        (lambda rows: [rows[0].replace(b",ground_violation_at", b"")] + rows[1:],
         "its columns end after 'collisions' where this sweep's go on with 'ground_violation_at'"),
    ],
)
def test_a_damaged_table_is_refused_in_one_line_naming_it(full, tmp_path, capsys, damage, message):
    table, _ = full
    path = tmp_path / "sweep.csv"
    path.write_bytes(b"".join(damage(lines(table))))
    assert cli.main([*ARGS, "--out", str(tmp_path), "--resume"]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and f"--resume: {path}: {message}" in err, err


@pytest.fixture
def default_sigint():
    """Python's own SIGINT handler for the test (a runner started in the background has SIGINT ignored)."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


def test_a_sigint_while_rows_are_written_is_raised_after_them(tmp_path, monkeypatch, default_sigint):
    table = sweep.CsvTable(tmp_path / "t.csv", ["a", "b"], ["a"], [["1"], ["2"]])
    real = table._write

    def write(rows):  # Ctrl-C arrives in the middle of the write
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(0.01)
        real(rows)

    monkeypatch.setattr(table, "_write", write)
    with pytest.raises(sweep.SweepInterrupted) as exc:
        with table:
            table.append([["1", "x"]])
            pytest.fail("the held Ctrl-C was not raised")
    assert (exc.value.done, exc.value.total) == (1, 2)
    assert read_csv(tmp_path / "t.csv") == [["a", "b"], ["1", "x"]]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


# -- a real SIGINT to the command line ---------------------------------------------------------------------

SIGINT_AXES = ["formation.k=0.5,0.6,0.7,0.8", "tau_scale=1,1.25,1.5,1.75,2,2.25,2.5,2.75,3,3.5"]  # 40 runs
SIGINT_ARGS = ["sweep", "grid", "--set", "sim.duration=10", *[a for x in SIGINT_AXES for a in ("--axis", x)],
               "--chunk", "1", "--threads", "1", "--quiet"]


def test_sigint_mid_sweep_leaves_a_valid_partial_table_and_resume_completes_it(tmp_path, interruptible_popen):
    out = tmp_path / "cli"
    path = out / "sweep.csv"
    p = interruptible_popen([sys.executable, "-m", "quadform.cli", *SIGINT_ARGS, "--out", str(out)])
    deadline = time.monotonic() + 60
    while not (path.exists() and path.read_bytes().count(b"\n") >= 2):  # the header and a first row
        assert p.poll() is None and time.monotonic() < deadline, p.stderr.read() if p.poll() is not None else "slow"
        time.sleep(0.005)
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=60)
    assert p.returncode == 130, err
    m = INTERRUPTED.fullmatch(err.strip())
    assert m and len(err.strip().splitlines()) == 1 and "Traceback" not in err, err
    done, total = int(m[1]), int(m[2])
    assert total == 40 and 1 <= done < 40
    partial = path.read_bytes()
    assert partial.endswith(b"\n") and len(read_csv(path)) == 1 + done  # whole lines, as many as reported
    # the uninterrupted table, in-process
    ref = tmp_path / "ref"
    assert cli.main([*SIGINT_ARGS, "--out", str(ref)]) == 0
    table = (ref / "sweep.csv").read_bytes()
    assert partial == b"".join(lines(table)[:1 + done])
    assert cli.main([*SIGINT_ARGS, "--out", str(out), "--resume"]) == 0
    assert path.read_bytes() == table


# -- dask --------------------------------------------------------------------------------------------------

def test_a_dask_worker_lost_mid_sweep_still_gives_every_row(tmp_path):
    distributed = pytest.importorskip("distributed")
    axes = [("formation.k", [0.5, 0.6, 0.7, 0.8]), ("tau_scale", [1, 2, 3, 4])]
    base = {"sim.duration": 20.0}  # ~0.1 s a run: the other worker is still busy when the first chunk is in
    grid = sweep.build_grid("formation", "tuned", axes, base)
    local = sweep.run_grid(grid, threads=1, table=tmp_path / "local.csv")
    lost = []
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        pids = client.run(os.getpid)

        def kill_the_busiest(done, total):
            if not lost:
                busy = {w: len(keys) for w, keys in client.processing().items()}
                victim = max(pids, key=lambda w: busy.get(w, 0))
                lost.append((done, total, busy.get(victim, 0)))
                os.kill(pids[victim], signal.SIGKILL)

        rows = sweep.run_grid(grid, threads=1, chunk=1, dask=client, progress=kill_the_busiest,
                              table=tmp_path / "dask.csv")
    done, total, in_flight = lost[0]
    assert done < total and in_flight >= 1  # killed mid-sweep with a chunk on it
    assert rows == local
    assert (tmp_path / "dask.csv").read_bytes() == (tmp_path / "local.csv").read_bytes()


# -- quadform study robustness --out: the CSV of every run, the same way ------------------------------------

STUDY = ["study", "robustness", "--sim", "tracking", "--runs", "2", "--quiet"]  # 7 controllers x 2 draws


def test_the_robustness_study_is_interrupted_and_resumed_the_same_way(tmp_path, monkeypatch, capsys):
    ref = tmp_path / "ref"
    assert cli.main([*STUDY, "--out", str(ref)]) == 0
    table = (ref / robustness.RUNS_CSV).read_bytes()
    assert len(read_csv(ref / robustness.RUNS_CSV)) == 15
    capsys.readouterr()
    out = tmp_path / "out"
    interrupt_after(monkeypatch, 3)  # one run_grid chunk per controller: 3 controllers' 2 draws each
    assert cli.main([*STUDY, "--out", str(out)]) == 130
    err = capsys.readouterr().err.strip()
    path = out / robustness.RUNS_CSV
    assert err == f"quadform study: interrupted after 6 of 14 runs; table: {path} (resume with --resume)"
    assert path.read_bytes() == b"".join(lines(table)[:7])
    monkeypatch.undo()
    runs = counting(monkeypatch)
    assert cli.main([*STUDY, "--out", str(out), "--resume"]) == 0
    assert sum(runs) == 8 and path.read_bytes() == table
    for name in ("robustness_summary.json", "robustness.md"):
        assert (out / name).read_text() == (ref / name).read_text(), name
    # another seed: other draws, refused in one line naming the file and the first column that differs
    assert cli.main([*STUDY, "--out", str(out), "--resume", "--seed", "1"]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and f"--resume: {path}: row 1 has truth.mass_scale = " in err, err
    assert "where this sweep's run 1 has truth.mass_scale = " in err and "more columns differ)" in err
    assert path.read_bytes() == table


def test_the_robustness_study_from_the_library_and_resume_needs_out(tmp_path, capsys):
    whole = robustness.study("tracking", runs=1, seed=2, threads=1)
    path = tmp_path / "runs.csv"
    assert robustness.study("tracking", runs=1, seed=2, threads=1, table=path) == whole
    robustness.write_csv(whole, tmp_path / "at_the_end.csv")
    assert path.read_bytes() == (tmp_path / "at_the_end.csv").read_bytes()
    assert robustness.study("tracking", runs=1, seed=2, threads=1, table=path, resume=True) == whole
    with pytest.raises(ScenarioError, match="the table is from another sweep"):
        robustness.study("both", runs=1, seed=2, threads=1, table=path, resume=True)
    assert cli.main([*STUDY, "--resume"]) == 2
    assert "--resume needs --out" in capsys.readouterr().err
