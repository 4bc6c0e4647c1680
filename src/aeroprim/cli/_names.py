"""What a primitive argument means on the command line: a library name or a file, decided the same everywhere.

A name that exists in the library is the library's primitive, even when it looks like a file name
(``hover.npz``). ``./file.npz`` or anything with a path separator is a file. Otherwise an existing file is
read, and a word that is neither is looked up in the library (and is reported missing there). The library is
``--library``, else ``$AEROPRIM_LIBRARY``, else the user data directory; it is opened read-only and never
created by a lookup.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING

from aeroprim._errors import DuplicateNameError

if TYPE_CHECKING:
    from aeroprim.library import PrimitiveRecord
    from aeroprim.primitives import DMP

__all__ = ["library_path", "looks_like_path", "preflight_name", "resolve_primitive", "stored_name"]


def library_path(library: Path | None) -> Path:
    """The library a command uses: ``--library``, else ``$AEROPRIM_LIBRARY``, else the user data directory."""
    from aeroprim.library import default_library_path

    return Path(library).expanduser() if library is not None else default_library_path()


def looks_like_path(text: str) -> bool:
    """Whether ``text`` is unmistakably a path (it holds a separator, e.g. ``./hover.npz``)."""
    return "/" in text or os.sep in text or (os.altsep is not None and os.altsep in text)


def _has_data(path: Path) -> bool:
    try:
        return path.is_file() and path.stat().st_size > 0
    except OSError:
        return False


def _stored(name: str, lib_path: Path) -> PrimitiveRecord | None:
    from aeroprim.library import open_library

    if not _has_data(lib_path):
        return None
    with open_library(lib_path, readonly=True) as lib:
        return lib.get(name) if name in lib.names() else None


def stored_name(name: str, library: Path | None) -> bool:
    """Whether the library (``--library``, else the default) holds a primitive called ``name``."""
    return not looks_like_path(name) and _stored(name, library_path(library)) is not None


def resolve_primitive(text: str, library: Path | None) -> tuple[DMP, str, PrimitiveRecord | None]:
    """``(dmp, source, record)`` for a primitive argument; ``record`` is None for a file.

    Raises
    ------
    NotFoundError
        A plain word that is neither a stored name nor a file.
    FileNotFoundError
        A path (with a separator) that does not exist.
    """
    from aeroprim.cli._primitive_file import read_primitive
    from aeroprim.library import open_library

    lib_path = library_path(library)
    if not looks_like_path(text):
        record = _stored(text, lib_path)
        if record is not None:
            return record.dmp, f"library:{text}", record
        if not Path(text).is_file():
            with open_library(lib_path, readonly=True) as lib:  # a clear "no library" / "no primitive named"
                found = lib.get(text)
            return found.dmp, f"library:{text}", found
    if not Path(text).exists():
        raise FileNotFoundError(f"{text}: no such primitive file")
    return read_primitive(text), text, None  # an `imitate --out` or a `library export` file


def preflight_name(name: str, lib_path: Path) -> None:
    """Refuse, before any work, a name that the library already holds (:class:`DuplicateNameError`)."""
    from aeroprim.library import open_library, validate_name

    name = validate_name(name)
    if not _has_data(lib_path):
        return
    with open_library(lib_path, readonly=True) as lib:
        if name in lib:
            raise DuplicateNameError(f"name: a primitive or sequence named {name!r} exists already in {lib_path}")
