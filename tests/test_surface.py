"""The package's surface to its users: typing marker, the matplotlib backend left alone, plain CLI help."""

import os
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest
import quadform
from quadform import cli
from quadform._help import plain

ROOT = Path(__file__).resolve().parents[1]


def test_py_typed_marker_ships_with_the_package():
    # PEP 561: the marker sits in the package directory; scikit-build-core's wheel.packages copies every
    # (not git-ignored) file of python/quadform into the wheel, as it does the presets.
    assert (Path(quadform.__file__).parent / "py.typed").is_file()
    with open(ROOT / "pyproject.toml", "rb") as handle:
        settings = tomllib.load(handle)["tool"]["scikit-build"]
    assert settings["wheel"]["packages"] == ["python/quadform"]
    assert not (ROOT / "python" / "quadform" / "py.typed").read_bytes().strip()


_BACKEND_CHECK = r"""
import sys
from pathlib import Path
from types import SimpleNamespace

import matplotlib
import numpy as np

import quadform
import quadform.plotting
from quadform import sweep

out = Path(sys.argv[1])
t = np.linspace(0.0, 1.0, 11)
run = SimpleNamespace(t=t, state=np.zeros((11, 12)), reference=np.ones((11, 12)))
quadform.plotting.figure_tracking(run, run, out / "tracking.png")
rows = [{"a": 1.0, "m": 2.0}, {"a": 2.0, "m": 3.0}]
sweep.plot(rows, [sweep.Axis("a", (1.0, 2.0))], "m", out / "sweep.png")
print(matplotlib.get_backend())
"""


def test_importing_and_plotting_leave_the_users_backend_alone(tmp_path):
    env = {**os.environ, "MPLBACKEND": "svg"}
    p = subprocess.run([sys.executable, "-c", _BACKEND_CHECK, str(tmp_path)], env=env, capture_output=True,
                       text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    assert p.stdout.strip() == "svg"
    for name in ("tracking.png", "sweep.png"):
        assert (tmp_path / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


HELP_COMMANDS = [[], ["tracking"], ["formation"], ["paper"], ["animate"], ["sweep"], ["sweep", "delay-margin"],
                 ["sweep", "grid"], ["study"], ["study", "effects"], ["study", "robustness"], ["study", "baselines"],
                 ["bench"]]


@pytest.mark.parametrize("command", HELP_COMMANDS, ids=lambda c: " ".join(c) or "quadform")
def test_help_is_plain_text(command, capsys):
    with pytest.raises(SystemExit) as exit_:
        cli.main([*command, "--help"])
    assert exit_.value.code == 0
    text = capsys.readouterr().out
    assert text.startswith("usage: ")
    assert "``" not in text and ":func:" not in text and ":mod:" not in text, text


def test_the_entry_point_help_is_plain_text():
    p = subprocess.run([sys.executable, "-m", "quadform.cli", "--help"], capture_output=True, text=True, timeout=60)
    assert p.returncode == 0 and "usage: quadform" in p.stdout
    assert "``" not in p.stdout and ":mod:" not in p.stdout


def test_plain_strips_roles_and_literals():
    assert plain("``quadform sweep`` (:mod:`quadform.sweep`, :func:`.truth.world_params`, "
                 ":py:func:`~a.b`, :func:`the run <quadform.run>`)") == \
        "quadform sweep (quadform.sweep, truth.world_params, a.b, the run)"
    assert plain(None) is None
