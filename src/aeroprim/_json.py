"""Plain JSON values from numpy arrays and scalars, tuples, mappings, dataclasses, paths and dates: one encoder.

Two modes, because two kinds of output need them:

- lenient (``strict=False``, the CLI's ``--json`` and ``results.json``): non-finite floats become ``None`` (so the
  text is strict JSON) and mapping keys are turned into strings;
- strict (``strict=True``, what the maneuver library stores or exports): a non-finite float or a non-string key is
  a :class:`~aeroprim._errors.ValidationError` naming the path to the entry, e.g. ``provenance['mpc'][2]``.

Anything JSON cannot hold (a function, an arbitrary object) is a :class:`ValidationError` in both modes.
numpy is imported when a value is converted, not when this module is (the CLI's start-up stays fast).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, is_dataclass
from datetime import date, datetime
from pathlib import Path
from typing import Any

from aeroprim._errors import ValidationError

__all__ = ["to_json_value"]


def to_json_value(value: Any, name: str = "value", *, strict: bool = False) -> Any:
    """``value`` as nested ``dict``/``list``/``str``/``int``/``float``/``bool``/``None``.

    Parameters
    ----------
    value : object
        numpy arrays (any shape) and scalars, mappings, lists/tuples, dataclass instances, paths, dates and
        datetimes (ISO 8601 text), and the plain JSON types.
    name : str
        What ``value`` is, for error messages; nested entries are named ``name[key]`` / ``name[i]``.
    strict : bool
        Refuse non-finite floats and non-string keys instead of converting them (see the module docstring).

    Returns
    -------
    object
        A value ``json.dumps(..., allow_nan=False)`` accepts.
    """
    import numpy as np

    if value is None or isinstance(value, str):
        return value
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        f = float(value)
        if math.isfinite(f):
            return f
        if strict:
            raise ValidationError(f"{name}: expected finite numbers (strict JSON), got {f}")
        return None
    if isinstance(value, np.ndarray):
        return to_json_value(value.tolist(), name, strict=strict)
    if is_dataclass(value) and not isinstance(value, type):
        return to_json_value(asdict(value), name, strict=strict)
    if isinstance(value, Mapping):
        out: dict[str, Any] = {}
        for k, v in value.items():
            if strict and not isinstance(k, str):
                raise ValidationError(f"{name}: expected string keys, got {k!r}")
            out[str(k)] = to_json_value(v, f"{name}[{k!r}]", strict=strict)
        return out
    if isinstance(value, (list, tuple)):
        return [to_json_value(v, f"{name}[{i}]", strict=strict) for i, v in enumerate(value)]
    if isinstance(value, Path):
        return str(value)
    if isinstance(value, (datetime, date)):
        return value.isoformat()
    raise ValidationError(f"{name}: expected JSON-compatible data, got {type(value).__name__}")
