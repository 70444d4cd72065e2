#!/usr/bin/env bash
# Every test: the C++ GoogleTest suite (with the install-and-consume check) through ctest, then pytest.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
export PATH="$PWD/.venv/bin:$PATH"

cmake -S . -B build/cpp -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build/cpp
(cd build/cpp && ctest --output-on-failure -j2)

python -m pytest -q
