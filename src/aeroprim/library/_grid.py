"""Goal (and start) grids of a library build: ``x=-1.5:1.5:13,y=-1.5:1.5:13,beta=-3.14:3.14:8`` or a file.

A range ``name=low:high:count`` gives ``count`` evenly spaced values from ``low`` to ``high`` inclusive
(``numpy.linspace``); ``name=value`` is one value. Every state of the system must be named once; the grid is
their Cartesian product, the first state varying slowest. A ``.csv`` file (a header row naming the states, then
one point per row) or an ``.npz`` file (array ``goals`` or ``starts``, or its only array, shape (n, n_states))
lists points directly. Loading an NPZ never unpickles.
"""

from __future__ import annotations

import csv
import itertools
import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from aeroprim._errors import DataError, ShapeError, ValidationError

__all__ = ["MAX_GRID_POINTS", "parse_grid"]

FloatArray = NDArray[np.float64]

#: Largest grid a build accepts (10^6 points); larger ones are refused before anything is computed.
MAX_GRID_POINTS = 1_000_000


def _number(text: str, what: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise ValidationError(f"{what}: expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise ValidationError(f"{what}: expected a finite number, got {text!r}")
    return value


def _axis(name: str, spec: str, what: str) -> FloatArray:
    parts = spec.split(":")
    if len(parts) == 1:
        return np.array([_number(parts[0], f"{what} {name}")])
    if len(parts) != 3:
        raise ValidationError(f"{what}: expected {name}=low:high:count or {name}=value, got {name}={spec!r}")
    low, high = _number(parts[0], f"{what} {name} low"), _number(parts[1], f"{what} {name} high")
    try:
        count = int(parts[2])
    except ValueError:
        raise ValidationError(f"{what}: expected an integer count in {name}={spec!r}, got {parts[2]!r}") from None
    if count < 1:
        raise ValidationError(f"{what}: expected a count >= 1 in {name}={spec!r}, got {count}")
    if count > 1 and not low < high:
        raise ValidationError(f"{what}: expected low < high in {name}={spec!r}")
    if count == 1 and low != high:
        raise ValidationError(f"{what}: a count of 1 needs low == high in {name}={spec!r}")
    return np.linspace(low, high, count)


def _from_spec(text: str, state_names: Sequence[str], what: str) -> FloatArray:
    axes: dict[str, FloatArray] = {}
    for item in text.split(","):
        item = item.strip()
        if "=" not in item:
            raise ValidationError(f"{what}: expected name=low:high:count items separated by commas, got {item!r}")
        name, spec = (s.strip() for s in item.split("=", 1))
        if name not in state_names:
            raise ValidationError(f"{what}: unknown state {name!r}; the states are {', '.join(state_names)}")
        if name in axes:
            raise ValidationError(f"{what}: state {name!r} is given twice")
        axes[name] = _axis(name, spec, what)
    missing = [n for n in state_names if n not in axes]
    if missing:
        raise ValidationError(f"{what}: missing state(s) {', '.join(missing)} (give a value, e.g. "
                              f"{missing[0]}=0, or a range)")
    n_points = math.prod(axes[n].size for n in state_names)
    if n_points > MAX_GRID_POINTS:
        raise ValidationError(f"{what}: {n_points} points exceed the limit of {MAX_GRID_POINTS}")
    rows = itertools.product(*(axes[n] for n in state_names))
    return np.array(list(rows), dtype=np.float64).reshape(n_points, len(state_names))


def _from_csv(path: Path, state_names: Sequence[str], what: str) -> FloatArray:
    with path.open(newline="") as fh:
        rows = list(csv.reader(fh))
    if not rows:
        raise DataError(f"{what}: {path} is empty")
    header = [h.strip() for h in rows[0]]
    if sorted(header) != sorted(state_names):
        raise DataError(f"{what}: {path} must have a header naming the states {', '.join(state_names)}, "
                        f"got {', '.join(header)}")
    order = [header.index(n) for n in state_names]
    out = []
    for i, row in enumerate(rows[1:], start=2):
        if not any(c.strip() for c in row):
            continue
        if len(row) != len(header):
            raise DataError(f"{what}: {path} line {i}: expected {len(header)} values, got {len(row)}")
        out.append([_number(row[j].strip(), f"{what} {path} line {i}") for j in order])
    return np.array(out, dtype=np.float64).reshape(len(out), len(state_names))


def _from_npz(path: Path, state_names: Sequence[str], what: str, key: str) -> FloatArray:
    try:
        with np.load(path, allow_pickle=False) as archive:
            files = list(getattr(archive, "files", []))
            if not files:
                raise DataError(f"{what}: {path} is not an .npz archive of arrays")
            name = key if key in files else (files[0] if len(files) == 1 else None)
            if name is None:
                raise DataError(f"{what}: {path} has arrays {files}; expected one named {key!r}")
            arr = np.asarray(archive[name])
    except (OSError, ValueError) as exc:
        raise DataError(f"{what}: {path} is not a readable NPZ archive ({exc})") from None
    if arr.dtype.kind not in "fiu":
        raise DataError(f"{what}: {path}: expected a numeric array, got dtype {arr.dtype}")
    if arr.ndim != 2 or arr.shape[1] != len(state_names):
        raise ShapeError(f"{what}: {path}: expected shape (n, {len(state_names)}) for states "
                         f"{', '.join(state_names)}, got {arr.shape}")
    out = arr.astype(np.float64)
    if not np.all(np.isfinite(out)):
        raise DataError(f"{what}: {path} contains non-finite values")
    return out


def parse_grid(spec: str | Path, state_names: Sequence[str], *, what: str = "goals") -> FloatArray:
    """Points of a grid spec or file.

    Parameters
    ----------
    spec : str or Path
        ``name=low:high:count,...`` for every state, or a path to a ``.csv`` / ``.npz`` file.
    state_names : sequence of str
        The system's states, in order (e.g. ``("x", "y", "beta")``).
    what : str
        Name used in error messages (``"goals"``, ``"starts"``), and the NPZ array looked for.

    Returns
    -------
    ndarray, shape (n_points, n_states)
        At least one point; duplicates removed (first occurrence kept, order otherwise unchanged).
    """
    text = str(spec).strip()
    path = Path(text).expanduser()
    if path.suffix.lower() in (".csv", ".npz"):
        if not path.is_file():
            raise FileNotFoundError(f"{what}: no such file: {path}")
        points = (_from_csv(path, state_names, what) if path.suffix.lower() == ".csv"
                  else _from_npz(path, state_names, what, what))
    else:
        points = _from_spec(text, state_names, what)
    if points.shape[0] == 0:
        raise ValidationError(f"{what}: expected at least one point, got none")
    _, first = np.unique(points, axis=0, return_index=True)
    return np.ascontiguousarray(points[np.sort(first)])
