"""A sweep's plot: a metric against the first axis, one line per combination of the others (:func:`plot`)."""

from __future__ import annotations

import itertools
import math
from pathlib import Path
from typing import Any

from ..scenarios import ScenarioError
from .cells import _text
from .grid import Axis
from .output import columns


def _number(v: Any) -> float:
    if v is None:
        return math.nan
    if isinstance(v, bool):
        return float(v)
    return float(v) if isinstance(v, (int, float)) else math.nan


def plot(rows: list[dict[str, Any]], axes: list[Axis], metric: str, path: str | Path, title: str | None = None) -> Path:
    """PNG of `metric` against the first axis, one line per combination of the other axes; a diverged run
    is marked with a red cross, a missing value (e.g. a time never reached) leaves a gap."""
    from ..plotting import agg_figure

    axis_names = [a.name for a in axes]
    allowed = [c for c in columns(rows) if c not in axis_names]
    if metric not in allowed:
        raise ScenarioError(f"--metric {metric!r}: not a column of this sweep; one of: {', '.join(allowed)}")
    first = axes[0]
    numeric = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in first.values)
    xpos = {_text(v): (float(v) if numeric else float(i)) for i, v in enumerate(first.values)}
    others = axes[1:]
    fig = agg_figure(figsize=(7.5, 4.5))
    ax = fig.subplots()
    ys_all = []
    for combo in itertools.product(*[a.values for a in others]):
        key = dict(zip([a.name for a in others], combo))
        sel = [r for r in rows if all(_text(r[k]) == _text(v) for k, v in key.items())]
        xs = [xpos[_text(r[first.name])] for r in sel]
        ys = [_number(r.get(metric)) for r in sel]
        ys_all += [y for y in ys if math.isfinite(y)]
        label = ", ".join(f"{k}={_text(v)}" for k, v in key.items()) or None
        (line,) = ax.plot(xs, ys, marker="o", label=label)
        bad = [(x, y) for x, y, r in zip(xs, ys, sel) if r.get("diverged")]
        if bad:
            ax.plot([b[0] for b in bad], [b[1] for b in bad], "x", color="red", markersize=10, mew=2)
    positive = [y for y in ys_all if y > 0]
    if positive and len(positive) == len(ys_all) and max(positive) / min(positive) > 100:
        ax.set_yscale("log")
    if not numeric:
        ax.set_xticks(list(xpos.values()), list(xpos.keys()))
    ax.set_xlabel(first.name)
    ax.set_ylabel(metric)
    ax.grid(True, alpha=0.3)
    if others:
        ax.legend(fontsize=8)
    ax.set_title(title or f"{metric} vs {first.name}" + (" (x: diverged)" if any(r.get("diverged") for r in rows) else ""))
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    return path
