"""Opening a PX4 ULog file with pyulog, safely: typed errors, no stray output, damage detected.

pyulog reads what it can and is quiet about a file that ends inside a message (a log cut by a power loss
or a partial copy); on garbage it may raise assorted exceptions or print to stdout. Here every failure
becomes a :class:`~aeroprim.DataError` naming the file, whatever pyulog prints goes to the log, and the
message framing (3-byte headers ``uint16 size, uint8 type`` after the 16-byte file header) is walked to
find where a truncated file ends.
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import logging
import struct
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from aeroprim._errors import DataError, UnknownNameError
from aeroprim._files import check_input_file

__all__ = ["ULOG_MAGIC", "ULogFile", "is_ulog", "log_times", "open_ulog", "topic_data"]

logger = logging.getLogger(__name__)

#: The first 7 bytes of every ULog file ("ULog", 0x01, 0x12, 0x35); byte 8 is the version.
ULOG_MAGIC = b"ULog\x01\x12\x35"
_HEADER_SIZE = 16
_SECTION_END = {ord("A"), ord("L"), ord("C")}
_DEFINITION_TYPES = {ord(c) for c in "IMFPQB"}


def is_ulog(head: bytes) -> bool:
    """True when ``head`` (the first bytes of a file) starts with the ULog magic bytes."""
    return head[: len(ULOG_MAGIC)] == ULOG_MAGIC


@dataclass(frozen=True)
class ULogFile:
    """A parsed ULog: the pyulog object, its well-formed topic datasets, the file's hash and any damage.

    ``damage`` is None for an intact file, else a sentence (truncated at byte ..., corruption skipped).
    """

    ulog: Any
    datasets: tuple[Any, ...]
    path: str
    sha256: str
    size: int
    damage: str | None

    @property
    def start_timestamp(self) -> int:
        """``ulog.start_timestamp``: microseconds since boot at the file header; the time origin used."""
        return int(self.ulog.start_timestamp)

    @property
    def duration(self) -> float:
        """Seconds from the start timestamp to the last message timestamp."""
        return (int(self.ulog.last_timestamp) - self.start_timestamp) / 1e6

    def intact_until(self) -> float:
        """Seconds since the start up to which every topic's clock runs forward plausibly.

        Each topic is cut at its first step backwards or its first jump longer than ``max(1 s, 100 x`` its
        median interval) (what a flipped timestamp bit looks like); the latest such end over the topics.
        """
        ends = []
        for d in self.datasets:
            t = (np.asarray(d.data["timestamp"]).astype(np.int64) - self.start_timestamp) / 1e6
            if t.size == 0:
                continue
            steps = np.diff(t)
            limit = max(1.0, 100.0 * float(np.median(steps))) if steps.size else 1.0
            bad = np.flatnonzero((steps < 0) | (steps > limit))
            ends.append(float(t[bad[0]] if bad.size else t[-1]))
        return max(ends) if ends else 0.0

    def topics(self) -> list[tuple[str, int]]:
        """``(name, instance)`` of every topic with data, sorted."""
        return sorted({(d.name, int(d.multi_id)) for d in self.datasets})

    def dropouts(self) -> list[tuple[float, float]]:
        """Logger dropouts as ``(time since start in s, duration in s)``."""
        return [((int(d.timestamp) - self.start_timestamp) / 1e6, d.duration / 1e3) for d in self.ulog.dropouts]


def _framing_end(data: bytes) -> int:
    """Offset where the walk over message headers stops: ``len(data)`` for a file of whole messages."""
    pos, n = _HEADER_SIZE, len(data)
    unpack = struct.Struct("<H").unpack_from
    while pos + 3 <= n:
        (size,) = unpack(data, pos)
        if pos + 3 + size > n:
            return pos
        pos += 3 + size
    return pos


def _definitions_stall(data: bytes) -> int | None:
    """Offset where pyulog's definitions loop would stop advancing (it never returns there), else None.

    pyulog (1.x) handles a corrupt message header in the definitions section by seeking back
    ``2 + size`` bytes after reading the payload; when the file ends inside that payload the read is short
    and the position moves backwards, forever. This replays its loop over the bytes to refuse such files.
    """
    pos, n = _HEADER_SIZE, len(data)
    while pos + 3 <= n:
        size, kind = struct.unpack_from("<HB", data, pos)
        if kind in _SECTION_END:
            return None
        if kind not in _DEFINITION_TYPES and (kind == 0 or size == 0 or size > 10000):
            available = min(size, n - pos - 3)
            if available < size:
                return pos
            pos += 1
            continue
        pos += 3 + size
    return None


def open_ulog(path: str | Path, *, topics: Sequence[str] | None = None) -> ULogFile:
    """Read and parse a ULog file.

    Parameters
    ----------
    path : str or Path
    topics : sequence of str, optional
        Parse only these topics (faster); None parses all.

    Returns
    -------
    ULogFile

    Raises
    ------
    DataError
        Not a ULog file (magic bytes), a header too short, or pyulog failed on it.
    """
    import pyulog

    path = str(check_input_file(path, "a ULog file"))
    data = Path(path).read_bytes()
    if not is_ulog(data):
        raise DataError(
            f"{path}: not a ULog file (expected the magic bytes {ULOG_MAGIC!r} at the start, got {data[:7]!r})"
        )
    if len(data) < _HEADER_SIZE:
        raise DataError(f"{path}: truncated ULog file: {len(data)} bytes, shorter than the 16-byte header")
    stall = _definitions_stall(data)
    if stall is not None:
        raise DataError(
            f"{path}: corrupt or truncated ULog definitions section: the message header at byte {stall} "
            f"claims more bytes than the file holds ({len(data)} bytes)"
        )
    printed = io.StringIO()
    try:
        with contextlib.redirect_stdout(printed):
            ulog = pyulog.ULog(
                io.BytesIO(data), list(topics) if topics is not None else None, disable_str_exceptions=True
            )
    except Exception as exc:  # pyulog raises many kinds on garbage; all mean the same to a user
        raise DataError(f"{path}: pyulog could not parse the ULog file: {type(exc).__name__}: {exc}") from exc
    if printed.getvalue().strip():
        logger.debug("pyulog on %s: %s", path, " ".join(printed.getvalue().split()))
    if not 0 <= int(ulog.start_timestamp) < 2**63:
        raise DataError(f"{path}: corrupt ULog header: start timestamp {ulog.start_timestamp} us is out of range")
    datasets = tuple(d for d in ulog.data_list if _well_formed(d))
    if not ulog.data_list:
        raise DataError(f"{path}: the ULog file holds no logged data ({len(data)} bytes: a header and definitions "
                        "only)")
    damage = None
    if len(datasets) < len(ulog.data_list):
        damage = "corrupt: some topics lack a timestamp field or have fields of unequal length"
    end = len(data) if ulog.has_data_appended else _framing_end(data)
    if end < len(data):
        damage = (
            f"truncated: the file ends inside a message at byte {end} of {len(data)} "
            f"({len(data) - end} bytes of an incomplete message)"
        )
    elif ulog.file_corruption and damage is None:
        damage = "corrupt: pyulog found bytes it could not parse and skipped them"
    return ULogFile(
        ulog=ulog,
        datasets=datasets,
        path=path,
        sha256=hashlib.sha256(data).hexdigest(),
        size=len(data),
        damage=damage,
    )


def _well_formed(data: Any) -> bool:
    arrays = getattr(data, "data", None)
    if not isinstance(arrays, dict) or "timestamp" not in arrays:
        return False
    n = len(arrays["timestamp"])
    return n > 0 and all(np.ndim(v) == 1 and len(v) == n for v in arrays.values())


def topic_data(ufile: ULogFile, topic: str, instance: int) -> Any:
    """The pyulog ``Data`` of ``topic`` / ``instance``; UnknownNameError listing what exists otherwise."""
    matches = [d for d in ufile.datasets if d.name == topic]
    if not matches:
        names = sorted({n for n, _ in ufile.topics()})
        raise UnknownNameError(
            f"topic: {topic!r} is not in {ufile.path}; topics with data: {', '.join(names) or 'none'}"
        )
    for d in matches:
        if int(d.multi_id) == instance:
            return d
    have = sorted(int(d.multi_id) for d in matches)
    raise UnknownNameError(f"instance: topic {topic!r} has instance(s) {have}, got {instance}")


def log_times(ufile: ULogFile, timestamps: NDArray[Any]) -> NDArray[np.float64]:
    """Microsecond timestamps to seconds since ``ulog.start_timestamp`` (earlier ones become negative)."""
    return (np.asarray(timestamps).astype(np.int64) - ufile.start_timestamp) / 1e6
