"""A sweep table's cells: a value as the CSV writes it (:func:`_text`) and a metric's cell read back
(:func:`cell_value`)."""

from __future__ import annotations

import json
from typing import Any


def _text(value: Any) -> str:
    """A value as written in the CSV: TOML-like booleans, full-precision floats, empty for None."""
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, (list, tuple)):
        return json.dumps(list(value))
    return str(value)


def cell_value(column: str, text: str) -> Any:
    """A metric's cell read back: None (empty), a bool (``true``/``false`` as :func:`_text` writes them, or
    ``True``/``False``), an int or a float (written with ``repr``, so read back exactly)."""
    if text == "":
        return None
    if text.lower() in ("true", "false"):
        return text.lower() == "true"
    try:
        return int(text)
    except ValueError:
        pass
    try:
        return float(text)
    except ValueError:
        raise ValueError(f"{column} = {text!r} is not a value this table holds (a number, true/false or empty)") \
            from None
