"""Demonstrations in NPZ archives, read with ``allow_pickle=False`` always (loading never runs code).

Arrays: ``t`` (n,) seconds; ``y`` (n,) or (n, d); optional ``yd``, ``ydd`` shaped like ``y``; optional ``u``
(n, m) or (n - 1, m) (one input per interval, held over the last sample); optional string arrays
``state_names`` (d,), ``units`` (d,), ``system`` (scalar); optional ``metadata_json`` (a JSON object as a
scalar string, e.g. the MPC setup that produced the trajectory); optional ``input_names``, ``input_units``.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from aeroprim._errors import DataError, UnknownNameError
from aeroprim._files import check_npz_file
from aeroprim.io._clean import clean_series
from aeroprim.io._demonstration import Demonstration
from aeroprim.io._window import parse_window, window_json, window_offset

__all__ = ["load_npz"]

_NUMERIC = "biuf"


def _read(path: str) -> dict[str, NDArray[Any]]:
    check_npz_file(path, "a demonstration")
    try:
        archive = np.load(path, allow_pickle=False)
        if isinstance(archive, np.ndarray):
            raise DataError(f"{path}: expected an .npz archive, got a single .npy array")
        with archive:
            return {k: archive[k] for k in archive.files}
    except (DataError, FileNotFoundError, IsADirectoryError, PermissionError):
        raise
    except Exception as exc:  # zipfile, pickle refusals, format errors: all a bad file
        raise DataError(
            f"{path}: not a readable NPZ archive (allow_pickle=False): {type(exc).__name__}: {exc}"
        ) from None


def _numeric(arrays: Mapping[str, NDArray[Any]], key: str, path: str) -> NDArray[np.float64]:
    arr = arrays[key]
    if arr.dtype.kind not in _NUMERIC:
        raise DataError(f"{path}: array {key!r}: expected numbers, got dtype {arr.dtype}")
    return np.asarray(arr, dtype=np.float64)


def _strings(arrays: Mapping[str, NDArray[Any]], key: str, path: str, size: int | None) -> tuple[str, ...] | None:
    if key not in arrays:
        return None
    arr = arrays[key]
    if arr.dtype.kind not in "US":
        raise DataError(f"{path}: array {key!r}: expected strings, got dtype {arr.dtype}")
    items = tuple(str(v) for v in np.atleast_1d(arr).ravel())
    if size is not None and len(items) != size:
        raise DataError(f"{path}: array {key!r}: expected {size} string(s) (columns of y), got {len(items)}")
    return items


def load_npz(
    path: str | Path,
    *,
    fields: Sequence[str] | None = None,
    window: str | Sequence[float | None] | None = None,
    resample_hz: float | None = None,
    nan_policy: str = "refuse",
    max_gap: float | None = None,
) -> Demonstration:
    """Read an NPZ demonstration (format in the module docstring).

    Parameters
    ----------
    path : str or Path
    fields : sequence of str, optional
        Subset of ``state_names`` to keep (default all).
    window, resample_hz, nan_policy, max_gap
        As for :func:`aeroprim.io.load_demonstration`; times in the file's clock.

    Returns
    -------
    Demonstration
    """
    path = str(path)
    win = parse_window(window)
    arrays = _read(path)
    for key in ("t", "y"):
        if key not in arrays:
            raise DataError(f"{path}: missing array {key!r}; arrays present: {', '.join(sorted(arrays)) or 'none'}")
    t = _numeric(arrays, "t", path)
    if t.ndim != 1:
        raise DataError(f"{path}: array 't': expected shape (n,), got {t.shape}")
    n = t.size
    y = _numeric(arrays, "y", path)
    y = y.reshape(n, 1) if y.shape == (n,) else y
    if y.ndim != 2 or y.shape[0] != n:
        raise DataError(f"{path}: array 'y': expected shape ({n},) or ({n}, d), got {y.shape}")
    d = y.shape[1]
    blocks = [y]
    derivs: dict[str, int] = {}
    for key in ("yd", "ydd"):
        if key in arrays:
            arr = _numeric(arrays, key, path).reshape(y.shape) if arrays[key].size == y.size else None
            if arr is None:
                raise DataError(f"{path}: array {key!r}: expected the shape of y {y.shape}, got {arrays[key].shape}")
            derivs[key] = len(blocks)
            blocks.append(arr)
    u_held = False
    if "u" in arrays:
        u = _numeric(arrays, "u", path)
        u = u.reshape(-1, 1) if u.ndim == 1 else u
        if u.ndim != 2 or u.shape[0] not in (n, n - 1):
            raise DataError(f"{path}: array 'u': expected {n} or {n - 1} rows, got shape {u.shape}")
        if u.shape[0] == n - 1:
            u, u_held = np.vstack([u, u[-1:]]), True
        derivs["u"] = len(blocks)
        blocks.append(u)
    names = _strings(arrays, "state_names", path, d) or tuple(f"y{j}" for j in range(d))
    units = _strings(arrays, "units", path, d) or ("",) * d
    system_items = _strings(arrays, "system", path, 1)
    meta_items = _strings(arrays, "metadata_json", path, 1)
    input_names = _strings(arrays, "input_names", path, None)
    input_units = _strings(arrays, "input_units", path, None)
    file_meta: Any = None
    if meta_items is not None:
        try:
            file_meta = json.loads(meta_items[0])
        except json.JSONDecodeError as exc:
            raise DataError(f"{path}: array 'metadata_json': not valid JSON ({exc})") from None
    keep = list(range(d)) if fields is None else []
    for f in fields or ():
        if f not in names:
            raise UnknownNameError(f"fields: {f!r} is not a state of {path}; state_names: {', '.join(names)}")
        keep.append(names.index(f))
    values = np.hstack(blocks)
    labels = list(names)
    for key in derivs:
        labels += [f"u[{j}]" for j in range(blocks[-1].shape[1])] if key == "u" else [f"{key}[{m}]" for m in names]
    cleaned = clean_series(
        t,
        values,
        labels,
        window=win,
        nan_policy=nan_policy,
        max_gap=max_gap,
        resample_hz=resample_hz,
        what=path,
        clock="file time",
    )
    out = cleaned.values
    offset = window_offset(win)

    def block(key: str) -> NDArray[np.float64] | None:
        if key not in derivs:
            return None
        i = derivs[key]
        return out[:, i * d : (i + 1) * d][:, keep] if key != "u" else out[:, i * d :]

    metadata: dict[str, Any] = {
        "format": "npz",
        "fields": [names[j] for j in keep],
        "arrays": sorted(arrays),
        "window": window_json(win),
        "t_offset": offset,
        "clock": "file time",
        "data_span": [float(cleaned.t[0]), float(cleaned.t[-1])],
        "nan_policy": nan_policy,
        "max_gap": max_gap,
        "resample_hz": resample_hz,
        "u_held_last": u_held,
        "file_metadata": file_meta,
        "input_names": list(input_names) if input_names else None,
        "input_units": list(input_units) if input_units else None,
        "repairs": [e.detail for e in cleaned.report if e.action != "reported"],
    }
    return Demonstration(
        t=cleaned.t - offset,
        y=out[:, :d][:, keep],
        yd=block("yd"),
        ydd=block("ydd"),
        state_names=tuple(names[j] for j in keep),
        units=tuple(units[j] for j in keep),
        system=system_items[0] if system_items else None,
        source=path,
        sha256=hashlib.sha256(Path(path).read_bytes()).hexdigest(),
        metadata=metadata,
        report=cleaned.report,
        u=block("u"),
    )
