"""Short text of numbers and small lists for tables: the HTML report and the terminal summary share it."""

from __future__ import annotations

from typing import Any

__all__ = ["format_short", "format_value"]


def format_value(value: Any) -> str:
    """Text of a number (6 significant digits), a list of up to 6 numbers, or anything else (for tables).

    Parameters
    ----------
    value : object
        ``None`` and booleans print as ``None``/``True``; a longer list as ``[n values]``.
    """
    if isinstance(value, bool) or value is None:
        return str(value)
    if isinstance(value, (int, float)):
        return f"{value:.6g}"
    if isinstance(value, (list, tuple)):
        if len(value) > 6:
            return f"[{len(value)} values]"
        return "(" + ", ".join(format_value(v) for v in value) + ")"
    return str(value)


def format_short(value: Any, digits: int = 3) -> str:
    """Text of a number to ``digits`` significant digits (lists element-wise); ``None`` is ``n/a``.

    Parameters
    ----------
    value : object
        Booleans print as ``yes``/``no``.
    digits : int
    """
    if value is None:
        return "n/a"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, (int, float)):
        return f"{value:.{digits}g}"
    if isinstance(value, (list, tuple)):
        return "(" + ", ".join(format_short(v, digits) for v in value) + ")"
    return str(value)
