"""Numbers and markdown tables as every report of the package writes them: one number formatter
(:func:`number`), the text of one table cell (:func:`cell`) and one markdown-table builder (:func:`markdown_table`)."""

from __future__ import annotations

import json
import math
from numbers import Integral
from typing import Any, Iterable, Sequence, TypedDict

#: The SI prefixes below a unit that :func:`number` may scale to: (the least value written with it, its factor).
_PREFIXES = {"m": (1e-3, 1e3), "u": (1e-6, 1e6), "n": (1e-9, 1e9)}


class LengthFormat(TypedDict):
    """Keyword arguments of :func:`number` for a length (:data:`LENGTH`)."""

    unit: str
    prefixes: str
    decimals: tuple[int, int]


#: A length as the studies write it: below 1 m in mm to 0.1 mm, else in m to 1 cm (``32.1 mm``, ``8.26 m``).
LENGTH: LengthFormat = {"unit": "m", "prefixes": "m", "decimals": (2, 1)}


def number(value: float | None, digits: int = 4, unit: str = "", *, decimals: int | Sequence[int] | None = None,
           prefixes: str = "", grouped: bool = False, none: str = "-", inf: str | None = None) -> str:
    """A number as the tables write it.

    Parameters
    ----------
    value : float or None
    digits : int
        Significant digits (Python's ``g`` format: no trailing zeros, an exponent for very large or very small
        numbers; 6 is plain ``g``).
    unit : str
        Written after the number and a space; a ratio's ``x`` directly after it (``411x``).
    decimals : int or sequence of int, optional
        Fixed decimals instead of significant digits; with `prefixes`, a sequence gives one per unit, the unit
        itself first (:data:`LENGTH`: ``(2, 1)``, ``8.26 m`` and ``32.1 mm``).
    prefixes : str
        The SI prefixes below `unit` it may be scaled to, largest first (``"m"``; ``"mun"``: milli, micro, nano):
        the value is written in the largest unit, `unit` itself first, in which it is at least 1, else in the
        last. A value that is not finite is written in `unit` itself.
    grouped : bool
        A value of ``10 ** (digits - 1)`` or more is written whole with thousands separators (``2,966x``)
        instead of rounded to `digits`.
    none : str
        The text of None.
    inf : str, optional
        The text of an infinite value (default: ``inf`` / ``-inf``, as Python writes them).

    Returns
    -------
    str
    """
    if value is None:
        return none
    if inf is not None and math.isinf(value):
        return inf
    ladder = [("", 1.0, 1.0)] + [(p, *_PREFIXES[p]) for p in prefixes]
    rung = 0
    if math.isfinite(value):
        rung = next((i for i, (_, least, _) in enumerate(ladder) if abs(value) >= least), len(ladder) - 1)
    prefix, _, factor = ladder[rung]
    scaled = value * factor if rung else value
    if decimals is not None:
        places = decimals if isinstance(decimals, int) else decimals[rung]
        text = f"{scaled:.{places}f}"
    elif grouped and abs(scaled) >= 10 ** (digits - 1):
        text = f"{scaled:,.0f}"
    else:
        text = f"{scaled:.{digits}g}"
    if not unit:
        return text
    return f"{text}{prefix}{unit}" if unit == "x" else f"{text} {prefix}{unit}"


def cell(value: Any, digits: int = 4) -> str:
    """The text of a table cell: text as it is, None ``-``, a boolean ``yes`` / ``no``, a list as JSON, an
    integer in full and any other number to `digits` significant digits (:func:`number`)."""
    if isinstance(value, str):
        return value
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, (list, tuple)):
        return json.dumps(list(value))
    if isinstance(value, Integral):
        return str(value)
    return number(value, digits)


def markdown_table(head: Sequence[str], rows: Iterable[Sequence[Any]]) -> str:
    """A markdown table: the header, the rule and one line per row, each cell as :func:`cell` writes it (an
    empty cell as one space, ``| |``); ends with a newline."""

    def line(cells: Iterable[Any]) -> str:
        return "|" + "|".join(f" {text} " if text else " " for text in map(cell, cells)) + "|"

    return "\n".join([line(head), "|" + "---|" * len(head), *(line(row) for row in rows)]) + "\n"
