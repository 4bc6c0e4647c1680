"""Memory and time budgets, checked before work, with messages in the caller's terms.

Every size a user controls (samples x dimensions x basis functions, rollouts x steps, an MPC horizon, a step
against a duration) is turned into an estimate of the bytes it allocates or the work it does *before* the
arrays are built, and refused with a :class:`ValidationError` that names the option, what it needs and the
largest value that fits, e.g.::

    --n-basis 10000 with 5,000,000 samples needs 373 GiB; at most 26 basis functions fit in the
    12 GiB memory budget (half of the 24 GiB of this machine; $AEROPRIM_MEMORY_BUDGET changes it)

The budgets: ``$AEROPRIM_MEMORY_BUDGET`` (bytes, or with a unit: ``512MiB``, ``8GiB``), else half of the
machine's physical memory; ``$AEROPRIM_TIME_BUDGET`` (seconds), else ten minutes of estimated work. Estimates
are deliberately simple (the dominant arrays, a fixed cost per unit of work): they refuse requests that
cannot finish, not ones that are merely slow.
"""

from __future__ import annotations

import math
import os
import re

from aeroprim._errors import ValidationError

__all__ = [
    "MEMORY_ENV_VAR",
    "TIME_ENV_VAR",
    "check_memory",
    "check_time",
    "format_bytes",
    "machine_memory",
    "memory_budget",
    "time_budget",
]

MEMORY_ENV_VAR = "AEROPRIM_MEMORY_BUDGET"
TIME_ENV_VAR = "AEROPRIM_TIME_BUDGET"
_DEFAULT_TIME = 600.0
_UNITS = {"": 1, "b": 1, "k": 1e3, "kb": 1e3, "kib": 2**10, "m": 1e6, "mb": 1e6, "mib": 2**20, "g": 1e9,
          "gb": 1e9, "gib": 2**30, "t": 1e12, "tb": 1e12, "tib": 2**40}
_SIZE = re.compile(r"\s*([0-9]+(?:\.[0-9]*)?)\s*([a-zA-Z]*)\s*\Z")


def machine_memory() -> int:
    """Physical memory of this machine in bytes (``os.sysconf``; 8 GiB where it is unknown)."""
    try:
        pages, size = os.sysconf("SC_PHYS_PAGES"), os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return 8 * 2**30
    return int(pages * size) if pages > 0 and size > 0 else 8 * 2**30


def memory_budget() -> int:
    """Bytes one command may allocate: ``$AEROPRIM_MEMORY_BUDGET``, else half of :func:`machine_memory`."""
    text = os.environ.get(MEMORY_ENV_VAR, "").strip()
    if not text:
        return machine_memory() // 2
    m = _SIZE.match(text)
    unit = m.group(2).lower() if m else ""
    if m is None or unit not in _UNITS or float(m.group(1)) * _UNITS[unit] < 1:
        raise ValidationError(f"{MEMORY_ENV_VAR}: expected a size such as 8GiB or 500000000, got {text!r}")
    return int(float(m.group(1)) * _UNITS[unit])


def time_budget() -> float:
    """Seconds of estimated work one command may do: ``$AEROPRIM_TIME_BUDGET``, else 600 (ten minutes)."""
    text = os.environ.get(TIME_ENV_VAR, "").strip()
    if not text:
        return _DEFAULT_TIME
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise ValidationError(f"{TIME_ENV_VAR}: expected seconds > 0, got {text!r}")
    return value


def format_bytes(n: float) -> str:
    """``373 GiB``, ``512 MiB``, ``12 KiB``, ``80 B`` (binary units, 3 significant digits)."""
    for unit, size in (("TiB", 2**40), ("GiB", 2**30), ("MiB", 2**20), ("KiB", 2**10)):
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{n:.0f} B"


def _budget_text(budget: int) -> str:
    if os.environ.get(MEMORY_ENV_VAR, "").strip():
        return f"the {format_bytes(budget)} memory budget (${MEMORY_ENV_VAR})"
    return (f"the {format_bytes(budget)} memory budget (half of the {format_bytes(machine_memory())} of this "
            f"machine; ${MEMORY_ENV_VAR} changes it)")


def check_memory(need: float, request: str, largest: str | None = None) -> None:
    """Refuse ``request`` (e.g. ``"--n-basis 10000 with 5,000,000 samples"``) if it needs more than the budget.

    Parameters
    ----------
    need : float
        Estimated bytes.
    request : str
        What the user asked for, in their terms (options and values).
    largest : str, optional
        What would fit (``"at most 26 basis functions"``), computed by the caller from :func:`memory_budget`.
    """
    budget = memory_budget()
    if not (need <= budget):  # also catches inf/nan from absurd sizes
        fits = f"; {largest} fit in" if largest else "; that exceeds"
        raise ValidationError(f"{request} needs {format_bytes(need) if math.isfinite(need) else 'unbounded memory'}"
                              f"{fits} {_budget_text(budget)}")


def check_time(seconds: float, request: str, largest: str | None = None) -> None:
    """Refuse ``request`` if its estimated run time exceeds :func:`time_budget` (same message form)."""
    budget = time_budget()
    if not (seconds <= budget):
        where = f"the {budget:.4g} s time budget" + ("" if os.environ.get(TIME_ENV_VAR, "").strip()
                                                       else f" (${TIME_ENV_VAR} changes it)")
        fits = f"; {largest} fit in" if largest else "; that exceeds"
        est = f"{seconds:.3g} s" if math.isfinite(seconds) else "unbounded time"
        raise ValidationError(f"{request} needs about {est} of work{fits} {where}")
