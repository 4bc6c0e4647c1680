"""Primitives to and from plain data: a JSON-safe description plus named float arrays (never pickle).

``dmp_to_record`` / ``dmp_from_record`` are what files and the maneuver library store; ``save_dmp`` /
``load_dmp`` write and read one primitive as an ``.npz`` file (``allow_pickle=False``).
"""

from __future__ import annotations

import json
import os
import zipfile
from dataclasses import asdict, fields
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from aeroprim._atomic import write_npz_atomic
from aeroprim._errors import DataError, ValidationError
from aeroprim._files import check_npz_file
from aeroprim.primitives._dmp import DMP
from aeroprim.primitives._params import DMPParams

__all__ = ["FORMAT", "FORMAT_VERSION", "dmp_from_record", "dmp_to_record", "load_dmp", "save_dmp"]

FORMAT = "aeroprim.dmp"
FORMAT_VERSION = 1
_ARRAYS = ("weights", "start", "goal", "demo_amplitude", "demo_range")


def dmp_to_record(dmp: DMP) -> tuple[dict[str, Any], dict[str, NDArray[np.float64]]]:
    """Split a primitive into a JSON-safe description and its float arrays."""
    meta = {
        "format": FORMAT,
        "version": FORMAT_VERSION,
        "duration": dmp.duration,
        "params": asdict(dmp.params),
        "state_names": list(dmp.state_names),
        "units": list(dmp.units),
    }
    arrays = {name: np.asarray(getattr(dmp, name), dtype=np.float64) for name in _ARRAYS}
    return meta, arrays


def dmp_from_record(meta: dict[str, Any], arrays: dict[str, NDArray[Any]]) -> DMP:
    """Rebuild a primitive from :func:`dmp_to_record`'s output; a clear :class:`DataError` if it does not fit.

    Parameters
    ----------
    meta : dict
        The JSON-safe description (format, version, duration, params, state names, units).
    arrays : dict of str to ndarray
        ``weights`` (n_dims, n_basis), ``start``, ``goal``, ``demo_amplitude``, ``demo_range`` (n_dims,).
    """
    if meta.get("format") != FORMAT:
        raise DataError(f"not an aeroprim primitive: format {meta.get('format')!r}, expected {FORMAT!r}")
    version = meta.get("version")
    if not isinstance(version, int) or version > FORMAT_VERSION:
        raise DataError(f"primitive format version {version!r} is newer than this aeroprim reads ({FORMAT_VERSION})")
    missing = [n for n in _ARRAYS if n not in arrays]
    if missing:
        raise DataError(f"primitive record lacks array(s) {', '.join(missing)}")
    known = {f.name for f in fields(DMPParams)}
    raw = meta.get("params")
    if not isinstance(raw, dict) or set(raw) - known:
        raise DataError(f"primitive record has invalid params: {raw!r}")
    try:
        params = DMPParams(**raw)
        return DMP(
            params=params,
            duration=float(meta["duration"]),
            state_names=tuple(str(s) for s in meta.get("state_names", [])),
            units=tuple(str(s) for s in meta.get("units", [])),
            **{name: np.asarray(arrays[name], dtype=np.float64) for name in _ARRAYS},
        )
    except (KeyError, TypeError, ValueError) as exc:
        raise DataError(f"primitive record is invalid: {exc}") from None


def save_dmp(path: str | os.PathLike[str], dmp: DMP, *, system: str | None = None) -> Path:
    """Write ``dmp`` to ``path`` (``.npz``) atomically: a crash leaves the old file or the new one, never half.

    Parameters
    ----------
    path : str or PathLike
        Target ``.npz`` file; its directory must exist.
    dmp : DMP
    system : str, optional
        The vehicle the primitive was made for (``"uav2d"``, ...), recorded in the file's metadata so that the
        commands reading it check the right limits; :func:`load_dmp` ignores it.
    """
    if not isinstance(dmp, DMP):
        raise ValidationError(f"dmp: expected an aeroprim.primitives.DMP, got {type(dmp).__name__}")
    meta, arrays = dmp_to_record(dmp)
    if system is not None:
        meta["system"] = str(system)
    return write_npz_atomic(path, {"meta": np.str_(json.dumps(meta)), **arrays})


def load_dmp(path: str | os.PathLike[str]) -> DMP:
    """Read a primitive written by :func:`save_dmp`. Never unpickles: a foreign or corrupt file is a DataError."""
    check_npz_file(path, "a primitive file")
    try:
        with np.load(Path(path), allow_pickle=False) as data:
            if "meta" not in data.files:
                raise DataError(f"{path}: not an aeroprim primitive file (no 'meta' entry)")
            meta = json.loads(str(data["meta"]))
            arrays = {name: data[name] for name in data.files if name != "meta"}
    except (zipfile.BadZipFile, ValueError, EOFError, json.JSONDecodeError) as exc:
        if isinstance(exc, DataError):
            raise
        raise DataError(f"{path}: not a readable aeroprim primitive file ({exc})") from None
    if not isinstance(meta, dict):
        raise DataError(f"{path}: primitive metadata is not an object")
    return dmp_from_record(meta, arrays)
