"""Time windows ``start:end`` in seconds of a file's own clock."""

from __future__ import annotations

import math
from collections.abc import Sequence

from aeroprim._checks import check_scalar
from aeroprim._errors import ValidationError

__all__ = ["Window", "parse_window", "window_json", "window_offset"]

#: ``(start, end)`` in seconds; ``-inf`` / ``inf`` for an open end.
Window = tuple[float, float]


def parse_window(window: str | Sequence[float | None] | None, name: str = "window") -> Window:
    """Turn ``"18.5:27.5"``, ``"18.5:"``, ``":27.5"``, ``(18.5, 27.5)`` or None into ``(start, end)``.

    Parameters
    ----------
    window : str, (start, end) or None
        Seconds of the file's clock; either end may be open.
    name : str
        Argument name used in error messages.

    Returns
    -------
    (float, float)
        Start and end in seconds; open ends are ``-inf`` / ``inf``.
    """
    if window is None:
        return (-math.inf, math.inf)
    if isinstance(window, str):
        parts = window.split(":")
        if len(parts) != 2:
            raise ValidationError(f"{name}: expected 'start:end' in seconds such as '18.5:27.5', got {window!r}")
        bounds: list[float | None] = []
        for part in parts:
            text = part.strip()
            if text == "":
                bounds.append(None)
                continue
            try:
                bounds.append(float(text))
            except ValueError:
                raise ValidationError(f"{name}: expected 'start:end' with numbers in seconds, got {window!r}") from None
        lo, hi = bounds
    else:
        try:
            lo, hi = window
        except (TypeError, ValueError):
            raise ValidationError(
                f"{name}: expected 'start:end' or a pair (start, end), got {type(window).__name__}"
            ) from None
    start = -math.inf if lo is None else check_scalar(lo, f"{name} start")
    end = math.inf if hi is None else check_scalar(hi, f"{name} end")
    if not start < end:
        raise ValidationError(f"{name}: expected start < end, got start = {start:g} s, end = {end:g} s")
    return (start, end)


def window_json(window: Window) -> list[float | None]:
    """``window`` for JSON metadata: ``[start, end]`` with ``None`` for an open end."""
    return [w if math.isfinite(w) else None for w in window]


def window_offset(window: Window) -> float:
    """What a loaded demonstration's time is measured from: the window's start, or 0 when it is open."""
    return window[0] if math.isfinite(window[0]) else 0.0
