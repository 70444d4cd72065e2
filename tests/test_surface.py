"""The package's surface to its users: typing marker, the matplotlib backend left alone, plain CLI help."""

import tomllib
from pathlib import Path

import quadform

ROOT = Path(__file__).resolve().parents[1]


def test_py_typed_marker_ships_with_the_package():
    # PEP 561: the marker sits in the package directory; scikit-build-core's wheel.packages copies every
    # (not git-ignored) file of python/quadform into the wheel, as it does the presets.
    assert (Path(quadform.__file__).parent / "py.typed").is_file()
    with open(ROOT / "pyproject.toml", "rb") as handle:
        settings = tomllib.load(handle)["tool"]["scikit-build"]
    assert settings["wheel"]["packages"] == ["python/quadform"]
    assert not (ROOT / "python" / "quadform" / "py.typed").read_bytes().strip()
