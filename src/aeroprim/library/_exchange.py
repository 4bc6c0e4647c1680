"""Sharing one primitive: export to / import from a single versioned ``.npz`` file (no pickle).

The file holds a JSON entry ``record`` (format name and version, the record's fields, the primitive's
description and a SHA-256 of its arrays) and the primitive's float arrays as ``.npy`` members. Import checks
the format, the version and the checksum, so a damaged or foreign file is a :class:`DataError`; it never
unpickles. A round trip is bit for bit.
"""

from __future__ import annotations

import hashlib
import json
import os
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from aeroprim._atomic import write_npz_atomic
from aeroprim._errors import DataError, ValidationError
from aeroprim._files import check_npz_file
from aeroprim._json import to_json_value
from aeroprim.library._codec import check_depth
from aeroprim.library._record_types import PrimitiveRecord
from aeroprim.library._sql_rows import parse_created
from aeroprim.primitives import dmp_from_record, dmp_to_record

__all__ = ["EXPORT_FORMAT", "EXPORT_VERSION", "export_primitive", "import_primitive"]

EXPORT_FORMAT = "aeroprim.library.primitive"
EXPORT_VERSION = 1


def _digest(arrays: dict[str, NDArray[Any]]) -> str:
    h = hashlib.sha256()
    for key in sorted(arrays):
        a = np.ascontiguousarray(arrays[key])
        h.update(f"{key}|{a.dtype.str}|{list(a.shape)}|".encode())
        h.update(a.tobytes())
    return h.hexdigest()


def export_primitive(record: PrimitiveRecord, path: str | os.PathLike[str]) -> Path:
    """Write ``record`` to ``path`` (``.npz``) atomically; returns the path.

    Parameters
    ----------
    record : PrimitiveRecord
        E.g. from :meth:`Library.get`.
    path : path-like
        The target file (overwritten).
    """
    if not isinstance(record, PrimitiveRecord):
        raise ValidationError(f"record: expected a PrimitiveRecord, got {type(record).__name__}")
    meta, arrays = dmp_to_record(record.dmp)
    doc = {
        "format": EXPORT_FORMAT,
        "version": EXPORT_VERSION,
        "name": record.name,
        "system": record.system,
        "revision": record.revision,
        "created": None if record.created is None else record.created.isoformat(),
        "provenance": record.provenance,
        "learning": record.learning,
        "certificate": record.certificate,
        "metadata": record.metadata,
        "dmp": meta,
        "arrays_sha256": _digest(arrays),
    }
    text = json.dumps(to_json_value(doc, "record", strict=True), allow_nan=False, sort_keys=True)
    return write_npz_atomic(path, {"record": np.str_(text), **arrays})


def import_primitive(path: str | os.PathLike[str]) -> PrimitiveRecord:
    """Read a file written by :func:`export_primitive`. :class:`DataError` if it is foreign, damaged or newer.

    Returns
    -------
    PrimitiveRecord
        As exported (name, revision and creation time included); store it with :meth:`Library.add`.
    """
    check_npz_file(path, "the primitive export")
    try:
        with np.load(Path(path), allow_pickle=False) as data:
            if "record" not in data.files:
                raise DataError(f"{path}: not an aeroprim primitive export (no 'record' entry)")
            doc = check_depth(json.loads(str(data["record"])), f"{path}: record")
            arrays = {k: data[k] for k in data.files if k != "record"}
    except RecursionError:
        raise DataError(f"{path}: the record's JSON is nested too deeply") from None
    except (zipfile.BadZipFile, ValueError, EOFError, json.JSONDecodeError, KeyError) as exc:
        if isinstance(exc, DataError):
            raise
        raise DataError(f"{path}: not a readable aeroprim primitive export ({exc})") from None
    if not isinstance(doc, dict) or doc.get("format") != EXPORT_FORMAT:
        got = doc.get("format") if isinstance(doc, dict) else type(doc).__name__
        raise DataError(f"{path}: not an aeroprim primitive export (format {got!r}, expected {EXPORT_FORMAT!r})")
    version = doc.get("version")
    if not isinstance(version, int) or version > EXPORT_VERSION:
        raise DataError(f"{path}: export version {version!r} is newer than this aeroprim reads ({EXPORT_VERSION})")
    if any(a.dtype != np.dtype("<f8") for a in arrays.values()):
        raise DataError(f"{path}: expected float64 arrays, got {sorted({a.dtype.str for a in arrays.values()})}")
    if _digest(arrays) != doc.get("arrays_sha256"):
        raise DataError(f"{path}: the arrays do not match their SHA-256 (damaged file)")
    try:
        dmp = dmp_from_record(doc["dmp"], arrays)
        for key in ("provenance", "learning", "certificate"):
            if doc.get(key) is not None and not isinstance(doc[key], dict):
                raise DataError(f"{key}: expected a JSON object, got {type(doc[key]).__name__}")
        return PrimitiveRecord(
            name=str(doc["name"]), dmp=dmp, system=str(doc["system"]), provenance=doc.get("provenance"),
            learning=doc.get("learning"), certificate=doc.get("certificate"), metadata=dict(doc.get("metadata") or {}),
            created=None if doc.get("created") is None else parse_created(doc["created"]),
            revision=int(doc.get("revision", 1)),
        )
    except (KeyError, TypeError, ValueError) as exc:
        if isinstance(exc, DataError):
            raise DataError(f"{path}: {exc}") from None
        raise DataError(f"{path}: invalid primitive export ({exc})") from None
