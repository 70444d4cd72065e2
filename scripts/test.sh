#!/usr/bin/env bash
# Every test: the C++ GoogleTest suite (with the install-and-consume check) through ctest, the same suite
# under ASan + UBSan, then ruff, mypy, pytest and the API reference (Sphinx).
set -euo pipefail
cd "$(dirname "$0")/.."
phase() { echo "test.sh: $1 done at ${SECONDS} s" >&2; }
bash scripts/setup.sh
phase "set-up"
export PATH="$PWD/.venv/bin:$PATH"

cmake -S . -B build/cpp -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build/cpp
(cd build/cpp && ctest --output-on-failure -j2)
phase "C++ tests (Release)"

# The same C++ tests built with AddressSanitizer and UndefinedBehaviorSanitizer (any report fails the run).
# -O1 without debug info keeps the build short; the reports still name file and line through the symbolizer.
cmake -S . -B build/cpp-sanitize -G Ninja -DCMAKE_BUILD_TYPE=None -DCMAKE_CXX_FLAGS="-O1" -DQUADFORM_SANITIZE=ON \
  -DQUADFORM_BUILD_EXAMPLES=OFF >/dev/null
cmake --build build/cpp-sanitize
(cd build/cpp-sanitize && ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
  ctest --output-on-failure -j2 -E install_and_consume)
phase "C++ tests (ASan + UBSan)"

# ruff on the package and the tests (the rules in pyproject.toml, [tool.ruff]).
ruff check python/quadform tests
phase "ruff"

# mypy --strict on the package (the settings in pyproject.toml, [tool.mypy]).
mypy
phase "mypy"

# pytest on both cores (pytest-xdist; a file's tests stay on one worker, so module fixtures are built once).
python -m pytest -q -n 2 --dist loadfile --durations=15
phase "pytest"

# The API reference (docs/api: Sphinx autodoc + numpydoc, of the installed package); any warning fails it, a
# public parameter without its documentation included (numpydoc_validation_checks in docs/api/conf.py).
python -m sphinx -W --keep-going -q -b html docs/api build/docs
phase "docs"
