"""Durability and concurrency: SIGKILL mid-write loses nothing committed; concurrent writers lose nothing."""

from __future__ import annotations

import multiprocessing
import os
import signal
import sqlite3
import subprocess
import sys
import textwrap
import time
from pathlib import Path

from aeroprim.library import open_library

_SRC = str(Path(__file__).resolve().parents[2] / "src")
_HELPERS = str(Path(__file__).resolve().parent)


_WRITER = """
    import sys
    from aeroprim.library import open_library
    from aeroprim.primitives import DMPParams
    from _libhelpers import make_dmp
    path, tag, n = sys.argv[1], sys.argv[2], int(sys.argv[3])
    big = DMPParams(n_basis=int(sys.argv[4]))
    with open_library(path) as lib:
        for i in range(n):
            lib.add(f"{tag}-{i}", make_dmp((1.0 + i, 2.0, 0.0), seed=i, params=big), system="uav2d",
                    learning={"costs": list(range(50))})
            print(f"committed {tag}-{i}", flush=True)
"""


def _spawn(path: Path, tag: str, n: int, n_basis: int) -> subprocess.Popen[str]:
    cmd = [sys.executable, "-c", textwrap.dedent(_WRITER), str(path), tag, str(n), str(n_basis)]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([_SRC, _HELPERS, os.environ.get("PYTHONPATH", "")])}
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)


def test_sigkill_in_the_middle_of_writing_keeps_every_committed_primitive(lib_path: Path) -> None:
    proc = _spawn(lib_path, "k", 100_000, 4000)  # ~100 kB per primitive: the kill lands inside a write
    committed: list[str] = []
    assert proc.stdout is not None
    deadline = time.monotonic() + 60
    while len(committed) < 8 and time.monotonic() < deadline:
        line = proc.stdout.readline()
        if not line:
            break
        committed.append(line.split()[1])
    time.sleep(0.013)  # land somewhere inside a later transaction
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL, proc.stderr.read() if proc.stderr else ""
    committed += [ln.split()[1] for ln in proc.stdout.read().splitlines() if ln.startswith("committed")]
    assert len(committed) >= 8
    # the raw file is sound before aeroprim even touches it (SQLite recovers from the WAL)
    with sqlite3.connect(lib_path) as c:
        assert c.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
    with open_library(lib_path) as lib:
        assert lib.integrity_check() == "ok"
        names = set(lib.names())
        assert set(committed) <= names  # everything acknowledged is there ...
        assert len(names) <= len(committed) + 1  # ... and at most the one in flight besides
        for name in committed:
            rec = lib.get(name)
            assert rec.dmp.n_basis == 4000 and rec.learning == {"costs": list(range(50))}


def _writer(path: str, tag: str, n: int) -> None:
    """Child process (forked): add ``n`` primitives and update the shared one after each."""
    from _libhelpers import make_dmp

    with open_library(path) as lib:
        for i in range(n):
            lib.add(f"{tag}-{i}", make_dmp((1.0 + i, 2.0, 0.0), seed=i), system="uav2d")
            lib.update("shared", learning={"by": tag, "i": i})


def test_concurrent_writers_lose_nothing(lib_path: Path) -> None:
    from _libhelpers import make_dmp

    n_procs, n_each = 3, 12
    with open_library(lib_path) as lib:
        lib.add("shared", make_dmp((1.0, 1.0, 0.0)), system="uav2d")
    ctx = multiprocessing.get_context("fork")  # the parent has aeroprim imported already: fast start
    procs = [ctx.Process(target=_writer, args=(str(lib_path), f"w{p}", n_each)) for p in range(n_procs)]
    for p in procs:
        p.start()
    for p in procs:
        p.join(timeout=120)
        assert p.exitcode == 0
    with open_library(lib_path) as lib:
        assert lib.integrity_check() == "ok"
        assert len(lib) == 1 + n_procs * n_each
        assert set(lib.names()) == {"shared"} | {f"w{p}-{i}" for p in range(n_procs) for i in range(n_each)}
        # every read-modify-write update made its own revision: none was lost to a race
        assert lib.get("shared").revision == 1 + n_procs * n_each
        revs = lib.history("shared")
        assert [r.revision for r in revs] == list(range(1, 2 + n_procs * n_each))
        by = sorted(f"{(r.learning or {}).get('by')}-{(r.learning or {}).get('i')}" for r in revs[1:])
        assert by == sorted(f"w{p}-{i}" for p in range(n_procs) for i in range(n_each))


def test_an_open_library_sees_every_write_of_another_process(lib_path: Path) -> None:
    """A library this process created, and a second connection opened beside it, keep seeing another
    process's commits, through WAL checkpoints and restarts (a descriptor of the file opened and closed here
    while a connection was open dropped SQLite's shared lock: the other process then reset the WAL under it,
    and every later read was stale)."""
    from _libhelpers import copy_in_another_process, make_dmp

    with open_library(lib_path) as lib:  # created: the schema is written under this connection's locks
        lib.add("a", make_dmp((1.0, 1.0)), system="uav2d")
        with open_library(lib_path) as beside:  # opening it again reads the file's header
            names = {"a"}
            for i, mode in enumerate(["none", "TRUNCATE", "PASSIVE", "RESTART"]):
                copy_in_another_process(lib_path, f"b{i}", mode)
                names.add(f"b{i}")
                assert set(lib.names()) == names and set(beside.names()) == names, mode
                assert set(lib.goal_table("uav2d").names) == names
