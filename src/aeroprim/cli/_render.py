"""Human output of the CLI: a two-column rich table per result, readable at 80 columns.

Numbers carry 4 significant digits and their unit; vectors of a few values are written inline with the
units of the states they belong to; longer arrays are summarized (shape, range, first and last); entries
that are ``None`` (not applicable) are left out; nested mappings (e.g. ``provenance``) become indented
rows one level deep, deeper ones are counted (``--json`` has them). ``--json`` prints the same content
unchanged (``_output.emit_json``); only this rendering differs.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

__all__ = ["ELAPSED", "UNITS", "format_duration", "format_number", "format_value", "render_rows"]

#: Units of the result keys the commands share (s, ms, ...); per-state vectors use the states' own units.
UNITS: dict[str, str] = {
    "time": "s", "duration": "s", "t_end": "s", "dt": "s", "blend": "s", "extra_time": "s",
    "solve_ms_median": "ms", "solve_ms_max": "ms", "position_rmse": "m", "max_position_error": "m",
    "final_error": "(norm over x, y in m and beta in rad)", "relative_rmse": "(of the range)",
    "junction_times": "s",
}

#: Keys whose values are vectors over the states (rendered with the state units when they are known).
STATE_VECTORS = frozenset({
    "start", "goal", "final", "final_state", "combined_goal", "intended_goal", "rmse", "max_error",
    "final_velocity", "peak", "trough", "max_step_y", "max_step_yd", "max_step_ydd", "nearest",
    "demo_start_velocity", "forcing_rmse",
})
#: State vectors that are time derivatives: their units are the state units per s (or s^2).
_PER_TIME = {"final_velocity": "/s", "demo_start_velocity": "/s", "max_step_yd": "/s", "max_step_ydd": "/s^2"}

_INLINE = 6
#: Nested mappings deeper than this are counted, not listed (provenance metadata, solver settings).
_MAX_DEPTH = 1


def format_number(value: float | int) -> str:
    """4 significant digits (integers as they are); ``nan``/``inf`` spelled out."""
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int):
        return str(value)
    v = float(value)
    if not math.isfinite(v):
        return str(v)
    text = f"{v:.4g}"
    return "0" if text == "-0" else text


#: The unit of a time something took (keys ending ``_seconds``: stage and wall times): said in us, ms or s.
ELAPSED = "elapsed s"


def format_duration(seconds: float) -> str:
    """A time something took, for a person: 3 significant digits in us, ms or s (``10.9 us``, ``1.09 ms``, ``12 s``).

    Whole seconds from 1,000 s on (``1234 s``); ``nan``/``inf`` spelled out.
    """
    v = float(seconds)
    if not math.isfinite(v):
        return f"{v} s"
    rounded = abs(float(f"{v:.3g}"))
    if rounded == 0.0:
        return "0 s"
    if rounded >= 1000.0:
        return f"{v:.0f} s"
    scale, unit = (1.0, "s") if rounded >= 1.0 else (1e3, "ms") if rounded >= 1e-3 else (1e6, "us")
    text = f"{v * scale:.3g}"
    return f"{'0' if text == '-0' else text} {unit}"


def _flat(value: Any) -> list[Any] | None:
    """A list of numbers from a (nested) list, tuple or array, or None if it is not numeric."""
    try:
        import numpy as np

        arr = np.asarray(value)
    except Exception:
        return None
    if arr.dtype.kind not in "biuf" or arr.size == 0:
        return None
    return [arr.shape, arr.ravel().tolist()]


def _array_summary(shape: tuple[int, ...], flat: list[float], units: str) -> str:
    u = f" {units}" if units else ""
    lo, hi = min(flat), max(flat)
    first, last = format_number(flat[0]), format_number(flat[-1])
    return (f"shape {tuple(shape)}, range [{format_number(lo)}, {format_number(hi)}]{u}, "
            f"first {first}, last {last}")


def format_value(key: str, value: Any, state_units: Sequence[str] | None = None,
                 units: Mapping[str, str] | None = None) -> str:
    """The text of one result entry (see the module notes); ``units`` overrides :data:`UNITS` by key."""
    unit = (units or {}).get(key, UNITS.get(key, ""))
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, (int, float)) or (type(value).__module__ == "numpy" and getattr(value, "ndim", 1) == 0):
        number = value.item() if hasattr(value, "item") else value
        if unit == ELAPSED:
            return format_duration(number)
        return format_number(number) + (f" {unit}" if unit else "")
    unit = "s" if unit == ELAPSED else unit
    if isinstance(value, (str, Path)):
        return str(value)
    if isinstance(value, (list, tuple)):
        if not value:
            return "none"
        if all(isinstance(v, str) for v in value):
            return ", ".join(value)
        if any(v is None for v in value) and all(v is None or isinstance(v, (int, float)) for v in value):
            return "(" + ", ".join("-" if v is None else format_number(v) for v in value) + ")"
    parsed = _flat(value)
    if parsed is None:
        return str(value)
    shape, flat = parsed
    if len(shape) == 1 and len(flat) <= _INLINE:
        su = [f"{u}{_PER_TIME.get(key, '')}" if u else u for u in (state_units or ())]
        if key in STATE_VECTORS and len(su) == len(flat):
            return "(" + ", ".join(f"{format_number(v)} {u}".rstrip() for v, u in zip(flat, su, strict=True)) + ")"
        return "(" + ", ".join(format_number(v) for v in flat) + ")" + (f" {unit}" if unit else "")
    return _array_summary(shape, flat, unit)


#: Unit suffixes of --json keys (``clearance_m``, ``wind_m_s``, ``peak_beta_deg``): in a table the unit follows
#: the number instead ("clearance 0.154 m"); longest first, so ``_m_s`` is m/s, not s.
_KEY_UNITS: tuple[tuple[str, str], ...] = (
    ("_m_s", "m/s"), ("_seconds", ELAPSED), ("_deg", "deg"), ("_ms", "ms"), ("_m", "m"), ("_s", "s"),
)


#: Unit words that may also sit inside a key (``solve_ms_median``): said after the number, not in the label.
_INNER_UNITS = {"_ms_": "ms", "_deg_": "deg", "_seconds_": "s"}


def _key_unit(key: str) -> tuple[str, str] | None:
    """``(name without the suffix, unit)`` for a key ending in a unit suffix (or with one of the unambiguous unit
    words inside it, ``solve_ms_median`` -> ``solve_median``), else None."""
    for suffix, unit in _KEY_UNITS:
        if key.endswith(suffix) and len(key) > len(suffix):
            return key[: -len(suffix)], unit
    for word, unit in _INNER_UNITS.items():
        if word in key:
            return key.replace(word, "_", 1), unit
    return None


def _with_key_unit(key: str, value: Any, state_units: Sequence[str] | None,
                   units: Mapping[str, str] | None) -> tuple[str, str]:
    """The label and text of a number (or numeric vector), its key's unit suffix moved after the number."""
    text = format_value(key, value, state_units, units)
    found = _key_unit(key)
    if found is None or isinstance(value, (bool, str)) or _flat(value) is None:
        return key, text
    name, unit = found
    if text != format_value(key, value):  # a unit is already given (e.g. "deg/s" for peak_w_deg): keep it
        return (name, text) if unit in text else (key, text)
    return name, format_value(key, value, state_units, {**(units or {}), key: unit})


def render_rows(obj: Mapping[str, Any], state_units: Sequence[str] | None = None,
                units: Mapping[str, str] | None = None, indent: int = 0) -> list[tuple[str, str]]:
    """``(label, text)`` rows of ``obj``: ``None`` left out, nested mappings indented under their key.

    A key's unit suffix (``_m``, ``_s``, ``_m_s``, ``_deg``, ``_ms``, ``_seconds``) is said once, after the number;
    a mapping under such a key (``planning_seconds``) gives its numbers that unit. Times under ``_seconds`` (what a
    stage took) are said in us, ms or s (:func:`format_duration`).
    """
    rows: list[tuple[str, str]] = []
    pad = "  " * indent
    for key, value in obj.items():
        if value is None:
            continue
        name, text = _with_key_unit(str(key), value, state_units, units)
        label = pad + name.replace("_", " ")
        if isinstance(value, Mapping) and indent >= _MAX_DEPTH:
            rows.append((label, f"{len(value)} entries (--json shows them)"))
            continue
        if isinstance(value, Mapping):
            found = _key_unit(str(key))
            sub_units = dict(units or {})
            if found is not None:
                label = pad + found[0].replace("_", " ")
                sub_units.update({str(k): found[1] for k in value if str(k) not in sub_units})
            sub = render_rows(value, state_units, sub_units, indent + 1)
            if sub:
                rows.append((label, ""))
                rows.extend(sub)
            continue
        if isinstance(value, (list, tuple)) and value and all(isinstance(v, Mapping) for v in value):
            rows.append((label, f"{len(value)} entries"))
            continue
        rows.append((label, text))
    return rows
