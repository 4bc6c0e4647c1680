"""One primitive file for every command: ``imitate --out`` files and ``library export`` files are both read.

``rollout``, ``certify`` and ``library import`` accept either: an export (an ``record`` entry: the primitive
with its provenance, learning history and certificate) or a bare primitive (a ``meta`` entry, written by
``imitate --out`` and :func:`aeroprim.primitives.save_dmp`).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING

from aeroprim._errors import DataError

if TYPE_CHECKING:
    from aeroprim.library import PrimitiveRecord
    from aeroprim.primitives import DMP

__all__ = ["file_kind", "file_system", "read_primitive", "read_record"]


def file_kind(path: str | os.PathLike[str]) -> str:
    """``"export"`` or ``"primitive"``; :class:`DataError` for any other file, naming the two formats."""
    import zipfile

    from aeroprim._files import check_input_file

    p = check_input_file(path, "primitive file")  # no FIFO, device or oversized file is opened
    try:
        with zipfile.ZipFile(p) as archive:
            names = {n.removesuffix(".npy") for n in archive.namelist()}
    except (zipfile.BadZipFile, OSError) as exc:
        raise DataError(f"{p}: not an aeroprim primitive file (an .npz from `aeroprim imitate --out` or "
                        f"`aeroprim library export`): {exc}") from None
    if "record" in names:
        return "export"
    if "meta" in names:
        return "primitive"
    raise DataError(f"{p}: not an aeroprim primitive file (an .npz from `aeroprim imitate --out` or "
                    "`aeroprim library export`)")


def read_primitive(path: str | os.PathLike[str]) -> DMP:
    """The primitive in a file of either kind."""
    if file_kind(path) == "export":
        from aeroprim.library import import_primitive

        return import_primitive(path).dmp
    from aeroprim.primitives import load_dmp

    return load_dmp(path)


def file_system(path: str | os.PathLike[str]) -> str | None:
    """The vehicle recorded in a primitive file (``imitate --out`` writes it; a library export carries its
    record's), or None when the file names none."""
    if file_kind(path) == "export":
        from aeroprim.library import import_primitive

        return import_primitive(path).system
    import json

    import numpy as np

    with np.load(Path(path), allow_pickle=False) as data:  # already read once as a primitive: well formed
        meta = json.loads(str(data["meta"]))
    system = meta.get("system") if isinstance(meta, dict) else None
    return system if isinstance(system, str) and system else None


def read_record(path: str | os.PathLike[str], system: str | None = None) -> PrimitiveRecord:
    """A library record from a file of either kind (a bare primitive gets its file name, ``system``, else the
    vehicle the file names, else ``"unknown"``, and its source as provenance)."""
    if file_kind(path) == "export":
        from aeroprim.library import import_primitive

        return import_primitive(path)
    from aeroprim.library import PrimitiveRecord
    from aeroprim.primitives import load_dmp

    p = Path(path)
    dmp = load_dmp(p)
    return PrimitiveRecord(name=p.stem, revision=1, system=system or file_system(p) or "unknown", dmp=dmp,
                           provenance={"source": str(p)}, learning=None, certificate=None, created=None,
                           metadata={})
