"""The API reference (docs/api) names every public function and class of the documented modules, so that the
numpydoc checks of its build (scripts/test.sh, docs/api/conf.py) reach them: a new public function without a
place in the reference fails here, one without its parameters documented fails the build."""

import importlib
import inspect
import re
from pathlib import Path

import pytest
import quadform

DOCS = Path(__file__).resolve().parents[1] / "docs" / "api"
MODULES = ["quadform.api", "quadform.scenarios", "quadform.metrics", "quadform.plotting", "quadform.animation"]


def documented() -> set[str]:
    """The names of the autodoc directives and :members: lists of docs/api/*.rst."""
    names = set()
    for page in DOCS.glob("*.rst"):
        text = page.read_text()
        names |= {m.split(".")[-1] for m in re.findall(r"^\s*\.\. auto\w+:: ([\w.]+)", text, re.M)}
        for block in re.findall(r":members: ([\w, \n]+?)(?:\n\s*\n|\n\s*\.\.|\n\s*:|\Z)", text):
            names |= {n.strip() for n in block.replace("\n", " ").split(",") if n.strip()}
    return names


@pytest.mark.parametrize("module_name", MODULES)
def test_every_public_function_and_class_is_in_the_reference(module_name):
    module = importlib.import_module(module_name)
    public = {name for name, obj in vars(module).items()
              if not name.startswith("_") and (inspect.isfunction(obj) or inspect.isclass(obj))
              and obj.__module__ == module_name}
    assert public, module_name
    assert public <= documented(), f"{module_name}: not in docs/api: {sorted(public - documented())}"


def test_every_name_of_the_package_is_in_the_reference():
    assert set(quadform.__all__) <= documented(), sorted(set(quadform.__all__) - documented())
