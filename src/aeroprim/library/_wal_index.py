"""Whether an SQLite database in WAL mode has changed, read from its WAL-index without a transaction.

A warm library answers a synthesis from what it decoded for one state of the database, so every call must
know whether another connection (another process) has committed since. ``PRAGMA data_version`` says so, but
it opens and closes a read transaction (file-lock system calls and the statement machinery: several
microseconds on a quiet machine, 10-60 on a loaded one), more than the rest of a synthesis.

In WAL mode SQLite itself learns of other connections' commits from the WAL-index header at the start of the
``-shm`` file (https://www.sqlite.org/walformat.html, "The WAL-Index Header"): 48 bytes, stored twice,
rewritten by every commit (its ``iChange`` counter is incremented, ``mxFrame`` and the checksums move, a WAL
restart changes the salts). A writer writes the second copy first and the first copy last; a reader that
finds both copies equal has a consistent header. :class:`WalIndex` maps the first page of the ``-shm`` file
read-only and returns the header when the copies agree: unchanged bytes mean no commit has become visible
since they were read. Whenever it cannot say (copies differ: a commit under way; no ``-shm`` file, not
initialised; the connection not in WAL mode; not Linux), the caller asks ``PRAGMA data_version``.

The mapping is made from SQLite's own descriptor of the ``-shm`` file (found in ``/proc/self/fd``) with the C
library's ``mmap``, and no descriptor of that file is ever opened or closed here: POSIX drops *every* lock a
process holds on a file when it closes *any* descriptor of it, and SQLite's shared lock on the ``-shm`` is
what keeps other processes from resetting it (a test writes from another process after the check and sees the
write). While the connection is open SQLite keeps that lock and the file, so the mapping stays the one SQLite
uses; it is only read while the connection is open, and unmapping touches no lock.
"""

from __future__ import annotations

import ctypes
import logging
import os
import sqlite3
import sys
import weakref
from pathlib import Path

from aeroprim.library._schema import open_fd

__all__ = ["HEADER_BYTES", "WAL_INDEX_VERSION", "WalIndex"]

logger = logging.getLogger(__name__)

#: Bytes of one copy of the WAL-index header.
HEADER_BYTES = 48
#: ``iVersion`` of the WAL-index format (the first 4 bytes, native byte order).
WAL_INDEX_VERSION = 3007000
_VERSION = WAL_INDEX_VERSION.to_bytes(4, sys.byteorder)
_PAGE = 4096
_PROT_READ, _MAP_SHARED = 1, 1


class WalIndex:
    """The WAL-index header of a database, read from a read-only mapping (make one with :meth:`open`).

    Parameters
    ----------
    view : memoryview or None
        At least ``2 * HEADER_BYTES`` bytes: the start of the ``-shm`` file; None: there is no index to read
        (:meth:`header` is always None).
    release : callable, optional
        Unmaps ``view`` (called once, by :meth:`close` or when the index is collected).
    """

    def __init__(self, view: memoryview | None, release: object = None) -> None:
        self._view = view
        self._finalizer = weakref.finalize(self, release) if callable(release) else None

    @property
    def mapped(self) -> bool:
        """Whether there is an index to read."""
        return self._view is not None

    @classmethod
    def open(cls, conn: sqlite3.Connection) -> WalIndex:
        """The WAL-index of ``conn``'s main database (not :attr:`mapped` when there is none to read).

        None to read when the connection is not in WAL mode, the database is in memory or opened without a
        ``-shm`` file (``immutable``, exclusive locking, a read-only ``-shm``), SQLite's descriptor of it cannot
        be found, or the page cannot be mapped.
        """
        found = _map(conn)
        if found is None:
            return cls(None)
        index = cls(*found)
        if index.header() is None:
            logger.debug("the WAL-index of %s is not readable now; PRAGMA data_version answers", conn)
            index.close()
        return index

    def header(self) -> bytes | None:
        """The current header (48 bytes), or None when it cannot be trusted now (ask SQLite instead).

        None while a writer is between its two copies, when the index is not initialised (``isInit``) or of
        another format version, or when there is none (:attr:`mapped`).
        """
        view = self._view
        if view is None:
            return None
        both = view.tobytes()
        first = both[:HEADER_BYTES]
        if first != both[HEADER_BYTES:] or first[:4] != _VERSION or first[12] != 1:
            return None
        return first

    def close(self) -> None:
        """Unmap (idempotent); :meth:`header` is None from then on."""
        view, self._view = self._view, None
        if view is not None:
            view.release()
        if self._finalizer is not None:
            self._finalizer()


def _libc_mmap() -> tuple[object, object] | None:
    """The C library's ``mmap`` and ``munmap`` (Linux), typed; None elsewhere."""
    if not sys.platform.startswith("linux"):
        return None
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        mmap_, munmap = libc.mmap, libc.munmap
    except (OSError, AttributeError):
        return None
    mmap_.restype = ctypes.c_void_p
    mmap_.argtypes = [ctypes.c_void_p, ctypes.c_size_t, ctypes.c_int, ctypes.c_int, ctypes.c_int, ctypes.c_int64]
    munmap.restype = ctypes.c_int
    munmap.argtypes = [ctypes.c_void_p, ctypes.c_size_t]
    return mmap_, munmap


def _map(conn: sqlite3.Connection) -> tuple[memoryview, object] | None:
    """``(view of the first 2 * HEADER_BYTES of conn's -shm, its unmapping)``, or None."""
    try:
        conn.execute("PRAGMA data_version").fetchone()  # a read: SQLite has its -shm open and locked from here on
        if str(conn.execute("PRAGMA journal_mode").fetchone()[0]).lower() != "wal":
            return None
        if str(conn.execute("PRAGMA locking_mode").fetchone()[0]).lower() != "normal":
            return None  # exclusive: the index lives in heap memory, and no one else writes
        path = next((row[2] for row in conn.execute("PRAGMA database_list") if row[1] == "main"), "")
    except sqlite3.Error:
        return None
    if not path:
        return None  # in memory
    shm = path + "-shm"
    calls = _libc_mmap()
    if calls is None or not os.access(shm, os.R_OK | os.W_OK):
        return None  # (a read-only -shm: SQLite may read a private copy of the index, not this file)
    try:
        if os.stat(shm).st_size < _PAGE:
            return None
    except OSError:
        return None
    fd = open_fd(Path(shm))
    if fd is None:
        return None
    mmap_, munmap = calls
    addr = mmap_(None, _PAGE, _PROT_READ, _MAP_SHARED, fd, 0)  # type: ignore[operator]
    if addr is None or addr == ctypes.c_void_p(-1).value:
        return None
    view = memoryview((ctypes.c_char * (2 * HEADER_BYTES)).from_address(addr)).cast("B")
    return view, lambda: munmap(addr, _PAGE)  # type: ignore[operator]
