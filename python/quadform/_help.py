"""Plain text for the command line's help from reST docstrings."""

from __future__ import annotations

import re

_ROLE = re.compile(r":(?:[\w-]+:)?[\w-]+:`([^`]*)`")  # :func:`x`, :mod:`.x`, :py:func:`~a.b`
_LITERAL = re.compile(r"``(.*?)``", re.DOTALL)


def _role_text(match: re.Match[str]) -> str:
    text: str = match.group(1)
    title, _, target = text.partition(" <")
    if target.endswith(">"):  # :func:`title <target>`
        return title
    return text.lstrip("~.")


def plain(text: str | None) -> str | None:
    """``text`` without reST markup the help would print as is: roles (``:func:`x``` -> ``x``) and inline
    literals (double backticks) are replaced by their text. ``None`` stays ``None`` (a module without a
    docstring)."""
    if text is None:
        return None
    return _LITERAL.sub(r"\1", _ROLE.sub(_role_text, text))
