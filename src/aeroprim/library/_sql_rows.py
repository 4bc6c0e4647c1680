"""Rows of the library's tables to and from records (no SQL transactions here, only statements)."""

from __future__ import annotations

import json
import sqlite3
from collections.abc import Iterable, Sequence
from datetime import UTC, datetime
from typing import Any

import numpy as np

from aeroprim._errors import DataError, LibraryError, SchemaError, ValidationError
from aeroprim.library._codec import decode_array, decode_json, encode_array, encode_json
from aeroprim.library._record_types import PrimitiveRecord, SequencePart, SequenceRecord
from aeroprim.primitives import DMP, dmp_from_record, dmp_to_record

__all__ = [
    "REVISION_COLUMNS",
    "fetch_revisions",
    "insert_revision",
    "load_arrays",
    "now_iso",
    "parse_created",
    "primitive_from_row",
    "sequence_from_row",
    "validate_name",
]

#: Columns selected for a revision row, in this order.
REVISION_COLUMNS = ("r.id", "e.name", "e.system", "r.revision", "r.created", "r.dmp_meta", "r.sequence",
                    "r.provenance", "r.learning", "r.certificate", "r.metadata")
_CHUNK = 500


def now_iso() -> str:
    """The current UTC time, ISO 8601 with microseconds."""
    return datetime.now(UTC).isoformat(timespec="microseconds")


def parse_created(text: str) -> datetime:
    """Parse a stored creation time."""
    try:
        return datetime.fromisoformat(text)
    except (TypeError, ValueError):
        raise DataError(f"created: stored time {text!r} is not ISO 8601") from None


def validate_name(name: Any, what: str = "name") -> str:
    """``name`` if it can name a stored primitive or system, else a :class:`ValidationError`.

    A name is a non-empty string of at most 200 printable characters without surrounding blanks.

    Parameters
    ----------
    name : object
        The candidate.
    what : str
        What it is, for the message (e.g. the CLI option's name).

    Returns
    -------
    str
        ``name`` unchanged.
    """
    if not isinstance(name, str) or not name.strip():
        raise ValidationError(f"{what}: expected a non-empty string, got {name!r}")
    if len(name) > 200 or not name.isprintable() or name != name.strip():
        raise ValidationError(f"{what}: expected at most 200 printable characters without surrounding blanks, "
                              f"got {name!r}")
    return name


def insert_revision(
    conn: sqlite3.Connection,
    name: str,
    revision: int,
    *,
    dmp: DMP | None,
    sequence: dict[str, Any] | None,
    provenance: Any,
    learning: Any,
    certificate: Any,
    metadata: Any,
    created: str,
) -> None:
    """Insert one revision row (and the primitive's arrays) for an existing entry."""
    meta_text = None
    arrays: dict[str, Any] = {}
    if dmp is not None:
        meta, arrays = dmp_to_record(dmp)
        meta_text = encode_json(meta, "dmp")
    cur = conn.execute(
        "INSERT INTO revisions (name, revision, created, dmp_meta, sequence, provenance, learning, certificate, "
        "metadata) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)",
        (name, revision, created, meta_text, encode_json(sequence, "sequence"), encode_json(provenance, "provenance"),
         encode_json(learning, "learning"), encode_json(certificate, "certificate"),
         encode_json(metadata or {}, "metadata")),
    )
    rid = cur.lastrowid
    conn.executemany(
        "INSERT INTO arrays (revision_id, key, dtype, shape, data) VALUES (?, ?, ?, ?, ?)",
        [(rid, key, *encode_array(arr, key)) for key, arr in arrays.items()],
    )


def load_arrays(conn: sqlite3.Connection, ids: Sequence[int]) -> dict[int, dict[str, np.ndarray]]:
    """The arrays of the given revision ids, ``{id: {key: array}}``."""
    out: dict[int, dict[str, np.ndarray]] = {i: {} for i in ids}
    for k in range(0, len(ids), _CHUNK):
        chunk = list(ids[k:k + _CHUNK])
        marks = ",".join("?" * len(chunk))
        rows = conn.execute(
            f"SELECT revision_id, key, dtype, shape, data FROM arrays WHERE revision_id IN ({marks})",
            chunk,
        )
        for rid, key, dtype, shape, data in rows:
            out[rid][key] = decode_array(dtype, shape, data, key)
    return out


def _dict_or_none(text: str | None, name: str) -> dict[str, Any] | None:
    value = decode_json(text, name)
    if value is not None and not isinstance(value, dict):
        raise DataError(f"{name}: stored value is not a JSON object")
    return value


def primitive_from_row(row: Sequence[Any], arrays: dict[str, np.ndarray]) -> PrimitiveRecord:
    """Build a record from a row of :data:`REVISION_COLUMNS` and its arrays (SchemaError if damaged)."""
    _rid, name, system, revision, created, dmp_meta, _seq, prov, learning, cert, metadata = row
    if dmp_meta is None:
        raise LibraryError(f"{name!r} is a sequence, not a primitive; use Library.get_sequence")
    try:
        meta = decode_json(dmp_meta, "dmp")
        if not isinstance(meta, dict):
            raise DataError("dmp: stored description is not a JSON object")
        dmp = dmp_from_record(meta, arrays)
        return PrimitiveRecord(
            name=name, dmp=dmp, system=system, provenance=_dict_or_none(prov, "provenance"),
            learning=_dict_or_none(learning, "learning"), certificate=_dict_or_none(cert, "certificate"),
            metadata=_dict_or_none(metadata, "metadata") or {}, created=parse_created(created),
            revision=int(revision),
        )
    except (DataError, ValidationError) as exc:
        raise SchemaError(f"primitive {name!r} revision {revision} is damaged: {exc}") from None


def sequence_from_row(row: Sequence[Any]) -> SequenceRecord:
    """Build a sequence record from a row of :data:`REVISION_COLUMNS`."""
    _rid, name, system, revision, created, _meta, seq, _p, _l, _c, metadata = row
    data = decode_json(seq, "sequence")
    try:
        parts = tuple(SequencePart(str(p["name"]), int(p["revision"])) for p in data["parts"])
        blend = float(data.get("blend", 0.0))
    except (KeyError, TypeError, ValueError):
        raise SchemaError(f"sequence {name!r} revision {revision} is damaged: {json.dumps(data)[:200]}") from None
    return SequenceRecord(name=name, system=system, parts=parts, blend=blend,
                          metadata=_dict_or_none(metadata, "metadata") or {}, created=parse_created(created),
                          revision=int(revision))


def fetch_revisions(conn: sqlite3.Connection, where: str, params: Iterable[Any]) -> list[tuple[Any, ...]]:
    """Revision rows joined with their entry, filtered by an SQL ``where`` clause over ``e`` and ``r``."""
    sql = (f"SELECT {', '.join(REVISION_COLUMNS)} FROM entries e JOIN revisions r ON r.name = e.name "
           f"WHERE {where} ORDER BY e.name, r.revision")
    return list(conn.execute(sql, tuple(params)))
