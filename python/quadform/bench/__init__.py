"""Benchmarks measured from Python on this machine, in one run: ``python -m quadform.bench [--json FILE]``.

What is measured (every number is a wall-clock time on this machine; nothing here asserts on times):

(a) Simulation 2 with the tuned gains: ``quadform.run_formation("tuned")`` (compiled run + metrics), the raw
    compiled loop ``quadform._core.simulate_formation`` (no metrics), and the NumPy reference
    ``quadform.reference.simulate_formation`` on the same scenario; medians and the ratio.
(b) One vehicle's control period (controller + plant over 10 ms): quadform through a compiled loop (a whole
    Simulation 1 run divided by its 3000 steps, and the Google Benchmark number from ``--cpp-json`` when
    given), against RotorPy's ``SE3Control`` + ``Multirotor`` stepped the same 10 ms from Python exactly as
    RotorPy's simulator steps them (one ``controller.update`` and one ``vehicle.step(state, control, 0.01)``
    per period; crazyflie parameters; a different vehicle and controller, so only the cost is compared).
    RotorPy is the optional extra ``bench`` (``pip install rotorpy``); without it the row says so.
(c) ``quadform.run_batch`` throughput on 1 and 2 threads for a batch of N Simulation-1 runs, and the speed-up;
    the same for 40 tuned Simulation-2 runs.
(d) 10,000 Simulation-1 runs through ``run_batch`` (all cores; skipped with ``--quick``).
(e) A leader and 100 followers for 50 s, the tuned gains, from Python (``run_formation`` with overrides).
(f) Swarm scale: the tuned grid formation (``quadform.grid_formation``) of 10, 100, 1,000 and 10,000 vehicles for
    10 s, recording every 10th row, no arrays kept, on 1 and 2 threads of one run, each count in a fresh
    interpreter for its peak resident memory.

The machine (CPU model, cores, NumPy version) is printed with the table. ``--quick`` is a smoke mode
(shorter runs, fewer repeats) for the test suite: its numbers are not comparable with a full run.

The harness is apart from the library: nothing in quadform imports it (``quadform bench`` loads it when run). Its
modules: :mod:`.timing` (the median of a call, the machine), :mod:`.engine` ((a), (c) to (f)), :mod:`.versus_rotorpy`
((b)), :mod:`.cpp` (the Google Benchmark JSON), :mod:`.report` (the targets and the markdown table) and
:mod:`.command` (:func:`main`).
"""

from .command import main
from .engine import (
    bench_batch,
    bench_batch_10000,
    bench_formation_100,
    bench_simulation2,
    bench_swarm,
    big_formation_overrides,
)
from .report import TARGETS, markdown
from .versus_rotorpy import bench_rotorpy, bench_step

__all__ = ["TARGETS", "main", "markdown", "bench_simulation2", "bench_rotorpy", "bench_step", "bench_batch",
           "bench_batch_10000", "bench_formation_100", "bench_swarm", "big_formation_overrides"]
