"""One entry point for demonstrations: ULog (by its magic bytes), NPZ (zip archive or ``.npz``), else CSV."""

from __future__ import annotations

import logging
from collections.abc import Sequence
from pathlib import Path

from aeroprim._checks import check_choice, check_int
from aeroprim._errors import DataError, ValidationError
from aeroprim._files import check_input_file
from aeroprim.io._clean import NAN_POLICIES
from aeroprim.io._csv import load_csv
from aeroprim.io._demonstration import Demonstration
from aeroprim.io._npz import load_npz
from aeroprim.io._ulog import load_ulog
from aeroprim.io._ulog_file import ULOG_MAGIC, is_ulog

__all__ = ["detect_format", "load_demonstration"]

logger = logging.getLogger(__name__)
_ZIP_MAGIC = b"PK\x03\x04"


def detect_format(path: str | Path) -> str:
    """``"ulog"``, ``"npz"`` or ``"csv"`` for a file, from its first bytes and then its suffix.

    A ``.ulg`` file without the ULog magic bytes is refused (DataError), not read as CSV.
    """
    p = check_input_file(path, "a demonstration")
    with p.open("rb") as fh:
        head = fh.read(8)
    if is_ulog(head):
        return "ulog"
    suffix = p.suffix.lower()
    if suffix == ".ulg":
        raise DataError(f"{p}: not a ULog file (expected the magic bytes {ULOG_MAGIC!r} at the start, got {head!r})")
    if head.startswith(_ZIP_MAGIC) or suffix == ".npz":
        return "npz"
    return "csv"


def load_demonstration(
    path: str | Path,
    *,
    topic: str | None = None,
    fields: Sequence[str] | None = None,
    window: str | Sequence[float | None] | None = None,
    resample_hz: float | None = None,
    nan_policy: str = "refuse",
    instance: int = 0,
    time_column: str = "t",
    columns: Sequence[str] | None = None,
    max_gap: float | None = None,
    allow_damaged: bool = False,
) -> Demonstration:
    """Load a demonstration from a PX4 ULog, CSV or NPZ file, cleaned and with a report of its defects.

    Parameters
    ----------
    path : str or Path
    topic : str, optional
        ULog only (required there): the topic, e.g. ``"vehicle_local_position"``.
    fields : sequence of str, optional
        ULog: fields of the topic (or derived ``roll``, ``pitch``, ``yaw``); NPZ: a subset of
        ``state_names``; CSV: the same as ``columns``. A single string is one name (``fields="z"``), not a
        sequence of one-letter names; the same holds for ``columns``.
    window : "start:end" or (start, end), optional
        In seconds of the file's clock (ULog: since ``ulog.start_timestamp``); open ends allowed. The result's
        ``t`` is measured from the window start.
    resample_hz : float, optional
        Resample linearly onto a uniform grid of this rate.
    nan_policy : {"refuse", "drop", "interpolate"}
        What to do with NaN runs in the window: raise DataError, drop those samples, or interpolate
        interior runs (runs at either end are trimmed). Each repair is in ``report``.
    instance : int
        ULog only: the instance (``multi_id`` >= 0) of a topic logged several times. Checked for every
        format: a negative one is refused, and so is any other than 0 for a CSV or NPZ file (which has
        no instances), rather than ignored.
    time_column, columns : str, sequence of str
        CSV only: the time column (``"t"``, falling back to ``"time"``) and the state columns.
    max_gap : float, optional
        Report gaps between samples longer than this (s); default 4 times the median interval.
    allow_damaged : bool
        ULog only: load the intact part of a truncated or corrupt file instead of refusing it (refused
        for CSV and NPZ files rather than ignored).

    Returns
    -------
    Demonstration

    Raises
    ------
    DataError
        Malformed, truncated or foreign file, text in a number column, empty window, refused NaNs.
    UnknownNameError
        A topic, instance, field or column that is not in the file.
    ValidationError
        Bad arguments (window, nan_policy, rates).
    """
    check_choice(nan_policy, "nan_policy", NAN_POLICIES)
    instance = check_int(instance, "instance", minimum=0)
    if isinstance(fields, str):
        fields = [fields]
    if isinstance(columns, str):
        columns = [columns]
    kind = detect_format(path)
    logger.info("loading %s as %s", path, kind)
    if kind == "ulog":
        if columns is not None:
            raise ValidationError("columns: applies to CSV files only; use fields for a ULog topic")
        return load_ulog(
            path,
            topic=topic,
            fields=fields,
            window=window,
            resample_hz=resample_hz,
            nan_policy=nan_policy,
            instance=instance,
            max_gap=max_gap,
            allow_damaged=allow_damaged,
        )
    if topic is not None:
        raise ValidationError(f"topic: applies to ULog files only, {path} is read as {kind.upper()}")
    if instance != 0:
        raise ValidationError(
            f"instance: applies to ULog files only (expected 0 for {path}, read as {kind.upper()}), got {instance}"
        )
    if allow_damaged:
        raise ValidationError(f"allow_damaged: applies to ULog files only, {path} is read as {kind.upper()}")
    if kind == "npz":
        return load_npz(
            path,
            fields=fields if fields is not None else columns,
            window=window,
            resample_hz=resample_hz,
            nan_policy=nan_policy,
            max_gap=max_gap,
        )
    if fields is not None and columns is not None and list(fields) != list(columns):
        raise ValidationError(
            f"fields, columns: give one of them for a CSV file, got {list(fields)} and {list(columns)}"
        )
    return load_csv(
        path,
        columns=columns if columns is not None else fields,
        time_column=time_column,
        window=window,
        resample_hz=resample_hz,
        nan_policy=nan_policy,
        max_gap=max_gap,
    )
