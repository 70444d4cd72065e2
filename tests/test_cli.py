"""The command line: JSON metrics, output files, and one clear line (no traceback) for bad input."""

import json
import subprocess
import sys

import pytest
from PIL import Image
from quadform import cli


def run(*args):
    return subprocess.run([sys.executable, "-m", "quadform.cli", *args], capture_output=True, text=True, timeout=120)


def test_tracking_json_prints_the_metrics():
    p = run("tracking", "--preset", "tuned", "--json")
    assert p.returncode == 0, p.stderr
    m = json.loads(p.stdout)
    assert m["preset"] == "tuned" and m["eso"] is True and m["axes"]["x"]["p2p_ss"] <= 0.01


def test_tracking_no_eso_and_set(capsys):
    assert cli.main(["tracking", "--no-eso", "--set", "sim.duration=20", "--json"]) == 0
    m = json.loads(capsys.readouterr().out)
    assert m["eso"] is False and m["axes"]["x"]["p2p_ss"] > 0.05


def test_tracking_out_writes_figure_series_and_metrics(tmp_path):
    assert cli.main(["tracking", "--out", str(tmp_path)]) == 0
    names = {p.name for p in tmp_path.iterdir()}
    assert {"fig2_tracking_paper.png", "tracking_paper_eso.npz", "tracking_paper_no_eso.json"} <= names
    assert (tmp_path / "fig2_tracking_paper.png").stat().st_size > 10_000


@pytest.mark.parametrize(
    "args, message",
    [
        (["tracking", "--set", "plant.mass=-1"], "plant.mass = -1 is out of range: allowed (0, inf)"),
        (["tracking", "--set", "plant.wings=2"], "plant.wings: unknown key"),
        (["tracking", "--set", "plant.mass"], "expected path=value"),
        (["tracking", "--preset", "nope"], "not a preset name"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(args, message):
    p = run(*args)
    assert p.returncode == 2
    assert message in p.stderr
    assert "Traceback" not in p.stderr and len(p.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize("command", ["tracking", "sweep", "study", "bench"])
def test_help_without_docstrings(command):
    """Under python -OO (docstrings stripped) every command still prints its help: sweep and bench build theirs
    from the package's docstring, which is then None."""
    p = subprocess.run([sys.executable, "-OO", "-m", "quadform.cli", command, "--help"], capture_output=True,
                       text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    assert p.stdout.startswith("usage: ") and "Traceback" not in p.stderr

def test_paper_main_job_writes_the_summary(tmp_path):
    assert cli.main(["paper", "--out", str(tmp_path)]) == 0
    summary = (tmp_path / "summary.md").read_text()
    assert "| paper | yes |" in summary and "| tuned | no |" in summary
    assert (tmp_path / "fig2_tracking_tuned.png").exists()
    with Image.open(tmp_path / cli.PAPER_ANIMATION) as gif:  # the tuned Simulation 2, one frame per 0.2 s
        assert gif.n_frames == 251 and gif.info["duration"] == 100
    assert f"Animation of the tuned run: {cli.PAPER_ANIMATION} (251 frames" in summary
    assert "## The ground station at its own rate" in summary and "| paper, station 5 ms | yes | 40.82 |" in summary
    assert (tmp_path / "station_rate.json").exists()
