"""The library's SQLite file: recognising it, its schema version, migrations and safe write transactions.

An aeroprim library is an SQLite database whose ``PRAGMA application_id`` is :data:`APPLICATION_ID` and whose
``PRAGMA user_version`` is the schema version. Opening checks, *before writing anything*, that the file is
an SQLite database (header), is not truncated, has a readable schema (``quick_check`` of the schema and the
``info`` table: bounded work, not a pass over the whole file), is ours (application id) or empty, and is not of a
newer schema; otherwise :class:`SchemaError` and the file is left byte for byte as it was. Only then is WAL
switched on and older schemas are migrated, each migration in one transaction.

Every write runs in ``BEGIN IMMEDIATE ... COMMIT`` (the write lock is taken up front, so two writers never
deadlock on a lock upgrade), with a bounded total wait for another writer (``$AEROPRIM_BUSY_TIMEOUT``
seconds, default 30) and then :class:`~aeroprim.LibraryBusyError`. Readers never wait for writers (WAL);
read-only commands open the file with ``mode=ro`` (``immutable=1`` in a read-only directory) and never
write it.
"""

from __future__ import annotations

import logging
import math
import os
import sqlite3
import stat
import time
import urllib.parse
from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

from aeroprim import __version__
from aeroprim._errors import LibraryBusyError, LibraryError, SchemaError, ValidationError

__all__ = ["APPLICATION_ID", "BUSY_ENV_VAR", "MIGRATIONS", "SCHEMA_VERSION", "busy_timeout", "connect", "open_fd",
           "write_transaction"]

logger = logging.getLogger(__name__)

T = TypeVar("T")

#: ``PRAGMA application_id`` of an aeroprim library: the bytes "AERP".
APPLICATION_ID = 0x41455250
_SQLITE_HEADER = b"SQLite format 3\x00"
_BUSY_TIMEOUT_MS = 30_000
#: Environment variable: seconds a write waits for another writer before :class:`LibraryBusyError`.
BUSY_ENV_VAR = "AEROPRIM_BUSY_TIMEOUT"

_V1 = """
CREATE TABLE info (key TEXT PRIMARY KEY NOT NULL, value TEXT NOT NULL);
CREATE TABLE entries (
    name TEXT PRIMARY KEY NOT NULL,
    kind TEXT NOT NULL CHECK (kind IN ('primitive', 'sequence')),
    system TEXT NOT NULL,
    latest INTEGER NOT NULL CHECK (latest >= 1)
);
CREATE INDEX entries_system ON entries (system, kind);
CREATE TABLE revisions (
    id INTEGER PRIMARY KEY,
    name TEXT NOT NULL REFERENCES entries (name) ON DELETE CASCADE,
    revision INTEGER NOT NULL CHECK (revision >= 1),
    created TEXT NOT NULL,
    dmp_meta TEXT,
    sequence TEXT,
    provenance TEXT,
    learning TEXT,
    certificate TEXT,
    metadata TEXT NOT NULL,
    UNIQUE (name, revision)
);
CREATE TABLE arrays (
    revision_id INTEGER NOT NULL REFERENCES revisions (id) ON DELETE CASCADE,
    key TEXT NOT NULL,
    dtype TEXT NOT NULL,
    shape TEXT NOT NULL,
    data BLOB NOT NULL,
    PRIMARY KEY (revision_id, key)
) WITHOUT ROWID;
"""

# Version 2: the tasks of library builds (aeroprim library build), one row per (system, settings, start, goal)
# key, stored or failed with its reason; the primitives themselves live in entries/revisions as always.
_V2 = """
CREATE TABLE build_tasks (
    key TEXT PRIMARY KEY NOT NULL,
    system TEXT NOT NULL,
    status TEXT NOT NULL CHECK (status IN ('stored', 'failed')),
    name TEXT,
    kind TEXT,
    reason TEXT,
    start TEXT NOT NULL,
    goal TEXT NOT NULL,
    details TEXT NOT NULL,
    created TEXT NOT NULL
);
CREATE INDEX build_tasks_system ON build_tasks (system, status);
"""

#: ``MIGRATIONS[k]`` takes a database from schema version ``k`` to ``k + 1`` (version 0: empty file).
MIGRATIONS: list[str] = [_V1, _V2]
#: The schema version this aeroprim writes.
SCHEMA_VERSION = len(MIGRATIONS)


def _is_busy(exc: sqlite3.OperationalError) -> bool:
    text = str(exc).lower()
    return "locked" in text or "busy" in text


def busy_timeout() -> float:
    """Seconds a write waits for another process's write lock: ``$AEROPRIM_BUSY_TIMEOUT``, else 30 s."""
    text = os.environ.get(BUSY_ENV_VAR, "").strip()
    if not text:
        return _BUSY_TIMEOUT_MS / 1000
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and 0.0 <= value <= 86_400.0):
        raise ValidationError(f"{BUSY_ENV_VAR}: expected seconds in [0, 86400], got {text!r}")
    return value


def _busy(conn: sqlite3.Connection, waited: float) -> LibraryBusyError:
    path = next((row[2] for row in conn.execute("PRAGMA database_list") if row[1] == "main"), "") or "the library"
    return LibraryBusyError(
        f"library is busy: another aeroprim process is writing {path} (it holds the SQLite write lock of "
        f"{path}-wal); gave up after {waited:.3g} s; retry (or wait longer with ${BUSY_ENV_VAR}=seconds)"
    )


def write_transaction(conn: sqlite3.Connection, body: Callable[[sqlite3.Connection], T]) -> T:
    """Run ``body(conn)`` inside ``BEGIN IMMEDIATE ... COMMIT``; roll back on any error.

    Waiting for another writer is bounded by the connection's ``busy_timeout`` (:func:`busy_timeout`
    seconds) in total; then :class:`LibraryBusyError`. Every other error propagates after the rollback,
    so a failed write changes nothing.
    """
    limit = int(conn.execute("PRAGMA busy_timeout").fetchone()[0]) / 1000
    started = time.monotonic()
    delay = 0.01

    def backoff(exc: sqlite3.OperationalError) -> bool:
        """True after a pause when ``exc`` says another writer holds the lock and the limit allows another try;
        :class:`LibraryBusyError` once it does not; False for any other error."""
        nonlocal delay
        if not _is_busy(exc):
            return False
        waited = time.monotonic() - started
        if waited + delay >= limit:
            raise _busy(conn, waited) from None
        time.sleep(delay)
        delay = min(delay * 2, 0.5)
        return True

    while True:
        try:
            conn.execute("BEGIN IMMEDIATE")
        except sqlite3.OperationalError as exc:
            if backoff(exc):
                continue
            raise LibraryError(f"could not start a write transaction: {exc}") from None
        try:
            result = body(conn)
            conn.execute("COMMIT")
            return result
        except sqlite3.OperationalError as exc:
            if conn.in_transaction:
                conn.execute("ROLLBACK")
            if backoff(exc):
                continue
            if "readonly" in str(exc).lower() or "read-only" in str(exc).lower():
                raise LibraryError(f"the library is read-only here ({exc}); nothing was written") from None
            raise LibraryError(f"write failed and was rolled back: {exc}") from None
        except BaseException:
            if conn.in_transaction:
                conn.execute("ROLLBACK")
            raise


def _read_head(path: Path, n: int) -> bytes:
    """The first ``n`` bytes of ``path``, without closing a descriptor SQLite may hold locks through.

    POSIX drops every lock a process holds on a file when it closes *any* descriptor of it: opening and closing
    the database file while a connection of this process has it open releases that connection's shared lock,
    and another process may then reset the WAL under it (its reads go stale). So where this process already
    holds a descriptor of the file (``/proc/self/fd``, Linux) the bytes are read through it with ``pread``;
    otherwise no lock of this process is on the file and it is opened and closed as usual.
    """
    fd = open_fd(path)
    if fd is not None:
        try:
            return os.pread(fd, n, 0)
        except OSError:
            pass
    with path.open("rb") as fh:
        return fh.read(n)


def open_fd(path: Path) -> int | None:
    """A descriptor this process holds open on ``path``, from ``/proc/self/fd``; None if none (or not Linux)."""
    if not os.path.isdir("/proc/self/fd"):
        return None
    try:
        target = os.path.realpath(path)
        for name in os.listdir("/proc/self/fd"):
            try:
                if os.readlink(f"/proc/self/fd/{name}") == target:
                    return int(name)
            except OSError:
                continue
    except OSError:
        return None
    return None


def _check_size(conn: sqlite3.Connection, path: Path) -> None:
    """The file holds at least the pages its header counts (a truncated file is refused without reading it)."""
    head = _read_head(path, 100)
    if len(head) < 100:
        return
    page_size = int.from_bytes(head[16:18], "big")
    page_size = 65536 if page_size == 1 else page_size
    n_pages = int.from_bytes(head[28:32], "big")
    valid = head[24:28] == head[92:96]  # the header's page count is valid (SQLite >= 3.7.0 wrote it)
    size = path.stat().st_size
    if valid and n_pages and size < n_pages * page_size:
        raise SchemaError(f"{path}: the database is truncated ({size} bytes, its header counts {n_pages} pages "
                          f"of {page_size})")


def _inspect(conn: sqlite3.Connection, path: Path) -> tuple[int, int, int]:
    """``(application_id, user_version, number of schema objects)``; SchemaError if unreadable.

    Bounded work, whatever the library's size: the header, the schema and the small ``info`` table are checked
    (``quick_check`` of those only); a damaged page elsewhere is reported as :class:`SchemaError` when it is
    read, and :meth:`Library.integrity_check` checks the whole file.
    """
    try:
        if path.exists():
            _check_size(conn, path)
        app_id = int(conn.execute("PRAGMA application_id").fetchone()[0])
        version = int(conn.execute("PRAGMA user_version").fetchone()[0])
        n_objects = int(conn.execute("SELECT count(*) FROM sqlite_master").fetchone()[0])
        if n_objects and app_id == APPLICATION_ID:
            tables = [r[0] for r in conn.execute("SELECT name FROM sqlite_master WHERE type = 'table' AND "
                                                 "name IN ('info', 'sqlite_master')")] or ["sqlite_master"]
            for table in tables:
                status = conn.execute(f"PRAGMA quick_check('{table}')").fetchone()[0]
                if status != "ok":
                    raise SchemaError(f"{path}: the database is corrupt (quick_check of {table}: {status})")
    except sqlite3.DatabaseError as exc:
        raise SchemaError(f"{path}: not a readable SQLite database ({exc})") from None
    return app_id, version, n_objects


def _check_ours(path: Path, app_id: int, version: int, n_objects: int) -> None:
    if app_id == 0 and version == 0 and n_objects == 0:
        return  # an empty database: ours to initialise
    if app_id != APPLICATION_ID:
        raise SchemaError(
            f"{path}: not an aeroprim library (application_id {app_id:#x}, expected {APPLICATION_ID:#x}, "
            f"{n_objects} schema object(s))"
        )
    if version > SCHEMA_VERSION:
        raise SchemaError(
            f"{path}: library schema version {version} is newer than this aeroprim {__version__} supports "
            f"({SCHEMA_VERSION}); upgrade aeroprim"
        )


def _migrate(conn: sqlite3.Connection, path: Path) -> None:
    def body(c: sqlite3.Connection) -> None:
        app_id, version, n_objects = _inspect(c, path)  # again, under the write lock
        _check_ours(path, app_id, version, n_objects)
        for step in range(version, SCHEMA_VERSION):
            logger.info("%s: migrating library schema %d -> %d", path, step, step + 1)
            for statement in MIGRATIONS[step].split(";"):
                if statement.strip():
                    c.execute(statement)
        if version == 0:
            c.execute("INSERT INTO info (key, value) VALUES ('created_by', ?)", (f"aeroprim {__version__}",))
        c.execute(f"PRAGMA application_id = {APPLICATION_ID}")
        c.execute(f"PRAGMA user_version = {SCHEMA_VERSION}")

    write_transaction(conn, body)


def _check_file(path: Path) -> bool:
    """Whether ``path`` exists; SchemaError unless it is a regular file starting like an SQLite database."""
    try:
        st = path.stat()
    except FileNotFoundError:
        return False
    except OSError as exc:
        raise SchemaError(f"{path}: cannot open ({exc.strerror or exc})") from None
    if stat.S_ISDIR(st.st_mode):
        raise SchemaError(f"{path}: is a directory, expected a library file")
    if not stat.S_ISREG(st.st_mode):
        kind = "a FIFO" if stat.S_ISFIFO(st.st_mode) else "a device" if (
            stat.S_ISCHR(st.st_mode) or stat.S_ISBLK(st.st_mode)) else "not a regular file"
        raise SchemaError(f"{path}: is {kind}, expected a library file")
    head = _read_head(path, len(_SQLITE_HEADER))
    if head and head != _SQLITE_HEADER:
        raise SchemaError(f"{path}: not an SQLite database (header {head[:16]!r})")
    return True


def _connect_readonly(path: Path, timeout: float) -> sqlite3.Connection:
    """Open an existing library for reading only.

    A writable file in a writable directory is opened as usual with ``query_only`` (so the last reader
    still removes the ``-wal``/``-shm`` files); a read-only file with ``mode=ro``; a file in a read-only
    directory also with ``immutable=1`` (no ``-shm`` can be created there, and nobody can be writing).
    """
    where = path.absolute()
    uri = "file:" + urllib.parse.quote(str(where))
    if not os.access(where.parent, os.W_OK | os.X_OK):
        uri += "?mode=ro&immutable=1"
    elif not os.access(where, os.W_OK):
        uri += "?mode=ro"
    try:
        conn = sqlite3.connect(uri, uri=True, isolation_level=None, timeout=timeout)
    except sqlite3.Error as exc:
        raise SchemaError(f"{path}: cannot open ({exc})") from None
    try:
        conn.execute(f"PRAGMA busy_timeout = {int(timeout * 1000)}")
        conn.execute("PRAGMA query_only = ON")
        app_id, version, n_objects = _inspect(conn, path)
        _check_ours(path, app_id, version, n_objects)
        if version == 0:
            raise LibraryError(f"{path}: an empty file, not yet a library; a command that stores a primitive "
                               "initialises it")
    except BaseException:
        conn.close()
        raise
    return conn


def connect(path: Path, *, readonly: bool = False, timeout: float | None = None) -> sqlite3.Connection:
    """Open the library at ``path``; refuse foreign, corrupt and newer files, devices and FIFOs unchanged.

    With ``readonly`` the file must exist and is never written (not even its WAL mode or schema);
    otherwise it is created (with its directory) if absent. ``timeout``: seconds a write waits for another
    writer (default :func:`busy_timeout`).
    """
    wait = busy_timeout() if timeout is None else float(timeout)
    exists = _check_file(path)
    if readonly:
        if not exists:
            raise LibraryError(f"no maneuver library at {path} (a command that stores a primitive creates it, "
                               "e.g. aeroprim imitate DEMO --name NAME)")
        conn = _connect_readonly(path, wait)
        version = int(conn.execute("PRAGMA user_version").fetchone()[0])
        if 0 < version < SCHEMA_VERSION and os.access(path, os.W_OK) and os.access(path.absolute().parent, os.W_OK):
            conn.close()  # an older library that may be migrated: migrate it (one transaction), then read
            connect(path, timeout=wait).close()
            conn = _connect_readonly(path, wait)
        return conn
    if not exists:
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise LibraryError(f"{path}: cannot create the library's directory ({exc.strerror or exc})") from None
    try:
        conn = sqlite3.connect(str(path), isolation_level=None, timeout=wait)
    except sqlite3.Error as exc:
        raise SchemaError(f"{path}: cannot open ({exc})") from None
    try:
        conn.execute(f"PRAGMA busy_timeout = {int(wait * 1000)}")
        _check_ours(path, *_inspect(conn, path))
        mode = conn.execute("PRAGMA journal_mode = WAL").fetchone()[0]
        if str(mode).lower() != "wal":
            logger.warning("%s: journal_mode is %s (WAL unavailable on this file system)", path, mode)
        conn.execute("PRAGMA synchronous = FULL")
        conn.execute("PRAGMA foreign_keys = ON")
        if int(conn.execute("PRAGMA user_version").fetchone()[0]) < SCHEMA_VERSION:
            _migrate(conn, path)
    except sqlite3.OperationalError as exc:
        conn.close()
        if _is_busy(exc):
            raise LibraryBusyError(f"library is busy: another aeroprim process holds {path} ({exc}); retry") from None
        raise LibraryError(f"{path}: cannot open for writing ({exc}); read-only commands still work") from None
    except BaseException:
        conn.close()
        raise
    return conn
