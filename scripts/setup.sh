#!/usr/bin/env bash
# Set-up on a fresh Debian machine, idempotent and quick when already done:
#   1. Debian's libeigen3-dev, libgtest-dev, libbenchmark-dev (apt-get, as root or through sudo), when missing;
#   2. a virtual environment in .venv with the build tools and the Python dependencies from PyPI (pybind11 and
#      pybind11-stubgen pinned: both shape python/quadform/_core.pyi, which tests/test_stubs.py checks);
#   3. the package itself (C++ extension built by scikit-build-core; the CMake build dir is kept in build/).
set -euo pipefail
cd "$(dirname "$0")/.."

deb_packages=(libeigen3-dev libgtest-dev libbenchmark-dev)
missing=()
for p in "${deb_packages[@]}"; do
  dpkg -s "$p" >/dev/null 2>&1 || missing+=("$p")
done
if [ "${#missing[@]}" -gt 0 ]; then
  sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  echo "setup: installing Debian packages: ${missing[*]}"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq "${missing[@]}" >/dev/null
fi

python=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
  echo "setup: creating .venv"
  "$python" -m venv .venv
fi
.venv/bin/python -m pip install -q --disable-pip-version-check \
  "scikit-build-core>=0.10" "pybind11==3.1.0" "pybind11-stubgen==3.0.0" cmake ninja "numpy>=1.22" "matplotlib>=3.5" "tqdm>=4.60" "pytest>=7" \
  "pytest-xdist>=3" "hypothesis>=6" "ruff==0.17.7" "mypy==2.4.1" "types-tqdm==4.70.0.20261204" \
  "sphinx==9.0.4" "numpydoc==1.11.0" \
  "dask[distributed]>=2023"
echo "setup: building and installing quadform into .venv"
.venv/bin/python -m pip install -q --disable-pip-version-check --no-build-isolation --no-deps .
