"""Helpers of the library tests: small primitives with known goals."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np

from aeroprim.primitives import DMP, DMPParams

PARAMS = DMPParams(n_basis=8)


def make_dmp(goal: tuple[float, ...] | np.ndarray, seed: int = 0, duration: float = 2.0,
             params: DMPParams = PARAMS) -> DMP:
    """A primitive from the origin to ``goal`` with seeded random weights."""
    g = np.asarray(goal, dtype=float)
    rng = np.random.default_rng(seed)
    return DMP(weights=rng.normal(scale=50.0, size=(g.size, params.n_basis)), start=np.zeros(g.size), goal=g,
               duration=duration, params=params, state_names=tuple(f"s{i}" for i in range(g.size)),
               units=tuple("m" for _ in range(g.size)))


# another process, plain sqlite3 (no aeroprim): copies primitive 'a' under a new name, then checkpoints
_COPY = """
    import sqlite3, sys
    path, name, mode = sys.argv[1], sys.argv[2], sys.argv[3]
    c = sqlite3.connect(path, isolation_level=None)
    c.execute("BEGIN IMMEDIATE")
    c.execute("INSERT INTO entries (name, kind, system, latest) SELECT ?, kind, system, latest FROM entries "
              "WHERE name = 'a'", (name,))
    c.execute("INSERT INTO revisions (name, revision, created, dmp_meta, sequence, provenance, learning, "
              "certificate, metadata) SELECT ?, revision, created, dmp_meta, sequence, provenance, learning, "
              "certificate, metadata FROM revisions WHERE name = 'a'", (name,))
    new = c.execute("SELECT id FROM revisions WHERE name = ?", (name,)).fetchone()[0]
    c.execute("INSERT INTO arrays SELECT ?, key, dtype, shape, data FROM arrays WHERE revision_id = "
              "(SELECT id FROM revisions WHERE name = 'a')", (new,))
    c.execute("COMMIT")
    if mode != "none":
        c.execute(f"PRAGMA wal_checkpoint({mode})")
    c.close()
"""


def copy_in_another_process(path: Path, name: str, checkpoint: str) -> None:
    """Another process (plain sqlite3, no aeroprim) copies primitive 'a' of ``path`` as ``name``, then runs
    ``PRAGMA wal_checkpoint(checkpoint)`` (unless ``"none"``)."""
    subprocess.run([sys.executable, "-c", textwrap.dedent(_COPY), str(path), name, checkpoint], check=True,
                   timeout=60)
