"""Demonstrations out, in the NPZ layout :func:`aeroprim.io.load_npz` reads: one layout, one atomic writer.

Every demonstration file aeroprim writes (``save_npz``, the MPC's ``save_demonstration``, the CLI's rollouts)
goes through :func:`npz_arrays` and :func:`aeroprim._atomic.write_npz_atomic`: a synced temporary file renamed
over the target, so a crash leaves the old file or the new one, never half of one.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from aeroprim._atomic import write_npz_atomic
from aeroprim._errors import ShapeError
from aeroprim._json import to_json_value

__all__ = ["npz_arrays", "save_npz"]


def npz_arrays(
    t: ArrayLike,
    y: ArrayLike,
    *,
    yd: ArrayLike | None = None,
    ydd: ArrayLike | None = None,
    u: ArrayLike | None = None,
    state_names: Sequence[str] | None = None,
    units: Sequence[str] | None = None,
    input_names: Sequence[str] | None = None,
    input_units: Sequence[str] | None = None,
    system: str | None = None,
    metadata: Mapping[str, Any] | None = None,
) -> dict[str, NDArray[Any]]:
    """The arrays of a demonstration file (no object arrays: readable with ``allow_pickle=False``).

    Parameters
    ----------
    t : array_like, shape (n,)
        Sample times, s.
    y, yd, ydd : array_like, shape (n, d)
        States and their first and second derivatives.
    u : array_like, shape (n, m) or (n - 1, m), optional
        Inputs (one per interval, or one per sample with the last held).
    state_names, units : sequence of str, length d, optional
    input_names, input_units : sequence of str, length m, optional
    system : str, optional
    metadata : mapping, optional
        Stored as ``metadata_json`` (strict JSON: a non-finite number is a ``ValidationError``).

    Returns
    -------
    dict of str to ndarray
        ``t``, ``y`` (float64) and, when given, ``yd``, ``ydd``, ``u``, the ``np.str_`` arrays ``state_names``,
        ``units``, ``input_names``, ``input_units``, ``system`` (scalar) and ``metadata_json`` (scalar).
    """
    arrays: dict[str, NDArray[Any]] = {"t": np.asarray(t, dtype=np.float64), "y": np.asarray(y, dtype=np.float64)}
    n = arrays["t"].shape[0] if arrays["t"].ndim == 1 else -1
    if n < 0 or arrays["y"].shape[:1] != (n,):
        raise ShapeError(f"t, y: expected shapes (n,) and (n, d), got {arrays['t'].shape} and {arrays['y'].shape}")
    for key, value in (("yd", yd), ("ydd", ydd), ("u", u)):
        if value is not None:
            arrays[key] = np.asarray(value, dtype=np.float64)
    for key, names in (("state_names", state_names), ("units", units), ("input_names", input_names),
                       ("input_units", input_units)):
        if names is not None:
            arrays[key] = np.asarray(list(names), dtype=np.str_)
    if system is not None:
        arrays["system"] = np.asarray(system, dtype=np.str_)
    if metadata is not None:
        text = json.dumps(to_json_value(dict(metadata), "metadata", strict=True), allow_nan=False)
        arrays["metadata_json"] = np.asarray(text, dtype=np.str_)
    return arrays


def save_npz(
    path: str | os.PathLike[str],
    t: ArrayLike,
    y: ArrayLike,
    *,
    yd: ArrayLike | None = None,
    ydd: ArrayLike | None = None,
    u: ArrayLike | None = None,
    state_names: Sequence[str] | None = None,
    units: Sequence[str] | None = None,
    input_names: Sequence[str] | None = None,
    input_units: Sequence[str] | None = None,
    system: str | None = None,
    metadata: Mapping[str, Any] | None = None,
) -> Path:
    """Write a demonstration in the NPZ format read by :func:`load_npz`, atomically.

    Parameters
    ----------
    path : path-like
        The file (written under exactly this name); its directory must exist.
    t, y, yd, ydd, u, state_names, units, input_names, input_units, system, metadata
        As for :func:`npz_arrays`.

    Returns
    -------
    Path
        The file written.
    """
    arrays = npz_arrays(t, y, yd=yd, ydd=ydd, u=u, state_names=state_names, units=units, input_names=input_names,
                        input_units=input_units, system=system, metadata=metadata)
    return write_npz_atomic(path, arrays)
