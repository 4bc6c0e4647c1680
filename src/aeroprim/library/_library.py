"""The maneuver library: primitives stored in SQLite with their provenance, learning history and versions."""

from __future__ import annotations

import builtins
import enum
import logging
import os
import sqlite3
from collections.abc import Iterator, Sequence
from pathlib import Path
from types import TracebackType
from typing import Any

import numpy as np
import platformdirs
from numpy.typing import ArrayLike

from aeroprim._checks import check_array, check_int, check_positive
from aeroprim._errors import (
    DataError,
    DuplicateNameError,
    LibraryError,
    NotFoundError,
    SchemaError,
    ValidationError,
)
from aeroprim.library._codec import decode_json
from aeroprim.library._queries import GoalTable, insert_sequence, read_goal_table
from aeroprim.library._record_types import PrimitiveRecord, SequenceRecord
from aeroprim.library._schema import connect, write_transaction
from aeroprim.library._sql_rows import (
    fetch_revisions,
    insert_revision,
    load_arrays,
    now_iso,
    primitive_from_row,
    sequence_from_row,
    validate_name,
)
from aeroprim.library._wal_index import WalIndex
from aeroprim.primitives import DMP

__all__ = ["ENV_VAR", "KEEP", "Library", "default_library_path", "open_library"]

logger = logging.getLogger(__name__)

#: The largest revision number SQLite can store (a signed 64-bit integer).
_MAX_REVISION = 2**63 - 1

#: Environment variable naming the library file when no path is given.
ENV_VAR = "AEROPRIM_LIBRARY"


class _Keep(enum.Enum):
    KEEP = "keep"


#: Default of :meth:`Library.update` fields: carry the previous revision's value over.
KEEP = _Keep.KEEP


def default_library_path() -> Path:
    """``$AEROPRIM_LIBRARY`` if set, else ``library.sqlite`` in the user data directory (platformdirs)."""
    env = os.environ.get(ENV_VAR, "").strip()
    if env:
        return Path(env).expanduser()
    return platformdirs.user_data_path("aeroprim", appauthor=False) / "library.sqlite"


class Library:
    """A maneuver library in one SQLite file. Open it with :func:`open_library`; use it as a context manager.

    Every write is one transaction: it happens completely or not at all. Many processes may read and
    write the same file at once.
    """

    def __init__(self, path: str | os.PathLike[str] | None = None, *, readonly: bool = False,
                 busy_timeout: float | None = None) -> None:
        self.path = Path(path).expanduser() if path is not None else default_library_path()
        self.readonly = bool(readonly)
        wait = None if busy_timeout is None else check_positive(busy_timeout, "busy_timeout", allow_zero=True)
        self._conn: sqlite3.Connection | None = connect(self.path, readonly=self.readonly, timeout=wait)
        self._goal_cache: dict[tuple[str | None, int | None], tuple[tuple[object, int], GoalTable]] = {}
        self._wal: WalIndex | None = None  # the WAL-index header of the file, mapped on first use
        #: per ``(system, n_dims, method)``, what synthesis prepared for one state (``aeroprim.library._synthesis``)
        self._plans: dict[tuple[str, int, str], tuple[Any, ...]] = {}

    # -- plumbing ---------------------------------------------------------------------------------------------
    @property
    def conn(self) -> sqlite3.Connection:
        """The open connection (LibraryError after :meth:`close`)."""
        if self._conn is None:
            raise LibraryError(f"library {self.path} is closed")
        return self._conn

    def close(self) -> None:
        """Close the file (idempotent)."""
        if self._wal is not None:  # read only while the connection is open
            self._wal.close()
            self._wal = None
        if self._conn is not None:
            self._conn.close()
            self._conn = None

    def __enter__(self) -> Library:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()

    def __len__(self) -> int:
        return int(self.conn.execute("SELECT count(*) FROM entries WHERE kind = 'primitive'").fetchone()[0])

    def __contains__(self, name: object) -> bool:
        return self.conn.execute("SELECT 1 FROM entries WHERE name = ?", (name,)).fetchone() is not None

    def __iter__(self) -> Iterator[PrimitiveRecord]:
        return iter(self.list())

    def _read(self, where: str, params: Sequence[Any]) -> builtins.list[tuple[Any, ...]]:
        conn = self.conn
        conn.execute("BEGIN")  # one snapshot for rows and arrays
        try:
            rows = fetch_revisions(conn, where, params)
            arrays = load_arrays(conn, [r[0] for r in rows if r[5] is not None])
        except (DataError, sqlite3.DatabaseError) as exc:  # opening checks little: a bad page shows here
            raise SchemaError(f"{self.path}: a stored record is damaged: {exc}") from None
        finally:
            if conn.in_transaction:
                conn.execute("ROLLBACK")  # read-only: nothing to commit, and a damaged file may refuse COMMIT
        return [(row, arrays.get(row[0], {})) for row in rows]

    def _primitives(self, where: str, params: Sequence[Any]) -> builtins.list[PrimitiveRecord]:
        return [primitive_from_row(row, arrays) for row, arrays in self._read(where, params)]

    # -- writing -------------------------------------------------------------------------------------------
    def add(
        self,
        name: str,
        dmp: DMP,
        *,
        system: str,
        provenance: dict[str, Any] | None = None,
        learning: dict[str, Any] | None = None,
        certificate: dict[str, Any] | None = None,
        metadata: dict[str, Any] | None = None,
    ) -> PrimitiveRecord:
        """Store a new primitive as revision 1. :class:`DuplicateNameError` if the name exists (nothing changes).

        ``provenance``, ``learning``, ``certificate`` and ``metadata`` must be JSON-compatible (numpy arrays
        become lists); non-finite numbers are refused.
        """
        name = validate_name(name)
        system = validate_name(system, "system")
        if not isinstance(dmp, DMP):
            raise ValidationError(f"dmp: expected an aeroprim.primitives.DMP, got {type(dmp).__name__}")

        def body(c: sqlite3.Connection) -> None:
            if c.execute("SELECT 1 FROM entries WHERE name = ?", (name,)).fetchone() is not None:
                raise DuplicateNameError(f"name: a primitive or sequence named {name!r} exists already in {self.path}")
            c.execute("INSERT INTO entries (name, kind, system, latest) VALUES (?, 'primitive', ?, 1)", (name, system))
            insert_revision(c, name, 1, dmp=dmp, sequence=None, provenance=provenance, learning=learning,
                            certificate=certificate, metadata=metadata, created=now_iso())

        write_transaction(self.conn, body)
        logger.info("library %s: added %r (%s)", self.path, name, system)
        return self.get(name)

    def update(
        self,
        name: str,
        dmp: DMP | None = None,
        *,
        provenance: dict[str, Any] | _Keep | None = KEEP,
        learning: dict[str, Any] | _Keep | None = KEEP,
        certificate: dict[str, Any] | _Keep | None = KEEP,
        metadata: dict[str, Any] | _Keep | None = KEEP,
    ) -> PrimitiveRecord:
        """Store a new revision of ``name``; the previous ones stay readable with ``get(name, revision=k)``.

        Fields not given are carried over from the latest revision, except that a new ``dmp`` without a
        ``certificate`` drops the old certificate (it certified other weights).
        """
        name = validate_name(name)
        if dmp is not None and not isinstance(dmp, DMP):
            raise ValidationError(f"dmp: expected an aeroprim.primitives.DMP or None, got {type(dmp).__name__}")

        def body(c: sqlite3.Connection) -> int:
            rows = fetch_revisions(c, "e.name = ? AND r.revision = e.latest", (name,))
            if not rows:
                raise NotFoundError(f"name: no primitive named {name!r} in {self.path}")
            old = primitive_from_row(rows[0], load_arrays(c, [rows[0][0]])[rows[0][0]])
            cert = certificate
            if cert is KEEP and dmp is not None:
                if old.certificate is not None:
                    logger.info("library: new weights for %r; its contraction certificate is dropped", name)
                cert = None
            new = old.revision + 1
            insert_revision(
                c, name, new, dmp=old.dmp if dmp is None else dmp, sequence=None,
                provenance=old.provenance if provenance is KEEP else provenance,
                learning=old.learning if learning is KEEP else learning,
                certificate=old.certificate if cert is KEEP else cert,
                metadata=old.metadata if metadata is KEEP else metadata, created=now_iso())
            c.execute("UPDATE entries SET latest = ? WHERE name = ?", (new, name))
            return new

        revision = write_transaction(self.conn, body)
        logger.info("library %s: %r is now revision %d", self.path, name, revision)
        return self.get(name)

    def remove(self, name: str) -> None:
        """Delete a primitive or sequence with all its revisions. Refused while a sequence uses the primitive."""
        name = validate_name(name)

        def body(c: sqlite3.Connection) -> None:
            if c.execute("SELECT 1 FROM entries WHERE name = ?", (name,)).fetchone() is None:
                raise NotFoundError(f"name: no primitive or sequence named {name!r} in {self.path}")
            for seq_name, seq in c.execute(
                "SELECT r.name, r.sequence FROM revisions r WHERE r.sequence IS NOT NULL AND r.name != ?", (name,)
            ):
                parts = (decode_json(seq, "sequence") or {}).get("parts", [])
                if any(isinstance(p, dict) and p.get("name") == name for p in parts):
                    raise LibraryError(f"name: {name!r} is a part of sequence {seq_name!r}; remove that first")
            c.execute("DELETE FROM entries WHERE name = ?", (name,))

        write_transaction(self.conn, body)
        logger.info("library %s: removed %r", self.path, name)

    # -- reading -------------------------------------------------------------------------------------------
    def get(self, name: str, revision: int | None = None) -> PrimitiveRecord:
        """The latest revision of ``name`` (or revision ``revision``). :class:`NotFoundError` if absent."""
        name = validate_name(name)
        if revision is None:
            found = self._primitives("e.name = ? AND r.revision = e.latest", (name,))
        else:
            rev = check_int(revision, "revision", minimum=1)
            if rev > _MAX_REVISION:
                raise ValidationError(f"revision: expected an integer in [1, {_MAX_REVISION}], got {revision}")
            found = self._primitives("e.name = ? AND r.revision = ?", (name, rev))
        if not found:
            what = f"no primitive named {name!r}" + ("" if revision is None else f" with revision {revision}")
            raise NotFoundError(f"name: {what} in {self.path}")
        return found[0]

    def history(self, name: str) -> builtins.list[PrimitiveRecord]:
        """Every revision of ``name``, oldest first."""
        found = self._primitives("e.name = ?", (validate_name(name),))
        if not found:
            raise NotFoundError(f"name: no primitive named {name!r} in {self.path}")
        return found

    def list(self, system: str | None = None) -> builtins.list[PrimitiveRecord]:
        """The latest revision of every primitive (of ``system``), by name."""
        if system is None:
            return self._primitives("e.kind = 'primitive' AND r.revision = e.latest", ())
        return self._primitives("e.kind = 'primitive' AND r.revision = e.latest AND e.system = ?", (system,))

    def systems(self) -> builtins.list[str]:
        """The systems the stored primitives are for, sorted."""
        sql = "SELECT DISTINCT system FROM entries WHERE kind = 'primitive' ORDER BY system"
        return [r[0] for r in self.conn.execute(sql)]

    def names(self, system: str | None = None) -> builtins.list[str]:
        """Names of the primitives (of ``system``), sorted."""
        sql = "SELECT name FROM entries WHERE kind = 'primitive'" + ("" if system is None else " AND system = ?")
        return [r[0] for r in self.conn.execute(sql + " ORDER BY name", () if system is None else (system,))]

    def goal_table(self, system: str | None = None, n_dims: int | None = None) -> GoalTable:
        """Names, revisions and goals of the latest primitives (of ``system``, with ``n_dims`` dimensions).

        Cached until the database changes (:meth:`_state`). Without ``n_dims`` the primitives must agree on their
        dimension.
        """
        conn = self.conn
        stamp = self._state()
        key = (system, n_dims)
        hit = self._goal_cache.get(key)
        if hit is not None and hit[0] == stamp:
            return hit[1]
        table = read_goal_table(conn, system, n_dims)
        self._goal_cache[key] = (stamp, table)
        return table

    def _state(self) -> tuple[object, int]:
        """A token that changes whenever the database may have changed, by this connection or any other.

        In WAL mode the WAL-index header of the ``-shm`` file, read without a transaction
        (:class:`~aeroprim.library._wal_index.WalIndex`: every commit rewrites it); else, or while another
        connection is writing it, SQLite's ``PRAGMA data_version``. With this connection's ``total_changes``.
        """
        conn = self.conn
        changes = conn.total_changes  # first: ProgrammingError if the connection was closed behind our back
        wal = self._wal
        if wal is None:
            wal = self._wal = WalIndex.open(conn)
        head = wal.header()
        if head is None:
            return int(conn.execute("PRAGMA data_version").fetchone()[0]), changes
        return head, changes

    def query(
        self,
        system: str | None = None,
        *,
        goal_box: tuple[ArrayLike, ArrayLike] | None = None,
        name_pattern: str | None = None,
    ) -> builtins.list[PrimitiveRecord]:
        """Primitives of ``system`` whose goal lies in ``goal_box = (low, high)`` (inclusive, shape (n_dims,))
        and whose name matches the glob ``name_pattern`` (``*`` and ``?``), by name."""
        params: builtins.list[Any] = []
        where = "e.kind = 'primitive' AND r.revision = e.latest"
        if system is not None:
            where += " AND e.system = ?"
            params.append(system)
        if name_pattern is not None:
            where += " AND e.name GLOB ?"
            params.append(str(name_pattern))
        if goal_box is None:
            return self._primitives(where, params)
        low = check_array(goal_box[0], "goal_box[0]", ndim=1, finite=False)
        high = check_array(goal_box[1], "goal_box[1]", shape=low.shape, finite=False)
        if np.any(np.isnan(low)) or np.any(np.isnan(high)) or np.any(low > high):
            raise ValidationError(f"goal_box: expected low <= high, got low {low.tolist()}, high {high.tolist()}")
        table = self.goal_table(system, n_dims=low.size)
        inside = np.all((table.goals >= low) & (table.goals <= high), axis=1)
        wanted = {table.names[i] for i in np.flatnonzero(inside)}
        return [r for r in self._primitives(where, params) if r.name in wanted] if wanted else []

    def nearest(
        self, goal: ArrayLike, k: int = 1, system: str | None = None, *, scale: ArrayLike | None = None
    ) -> builtins.list[PrimitiveRecord]:
        """The ``k`` primitives whose goals are closest to ``goal`` (Euclidean, each dimension divided by
        ``scale``, shape (n_dims,)), closest first."""
        g = check_array(goal, "goal", ndim=1, min_size=1)
        k = check_int(k, "k", minimum=1)
        s = np.ones_like(g) if scale is None else check_array(scale, "scale", shape=g.shape)
        for i, si in enumerate(s):
            check_positive(si, f"scale[{i}]")
        table = self.goal_table(system, n_dims=g.size)
        if not table.names:
            return []
        dist = np.linalg.norm((table.goals - g) / s, axis=1)
        order = np.argsort(dist, kind="stable")[:k]
        return [self.get(table.names[i], int(table.revisions[i])) for i in order]

    # -- sequences -------------------------------------------------------------------------------------------
    def add_sequence(
        self, name: str, parts: Sequence[str], *, blend: float = 0.0, metadata: dict[str, Any] | None = None
    ) -> SequenceRecord:
        """Store a serial combination of stored primitives by reference, pinned to their current revisions."""
        name = validate_name(name)
        part_names = [validate_name(p, f"parts[{i}]") for i, p in enumerate(parts)]
        if len(part_names) < 1:
            raise ValidationError("parts: expected at least one primitive name, got none")
        blend = check_positive(blend, "blend", allow_zero=True)
        write_transaction(self.conn, lambda c: insert_sequence(c, name, part_names, blend, metadata, self.path))
        return self.get_sequence(name)

    def get_sequence(self, name: str) -> SequenceRecord:
        """A stored sequence. :class:`NotFoundError` if there is none of that name."""
        rows = self._read("e.name = ? AND e.kind = 'sequence' AND r.revision = e.latest", (validate_name(name),))
        if not rows:
            raise NotFoundError(f"name: no sequence named {name!r} in {self.path}")
        return sequence_from_row(rows[0][0])

    def list_sequences(self, system: str | None = None) -> builtins.list[SequenceRecord]:
        """Every stored sequence (of ``system``), by name."""
        where = "e.kind = 'sequence' AND r.revision = e.latest" + ("" if system is None else " AND e.system = ?")
        return [sequence_from_row(row) for row, _ in self._read(where, () if system is None else (system,))]

    def integrity_check(self) -> str:
        """SQLite's ``PRAGMA integrity_check`` over the whole file ("ok" for a sound file, else what is wrong)."""
        try:
            return str(self.conn.execute("PRAGMA integrity_check").fetchone()[0])
        except sqlite3.DatabaseError as exc:  # damage bad enough that the check itself stops
            return str(exc)


def open_library(path: str | os.PathLike[str] | None = None, *, readonly: bool = False,
                 busy_timeout: float | None = None) -> Library:
    """Open the library at ``path``, else ``$AEROPRIM_LIBRARY``, else the user data directory.

    The file is created (with its directory) if absent, unless ``readonly``: then it must exist and is
    opened with SQLite's ``mode=ro`` (``immutable=1`` in a read-only directory), so listing a library on a
    read-only medium works and nothing is ever written. Foreign, corrupt and newer-schema files, devices and
    FIFOs raise :class:`SchemaError` and are left unchanged. A write waits at most ``busy_timeout`` seconds
    (default ``$AEROPRIM_BUSY_TIMEOUT``, else 30) for another writer, then :class:`LibraryBusyError`.

    Parameters
    ----------
    path : path-like, optional
        The library file.
    readonly : bool
        Open for reading only (the file must exist; nothing is written).
    busy_timeout : float, optional
        Seconds a write waits for another process's write lock.
    """
    return Library(path, readonly=readonly, busy_timeout=busy_timeout)
