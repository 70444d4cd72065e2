#!/usr/bin/env bash
# Benchmarks, measured on this machine in one run (numbers go into the table; nothing asserts on them):
#   1. the C++ Google Benchmark suite (cpp/bench, built in build/bench, Release, no -march):
#      the console table here, the JSON in out/bench/cpp.json; and, where the compiler and the core have
#      AVX2 and FMA, the lanes built for them (quadform_bench_lanes_avx2), its rows merged into cpp.json;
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
avx2=build/bench/cpp/bench/quadform_bench_lanes_avx2  # where the compiler has -mavx2 (cpp/bench/CMakeLists.txt)
if grep -q "quadform_bench_lanes_avx2" build/bench/build.ninja; then
  cmake --build build/bench --target quadform_bench_lanes_avx2
fi

echo "== C++ (Google Benchmark) =="
build/bench/cpp/bench/quadform_bench --benchmark_out=out/bench/cpp.json --benchmark_out_format=json \
  --benchmark_counters_tabular=true
if [ -x "$avx2" ]; then
  # The lanes with AVX2 (its own executable), its rows merged into cpp.json for the Python table.
  "$avx2" --benchmark_out=out/bench/cpp_avx2.json --benchmark_out_format=json --benchmark_counters_tabular=true
  if [ -f out/bench/cpp_avx2.json ]; then
    python - <<'PY'
import json
main = json.load(open("out/bench/cpp.json"))
extra = json.load(open("out/bench/cpp_avx2.json"))
main["benchmarks"] += extra.get("benchmarks", [])
json.dump(main, open("out/bench/cpp.json", "w"), indent=1)
PY
  fi
fi

echo
echo "== Python =="
flops=()  # the FLOPs counted by scripts/flops.sh (valgrind, not run here), when they have been
if [ -f out/bench/flops.json ]; then flops=(--flops-json out/bench/flops.json); fi
python -m quadform.bench --json out/bench/python.json --cpp-json out/bench/cpp.json "${flops[@]}" "$@"
