"""The library side of a build: which task keys are done, and storing finished tasks in batched transactions.

A batch is one ``BEGIN IMMEDIATE ... COMMIT``: its primitives (entries, revision 1, arrays) and its
``build_tasks`` rows appear together or not at all, so an interrupted build loses at most the batch in flight and
never leaves a primitive without its task row (or the reverse). A key already present is skipped inside the
transaction, so storing the same result twice (a task retried after its worker died) stores it once.
"""

from __future__ import annotations

import json
import sqlite3
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

from aeroprim.library._codec import encode_json
from aeroprim.library._schema import write_transaction
from aeroprim.library._sql_rows import now_iso

__all__ = ["TaskRow", "read_tasks", "stored_keys", "write_batch"]


@dataclass(frozen=True)
class TaskRow:
    """One recorded build task.

    Attributes
    ----------
    key : str
    status : {"stored", "failed"}
    name : str or None
        The primitive's name when stored.
    kind, reason : str or None
        Why it failed.
    start, goal : tuple of float
    details : dict
        MPC outcome, imitation error, feasibility, stage timings.
    """

    key: str
    status: str
    name: str | None
    kind: str | None
    reason: str | None
    start: tuple[float, ...]
    goal: tuple[float, ...]
    details: dict[str, Any]


def stored_keys(conn: sqlite3.Connection, keys: Iterable[str] | None = None) -> set[str]:
    """Keys already recorded (stored or failed); only those among ``keys`` when given."""
    if keys is None:
        return {r[0] for r in conn.execute("SELECT key FROM build_tasks")}
    wanted = list(keys)
    found: set[str] = set()
    for i in range(0, len(wanted), 500):
        chunk = wanted[i:i + 500]
        marks = ",".join("?" * len(chunk))
        found.update(r[0] for r in conn.execute(f"SELECT key FROM build_tasks WHERE key IN ({marks})", chunk))
    return found


def read_tasks(conn: sqlite3.Connection, system: str | None = None) -> list[TaskRow]:
    """Every recorded build task (of ``system``), by key.

    Parameters
    ----------
    conn : sqlite3.Connection
        An open library's connection (:attr:`Library.conn`).
    system : str, optional

    Returns
    -------
    list of TaskRow
    """
    sql = "SELECT key, status, name, kind, reason, start, goal, details FROM build_tasks"
    rows = conn.execute(sql + ("" if system is None else " WHERE system = ?") + " ORDER BY key",
                        () if system is None else (system,))
    return [TaskRow(key=r[0], status=r[1], name=r[2], kind=r[3], reason=r[4], start=tuple(json.loads(r[5])),
                    goal=tuple(json.loads(r[6])), details=json.loads(r[7])) for r in rows]


def _details(result: dict[str, Any]) -> dict[str, Any]:
    return {k: result[k] for k in ("mpc", "imitation_rmse", "feasibility", "timings") if k in result}


def _insert(c: sqlite3.Connection, system: str, settings: dict[str, Any], result: dict[str, Any],
            created: str) -> bool:
    key = result["key"]
    if c.execute("SELECT 1 FROM build_tasks WHERE key = ?", (key,)).fetchone() is not None:
        return False
    name = None
    if result["status"] == "stored":
        name = result["name"]
        provenance = {"source": "aeroprim library build", "build_key": key, "demonstration": {
            "kind": "mpc_point_stabilization", "mpc": settings["mpc"], "start": result["start"],
            "goal": result["goal"], **result.get("mpc", {})}, "n_basis": settings["n_basis"],
            "formulation": settings["formulation"]}
        metadata = {"build_key": key, "imitation_rmse": result.get("imitation_rmse"),
                    "feasibility": result.get("feasibility")}
        c.execute("INSERT INTO entries (name, kind, system, latest) VALUES (?, 'primitive', ?, 1)", (name, system))
        cur = c.execute(
            "INSERT INTO revisions (name, revision, created, dmp_meta, sequence, provenance, learning, "
            "certificate, metadata) VALUES (?, 1, ?, ?, NULL, ?, NULL, ?, ?)",
            (name, created, result["dmp_meta"], encode_json(provenance, "provenance"),
             encode_json(result.get("certificate"), "certificate"), encode_json(metadata, "metadata")))
        c.executemany("INSERT INTO arrays (revision_id, key, dtype, shape, data) VALUES (?, ?, ?, ?, ?)",
                      [(cur.lastrowid, k, dtype, shape, bytes(data))
                       for k, (dtype, shape, data) in sorted(result["arrays"].items())])
    c.execute("INSERT INTO build_tasks (key, system, status, name, kind, reason, start, goal, details, created) "
              "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
              (key, system, result["status"], name, result.get("kind"), result.get("reason"),
               json.dumps(result["start"]), json.dumps(result["goal"]),
               encode_json(_details(result), "details"), created))
    return True


def write_batch(conn: sqlite3.Connection, system: str, settings: dict[str, Any],
                results: Sequence[dict[str, Any]]) -> int:
    """Store finished tasks (see :func:`aeroprim.library._build_task.run_task`) in one transaction.

    Returns
    -------
    int
        How many were new (a key already recorded is skipped).
    """
    if not results:
        return 0
    created = now_iso()
    return write_transaction(conn, lambda c: sum(_insert(c, system, settings, r, created) for r in results))
