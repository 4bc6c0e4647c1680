"""Plain-data encoding for the library: arrays as raw bytes + dtype + shape, documents as strict JSON.

Nothing here unpickles or evaluates anything: decoding only ever builds numeric arrays of an allowed dtype
and parses JSON.
"""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from aeroprim._errors import DataError, ValidationError
from aeroprim._json import to_json_value

__all__ = ["ALLOWED_DTYPES", "decode_array", "decode_json", "encode_array", "encode_json"]

#: Array element types that may be stored (little-endian, numeric only: no object or void types).
ALLOWED_DTYPES: tuple[str, ...] = ("<f8", "<f4", "<i8", "<i4", "|b1")


def encode_array(value: NDArray[Any], name: str) -> tuple[str, str, bytes]:
    """``(dtype, shape_json, raw little-endian bytes)`` of a numeric array (C order)."""
    arr = np.asarray(value)
    if arr.dtype.kind == "f":
        arr = arr.astype(arr.dtype.newbyteorder("<"), copy=False)
    elif arr.dtype.kind in "iu":
        arr = arr.astype("<i8", copy=False)
    elif arr.dtype.kind == "b":
        arr = arr.astype("|b1", copy=False)
    dtype = arr.dtype.str
    if dtype not in ALLOWED_DTYPES:
        raise ValidationError(f"{name}: expected a numeric array ({', '.join(ALLOWED_DTYPES)}), got dtype {dtype}")
    return dtype, json.dumps(list(arr.shape)), np.ascontiguousarray(arr).tobytes()


def decode_array(dtype: str, shape_json: str, data: bytes, name: str) -> NDArray[Any]:
    """Rebuild an array stored by :func:`encode_array`; a :class:`DataError` if the pieces do not fit."""
    if dtype not in ALLOWED_DTYPES:
        raise DataError(f"array {name!r}: dtype {dtype!r} is not one of {', '.join(ALLOWED_DTYPES)}")
    try:
        shape = json.loads(shape_json)
    except (TypeError, json.JSONDecodeError):
        raise DataError(f"array {name!r}: shape {shape_json!r} is not JSON") from None
    if not isinstance(shape, list) or not all(isinstance(s, int) and not isinstance(s, bool) and s >= 0
                                               for s in shape):
        raise DataError(f"array {name!r}: shape {shape!r} is not a list of non-negative integers")
    dt = np.dtype(dtype)
    expected = math.prod(shape) * dt.itemsize
    if not isinstance(data, (bytes, bytearray, memoryview)) or len(data) != expected:
        got = len(data) if isinstance(data, (bytes, bytearray, memoryview)) else type(data).__name__
        raise DataError(f"array {name!r}: expected {expected} bytes for {dtype} {tuple(shape)}, got {got}")
    return np.frombuffer(bytes(data), dtype=dt).reshape(shape).copy()


def encode_json(value: Any, name: str) -> str | None:
    """Strict JSON text of ``value`` (``None`` stays SQL NULL)."""
    if value is None:
        return None
    return json.dumps(to_json_value(value, name, strict=True), allow_nan=False, sort_keys=True, separators=(",", ":"))


#: Deepest nesting of lists and objects accepted in stored or imported JSON.
MAX_JSON_DEPTH = 64


def check_depth(value: Any, name: str, limit: int = MAX_JSON_DEPTH) -> Any:
    """``value`` unchanged if its lists/objects nest at most ``limit`` deep, else :class:`DataError`.

    Iterative, so a hostile document cannot exhaust the Python stack here.
    """
    stack: list[tuple[Any, int]] = [(value, 0)]
    while stack:
        item, depth = stack.pop()
        if isinstance(item, (dict, list)):
            if depth >= limit:
                raise DataError(f"{name}: JSON nested more than {limit} levels deep")
            children = item.values() if isinstance(item, dict) else item
            stack.extend((child, depth + 1) for child in children)
    return value


def decode_json(text: str | None, name: str) -> Any:
    """Parse stored JSON text (``None`` for SQL NULL); a :class:`DataError` if it is not JSON or too deep."""
    if text is None:
        return None
    try:
        return check_depth(json.loads(text), name)
    except (TypeError, json.JSONDecodeError, RecursionError) as exc:
        what = "nested too deeply" if isinstance(exc, RecursionError) else f"not valid JSON ({exc})"
        raise DataError(f"{name}: stored value is {what}") from None
