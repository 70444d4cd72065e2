"""``python -m quadform.bench`` and ``quadform bench``: every measurement in one run, printed as markdown and
written as JSON (:func:`main`)."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

from .._help import plain
from .cpp import _cpp_rows, _limit
from .engine import bench_batch, bench_batch_10000, bench_formation_100, bench_simulation2, bench_swarm
from .report import _targets, markdown
from .timing import _machine
from .versus_rotorpy import bench_step


def _read_json(path: str | None, rows: str) -> dict[str, Any]:
    """The JSON object in `path` ({} without a path); one line on stderr, naming the file, if it cannot be read."""
    if not path:
        return {}
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        print(f"bench: cannot read {path}: {exc}; {rows} left out", file=sys.stderr)
        return {}
    if not isinstance(data, dict):
        print(f"bench: {path} holds no JSON object; {rows} left out", file=sys.stderr)
        return {}
    return data


def main(argv: list[str] | None = None) -> int:
    doc = sys.modules[__package__].__doc__  # the package's docstring (None under python -OO)
    summary = None if doc is None else doc.split("\n\n")[0]
    parser = argparse.ArgumentParser(prog="python -m quadform.bench", description=plain(summary))
    parser.add_argument("--json", metavar="FILE", help="write every number as JSON to FILE")
    parser.add_argument("--cpp-json", metavar="FILE", default=None,
                        help="Google Benchmark JSON of cpp/bench (quadform_bench --benchmark_out=FILE) to include")
    parser.add_argument("--flops-json", metavar="FILE", default=None,
                        help="FLOPs per vehicle-step counted by scripts/flops.sh (out/bench/flops.json), put beside "
                        "the core's peaks of --cpp-json")
    parser.add_argument("--quick", action="store_true", help="fast smoke mode (shortened runs, few repeats)")
    parser.add_argument("--threads-batch", metavar="N", type=int, default=200,
                        help="Simulation-1 runs in the 1-vs-2-thread run_batch comparison (default 200)")
    args = parser.parse_args(argv)
    if args.threads_batch < 1:
        parser.error("--threads-batch must be at least 1")

    cpp_json = _read_json(args.cpp_json, "C++ rows")
    flops_json = _read_json(args.flops_json, "the limit's rows")
    n_batch = min(args.threads_batch, 10) if args.quick else args.threads_batch

    t_start = time.perf_counter()
    r: dict[str, Any] = {"machine": _machine(), "quick": bool(args.quick)}
    r["cpp"] = _cpp_rows(cpp_json)
    r["limit"] = _limit(r["cpp"], flops_json)
    r["simulation2"] = bench_simulation2(args.quick)
    r["per_vehicle_step"] = bench_step(args.quick, cpp_json)
    r["batch"] = bench_batch(n_batch, args.quick)
    r["batch_arrays"] = bench_batch(n_batch, args.quick, keep_arrays=True)
    r["batch_formation"] = bench_batch(4 if args.quick else 40, args.quick, "formation")
    r["batch_10000"] = bench_batch_10000(args.quick)
    r["formation_100"] = bench_formation_100(args.quick)
    r["swarm"] = bench_swarm(args.quick)
    r["targets"] = _targets(r)
    r["elapsed_s"] = time.perf_counter() - t_start

    print(markdown(r))
    text = json.dumps(r, indent=2, allow_nan=False)
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(text + "\n", encoding="utf-8")
        print(f"\n(JSON: {args.json})")
    else:
        print()
        print(text)
    return 0
