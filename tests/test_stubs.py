"""The type stub of the compiled module (``python/quadform/_core.pyi``) is the one pybind11-stubgen makes of the
built module: a binding changed without its stub fails here. Regenerate with
``.venv/bin/pybind11-stubgen quadform._core -o python`` (run from the repository root, after ``pip install .``;
the versions of pybind11 and pybind11-stubgen are pinned in scripts/setup.sh, since both shape the text)."""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import quadform

CHECKED_IN = Path(__file__).resolve().parents[1] / "python" / "quadform" / "_core.pyi"


def test_the_checked_in_stub_is_the_built_modules(tmp_path):
    stubgen = shutil.which("pybind11-stubgen", path=str(Path(sys.executable).parent))
    if stubgen is None:
        pytest.fail("pybind11-stubgen is not installed (scripts/setup.sh installs it)")
    p = subprocess.run([stubgen, "quadform._core", "-o", str(tmp_path), "--exit-code"], capture_output=True,
                       text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    made = (tmp_path / "quadform" / "_core.pyi").read_text()
    assert made == CHECKED_IN.read_text(), (
        "python/quadform/_core.pyi differs from the built module's stub; regenerate it (see this file's docstring)")


def test_the_installed_package_carries_the_stub_and_its_marker():
    package = Path(quadform.__file__).parent
    assert (package / "_core.pyi").is_file() and (package / "py.typed").is_file()
