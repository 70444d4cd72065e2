#!/usr/bin/env bash
# Benchmarks, measured on this machine in one run (numbers go into the table; nothing asserts on them):
#   1. the C++ Google Benchmark suite (cpp/bench, built in build/bench, Release, no -march):
#      the console table here, the JSON in out/bench/cpp.json;
#   2. the Python benchmark (python -m quadform.bench): a markdown table here, the JSON in out/bench/python.json.
# RotorPy (the optional extra `bench`) is installed into .venv if it can be; without it its row says so.
# Extra arguments go to the Python benchmark (e.g. --quick, --threads-batch 400).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
export PATH="$PWD/.venv/bin:$PATH"
mkdir -p out/bench

if ! python -c "import rotorpy" >/dev/null 2>&1; then
  echo "bench: installing the optional RotorPy comparison (pip install rotorpy)"
  python -m pip install -q --disable-pip-version-check rotorpy >/dev/null 2>&1 \
    || echo "bench: rotorpy could not be installed; its row will say so"
fi

cmake -S . -B build/bench -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DQUADFORM_BUILD_BENCHMARKS=ON -DQUADFORM_BUILD_TESTS=OFF -DQUADFORM_BUILD_EXAMPLES=OFF >/dev/null
cmake --build build/bench --target quadform_bench

echo "== C++ (Google Benchmark) =="
build/bench/cpp/bench/quadform_bench --benchmark_out=out/bench/cpp.json --benchmark_out_format=json \
  --benchmark_counters_tabular=true

echo
echo "== Python =="
flops=()  # the FLOPs counted by scripts/flops.sh (valgrind, not run here), when they have been
if [ -f out/bench/flops.json ]; then flops=(--flops-json out/bench/flops.json); fi
python -m quadform.bench --json out/bench/python.json --cpp-json out/bench/cpp.json "${flops[@]}" "$@"
