"""Short text of numbers and small lists for tables: the HTML report and the terminal summary share it."""

from __future__ import annotations

from typing import Any

__all__ = ["format_exact", "format_short", "format_value"]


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


def format_exact(values: Any, rel_tol: float = 1e-12) -> str:
    """Comma-separated text of numbers, each with the fewest significant digits (4 at least) that read back
    within ``rel_tol`` of the whole vector's scale: a value printed for the user to pass back (a goal on the
    edge of a hull) means the same point when it is read again.

    Parameters
    ----------
    values : sequence of float
    rel_tol : float
        Largest error allowed on reading back, relative to ``max(1, max |v|)``.
    """
    vals = [float(v) for v in values]
    tol = rel_tol * max([1.0, *(abs(v) for v in vals)])
    out = []
    for v in vals:
        for digits in range(4, 18):
            text = f"{v:.{digits}g}"
            if abs(float(text) - v) <= tol:
                break
        out.append(text)
    return ",".join(out)
