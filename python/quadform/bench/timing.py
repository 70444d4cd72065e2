"""The timing core of the benchmark: the median wall time of a call (:func:`_median`) and the machine it ran on
(:func:`_machine`)."""

from __future__ import annotations

import os
import platform
import statistics
import time
from typing import Any, Callable

import numpy as np


def _times(fn: Callable[[], Any], repeats: int, warmup: int = 1) -> list[float]:
    for _ in range(warmup):
        fn()
    out = []
    for _ in range(max(1, repeats)):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return out


def _median(fn: Callable[[], Any], repeats: int, warmup: int = 1) -> float:
    return statistics.median(_times(fn, repeats, warmup))


def _machine() -> dict[str, Any]:
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            for line in f:
                if line.lower().startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    try:
        usable = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        usable = os.cpu_count() or 1
    import quadform

    return {
        "cpu": cpu,
        "cores": os.cpu_count() or 1,
        "cores_usable": usable,
        "numpy": np.__version__,
        "python": platform.python_version(),
        "platform": platform.platform(),
        "quadform": quadform.__version__,
        "rotorpy": _rotorpy_version(),
    }


def _rotorpy_version() -> str | None:
    try:
        from importlib.metadata import PackageNotFoundError, version
    except ImportError:  # pragma: no cover
        return None
    try:
        return version("rotorpy")
    except PackageNotFoundError:
        return None
