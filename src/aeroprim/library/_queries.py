"""Statements behind the library's geometric queries and sequences (no transactions here)."""

from __future__ import annotations

import sqlite3
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from aeroprim._errors import DuplicateNameError, IncompatibleError, NotFoundError
from aeroprim.library._sql_rows import insert_revision, now_iso

__all__ = ["GoalTable", "insert_sequence", "read_goal_table"]


@dataclass(frozen=True, eq=False)
class GoalTable:
    """The goals of the latest revisions, for fast geometric queries.

    Attributes
    ----------
    names : tuple of str, length n
    revisions : ndarray of int, shape (n,)
    goals : ndarray, shape (n, n_dims)
    signatures : tuple of str, length n
        DMP parameters (formulation, basis, gains) as the stored canonical JSON (sorted keys): primitives with
        equal signatures can be combined (after retiming, where their durations differ).
    """

    names: tuple[str, ...]
    revisions: NDArray[np.int64]
    goals: NDArray[np.float64]
    signatures: tuple[str, ...]


def read_goal_table(conn: sqlite3.Connection, system: str | None, n_dims: int | None) -> GoalTable:
    """Names, revisions, goals and parameter signatures of the latest primitives (one query, no JSON parsing)."""
    sql = ("SELECT e.name, r.revision, a.data, json_extract(r.dmp_meta, '$.params') FROM entries e "
           "JOIN revisions r ON r.name = e.name AND r.revision = e.latest "
           "JOIN arrays a ON a.revision_id = r.id AND a.key = 'goal' "
           "WHERE e.kind = 'primitive'" + ("" if system is None else " AND e.system = ?") + " ORDER BY e.name")
    rows = conn.execute(sql, () if system is None else (system,)).fetchall()
    dims = {len(r[2]) // 8 for r in rows}
    if n_dims is not None:
        rows = [r for r in rows if len(r[2]) // 8 == n_dims]
    elif len(dims) > 1:
        raise IncompatibleError(f"system: primitives of {system!r} have goals of different dimensions "
                                f"{sorted(dims)}; give n_dims")
    d = n_dims if n_dims is not None else (dims.pop() if dims else 0)
    goals = np.frombuffer(b"".join(r[2] for r in rows), dtype="<f8").reshape(len(rows), d).copy()
    return GoalTable(names=tuple(r[0] for r in rows), revisions=np.array([r[1] for r in rows], dtype=np.int64),
                     goals=goals, signatures=tuple(str(r[3]) for r in rows))


def insert_sequence(c: sqlite3.Connection, name: str, part_names: list[str], blend: float,
                    metadata: dict[str, Any] | None, path: Path) -> None:
    """Insert a sequence entry whose parts are pinned to their latest revisions."""
    if c.execute("SELECT 1 FROM entries WHERE name = ?", (name,)).fetchone() is not None:
        raise DuplicateNameError(f"name: a primitive or sequence named {name!r} exists already in {path}")
    pinned: list[dict[str, Any]] = []
    systems: set[str] = set()
    for p in part_names:
        row = c.execute("SELECT kind, system, latest FROM entries WHERE name = ?", (p,)).fetchone()
        if row is None or row[0] != "primitive":
            raise NotFoundError(f"parts: no primitive named {p!r} in {path}")
        systems.add(row[1])
        pinned.append({"name": p, "revision": int(row[2])})
    if len(systems) > 1:
        raise IncompatibleError(f"parts: primitives of different systems {sorted(systems)} cannot be chained")
    c.execute("INSERT INTO entries (name, kind, system, latest) VALUES (?, 'sequence', ?, 1)",
              (name, systems.pop()))
    insert_revision(c, name, 1, dmp=None, sequence={"parts": pinned, "blend": blend}, provenance=None,
                    learning=None, certificate=None, metadata=metadata, created=now_iso())
