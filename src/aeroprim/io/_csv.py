"""Demonstrations from CSV files.

Format: optional comment lines starting with ``#``; a header row of column names, each optionally with its
unit in brackets (``z[m]``, ``roll[rad]``); one row per sample. The delimiter (comma, semicolon or tab) is
detected. The time column is ``time_column`` (default ``t``, else ``time``); a time unit of ``ms``, ``us``
or ``ns`` is converted to seconds, a column in ``deg`` to radians. Empty cells and ``nan`` / ``NA`` are
missing values (then ``nan_policy`` applies); any other text in a number column is refused, naming the
column and the line.
"""

from __future__ import annotations

import csv
import hashlib
import math
import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from aeroprim._budget import check_memory, format_bytes, memory_budget
from aeroprim._errors import DataError, UnknownNameError, ValidationError
from aeroprim._files import check_input_file
from aeroprim.io._clean import clean_series
from aeroprim.io._demonstration import Demonstration
from aeroprim.io._window import parse_window, window_json, window_offset

__all__ = ["load_csv", "split_header"]

_UNIT = re.compile(r"^\s*(.*?)\s*\[\s*(.*?)\s*\]\s*$")
_MISSING = {"", "nan", "na", "n/a", "null", "none"}
_TIME_SCALE = {"": 1.0, "s": 1.0, "ms": 1e-3, "us": 1e-6, "µs": 1e-6, "ns": 1e-9}


def split_header(cell: str) -> tuple[str, str]:
    """``"z[m]"`` -> ``("z", "m")``; ``"z"`` -> ``("z", "")``."""
    m = _UNIT.match(cell)
    return (m.group(1), m.group(2)) if m else (cell.strip(), "")


def _numbers(cells: list[str], name: str, lines: list[int], path: str) -> NDArray[np.float64]:
    out = np.empty(len(cells))
    for i, cell in enumerate(cells):
        text = cell.strip()
        if text.lower() in _MISSING:
            out[i] = math.nan
            continue
        try:
            out[i] = float(text)
        except ValueError:
            raise DataError(f"{path}: column {name!r}, line {lines[i]}: expected a number, got {text!r}") from None
    return out


#: Bytes of memory that parsing one byte of CSV text takes (measured: 17 for three short columns; doubled).
_PARSE_BYTES_PER_BYTE = 40


def _read_rows(path: str) -> tuple[list[str], list[list[str]], list[int]]:
    size = check_input_file(path, "a demonstration").stat().st_size
    largest = memory_budget() // _PARSE_BYTES_PER_BYTE
    check_memory(float(size) * _PARSE_BYTES_PER_BYTE, f"{path}: a CSV file of {format_bytes(size)}",
                 f"at most {format_bytes(largest)} of CSV text")
    try:
        text = Path(path).read_text(encoding="utf-8-sig")
    except UnicodeDecodeError as exc:
        raise DataError(f"{path}: not a text (UTF-8) CSV file: {exc}") from None
    numbered = [(i + 1, ln) for i, ln in enumerate(text.splitlines()) if ln.strip() and not ln.lstrip().startswith("#")]
    if not numbered:
        raise DataError(f"{path}: empty CSV file (no header row)")
    try:
        dialect: Any = csv.Sniffer().sniff(numbered[0][1], delimiters=",;\t")
    except csv.Error:
        dialect = csv.excel
    rows = list(csv.reader([ln for _, ln in numbered], dialect))
    header, body = rows[0], rows[1:]
    lines = [n for n, _ in numbered[1:]]
    for row, n in zip(body, lines, strict=True):
        if len(row) != len(header):
            raise DataError(f"{path}: line {n} has {len(row)} field(s), expected {len(header)} as in the header")
    return header, body, lines


def load_csv(
    path: str | Path,
    *,
    columns: Sequence[str] | None = None,
    time_column: str = "t",
    window: str | Sequence[float | None] | None = None,
    resample_hz: float | None = None,
    nan_policy: str = "refuse",
    max_gap: float | None = None,
    system: str | None = None,
) -> Demonstration:
    """Read a CSV file as a demonstration.

    Parameters
    ----------
    path : str or Path
    columns : sequence of str, optional
        State columns (names without units); default every column except the time column.
    time_column : str
        Name of the time column; the default ``"t"`` falls back to ``"time"``.
    window, resample_hz, nan_policy, max_gap
        As for :func:`aeroprim.io.load_demonstration`; times in the file's clock.
    system : str, optional
        The vehicle model the data belong to, recorded in the result.

    Returns
    -------
    Demonstration
    """
    path = str(path)
    win = parse_window(window)
    data = Path(path).read_bytes()
    header, body, lines = _read_rows(path)
    parsed = [split_header(h) for h in header]
    names = [n for n, _ in parsed]
    if len(set(names)) != len(names):
        dup = sorted({n for n in names if names.count(n) > 1})
        raise DataError(f"{path}: duplicate column name(s) in the header: {', '.join(dup)}")
    tcol = time_column if time_column in names or time_column != "t" else "time"
    if tcol not in names:
        raise UnknownNameError(f"time_column: {time_column!r} is not a column of {path}; columns: {', '.join(names)}")
    chosen = [n for n in names if n != tcol] if columns is None else list(columns)
    if not chosen:
        raise DataError(f"{path}: no state column besides the time column {tcol!r}")
    for c in chosen:
        if c not in names or c == tcol:
            raise UnknownNameError(f"columns: {c!r} is not a state column of {path}; columns: {', '.join(names)}")
    if len(body) < 2:
        raise DataError(f"{path}: expected at least 2 data rows, got {len(body)}")
    t_unit = parsed[names.index(tcol)][1]
    if t_unit not in _TIME_SCALE:
        raise ValidationError(f"{path}: time unit {t_unit!r} of column {tcol!r}: expected one of s, ms, us, ns")
    t = _numbers([r[names.index(tcol)] for r in body], tcol, lines, path) * _TIME_SCALE[t_unit]
    values = np.stack([_numbers([r[names.index(c)] for r in body], c, lines, path) for c in chosen], axis=-1)
    units = [parsed[names.index(c)][1] for c in chosen]
    converted = [c for c, u in zip(chosen, units, strict=True) if u == "deg"]
    for j, u in enumerate(units):
        if u == "deg":
            values[:, j] = np.radians(values[:, j])
            units[j] = "rad"
    cleaned = clean_series(
        t,
        values,
        [f"column {c!r}" for c in chosen],
        window=win,
        nan_policy=nan_policy,
        max_gap=max_gap,
        resample_hz=resample_hz,
        what=path,
        clock="file time",
    )
    offset = window_offset(win)
    metadata: dict[str, Any] = {
        "format": "csv",
        "columns": chosen,
        "time_column": tcol,
        "time_unit": t_unit or "s",
        "window": window_json(win),
        "t_offset": offset,
        "clock": "file time",
        "data_span": [float(cleaned.t[0]), float(cleaned.t[-1])],
        "nan_policy": nan_policy,
        "max_gap": max_gap,
        "resample_hz": resample_hz,
        "converted_deg_to_rad": converted,
        "repairs": [e.detail for e in cleaned.report if e.action != "reported"],
    }
    return Demonstration(
        t=cleaned.t - offset,
        y=cleaned.values,
        yd=None,
        ydd=None,
        state_names=tuple(chosen),
        units=tuple(units),
        system=system,
        source=path,
        sha256=hashlib.sha256(data).hexdigest(),
        metadata=metadata,
        report=cleaned.report,
    )
