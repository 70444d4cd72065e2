"""Sphinx configuration of the API reference (numpydoc docstrings, autodoc).

Built by scripts/test.sh with warnings as errors:

    python -m sphinx -W --keep-going -q -b html docs/api build/docs

It documents the installed package (``pip install .``, as scripts/setup.sh does): nothing here puts the source
tree on ``sys.path``, since the compiled ``quadform._core`` exists only in an installed (or built) package.
"""

import quadform

project = "quadform"
author = "the quadform developers"
copyright = "the quadform developers, MIT licence"
release = version = quadform.__version__

extensions = ["sphinx.ext.autodoc", "numpydoc"]

root_doc = "index"
exclude_patterns = ["_build"]
html_theme = "alabaster"
html_static_path: list[str] = []

# The docstrings carry the types in their sections (numpydoc); signatures keep the defaults only, since the
# annotations of arrays (NDArray[np.float64]) read poorly there.
autodoc_typehints = "none"
autodoc_member_order = "bysource"

numpydoc_show_class_members = False  # the pages list the members they document
numpydoc_xref_param_type = False
numpydoc_attributes_as_param_list = True

# Every docstring of the package's own Python modules is checked (the build fails on any of these):
#   GL08 an object without a docstring; PR01 a parameter not documented; PR02 a documented parameter that does
#   not exist; PR03 parameters out of order; PR07 a parameter without a description; PR10 "name: type" without
#   the space; RT01 a function that returns a value without a Returns section; RT03 a return without a
#   description; YD01 a generator without a Yields section.
numpydoc_validation_checks = {"GL08", "PR01", "PR02", "PR03", "PR07", "PR10", "RT01", "RT03", "YD01"}
# The compiled core's docstrings come from pybind11 (a line per field, its unit and range): documented, not
# validated (nor can they be: numpydoc cannot read a compiled function's signature, so every documented
# parameter would be "unknown", PR02). The re-exports quadform.fal / fhan / RunError are the compiled ones.
numpydoc_validation_exclude = {r"^quadform\._core\.", r"^quadform\.(fal|fhan|RunError)$"}
