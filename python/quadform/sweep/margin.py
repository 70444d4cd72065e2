"""The delay-margin sweep's grid and verdict: per delay compensation, the largest delay scale at which the
tuned Simulation 2 still settles (:func:`delay_margin`, :func:`delay_margin_text`)."""

from __future__ import annotations

from typing import Any, Iterable, Mapping, Sequence

from .._format import cell
from .cells import _text

#: the first sweep shipped: tuned Simulation 2, link delays x0.5 .. x4, each delay compensation
DELAY_MARGIN_TAU_SCALES = (0.5, 1, 1.5, 2, 2.5, 3, 3.33, 4)  #: 3.33: 0.5 s on vehicle 2
DELAY_MARGIN_PREDICTOR = ("smith", "paper", "none")  #: every formation.predictor


def settles(row: Mapping[str, Any]) -> bool:
    """The delay-margin criterion: the run does not diverge and every switch settles within 0.1 m (the worst
    time to 0.1 m over every pair, interval and axis x, y, z is reached)."""
    return not row.get("diverged") and row.get("t_within_coarse") is not None


def delay_margin(rows: Iterable[Mapping[str, Any]], axis: str = "tau_scale",
                 by: str = "formation.predictor") -> dict[str, Any]:
    """Per value of `by` (the delay compensation), from the sweep's rows:

    * ``delay_margin``: the largest `axis` value whose run passes :func:`settles` (None: none does);
    * ``stable_up_to``: the largest value below which every run passes (None: the smallest fails), which is
      smaller than the margin when the loop fails at some delay and recovers at a larger one;
    * ``first_failure``: the smallest value whose run fails (None: none fails);
    * ``runs``: each value with its verdict, in increasing order.
    Keys of the result are ``by``'s values as text (``"smith"``, ``"paper"``, ``"none"``; a boolean sweep's
    ``"true"``, ``"false"``).
    """
    groups: dict[str, list[tuple[float, bool]]] = {}
    for r in rows:
        groups.setdefault(_text(r[by]), []).append((r[axis], settles(r)))
    out = {}
    for key, runs in groups.items():
        runs.sort(key=lambda p: p[0])
        ok = [s for s, good in runs if good]
        fail = [s for s, good in runs if not good]
        below = [s for s, good in runs if not fail or s < fail[0]]
        out[key] = {
            "delay_margin": max(ok) if ok else None,
            "stable_up_to": max(below) if below else None,
            "first_failure": fail[0] if fail else None,
            "runs": [{axis: s, "settles": good} for s, good in runs],
        }
    return out


def delay_margin_text(summary: dict[str, Any], delays: Sequence[float]) -> str:
    longest = max(delays) if delays else 0.0
    lines = [f"delay margin (tuned Simulation 2; link delays {', '.join(f'{d:g}' for d in delays)} s scaled by "
             f"tau_scale; criterion: no divergence and every switch within 0.1 m):"]
    for key, s in summary["predictor"].items():
        name = "predictor on " if key == "true" else "predictor off" if key == "false" else f"predictor {key}"
        m = s["delay_margin"]
        text = "none (fails at every tau_scale)" if m is None else \
            f"tau_scale {m:g} (longest delay {longest * m:.3g} s)"
        extra = []
        if s["first_failure"] is not None:
            extra.append(f"first failure at tau_scale {s['first_failure']:g}")
        if m is not None and s["stable_up_to"] != m:
            extra.append(f"every run settles only up to tau_scale {cell(s['stable_up_to'])}")
        lines.append(f"  {name}: {text}" + (f"; {'; '.join(extra)}" if extra else ""))
    return "\n".join(lines)
