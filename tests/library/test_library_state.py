"""The library's state check: the WAL-index header, read without a transaction, sees every commit of another
connection or process (WAL restarts included) and falls back to ``PRAGMA data_version`` when it cannot say."""

from __future__ import annotations

import sqlite3
import sys
from pathlib import Path

from _libhelpers import copy_in_another_process, make_dmp

from aeroprim.library import Library, open_library
from aeroprim.library._wal_index import HEADER_BYTES, WAL_INDEX_VERSION, WalIndex


def _statements(lib: Library) -> list[str]:
    seen: list[str] = []
    lib.conn.set_trace_callback(seen.append)
    return seen


def test_a_warm_check_runs_no_statement_and_every_write_of_another_process_is_seen(lib: Library,
                                                                                   lib_path: Path) -> None:
    lib.add("a", make_dmp((1.0, 1.0)), system="uav2d")
    table = lib.goal_table("uav2d")
    assert lib._wal is not None and lib._wal.mapped  # a WAL library: the -shm is read directly
    seen = _statements(lib)
    assert lib.goal_table("uav2d") is table and not seen  # unchanged: no PRAGMA, no query, no lock
    names = ["a"]
    # checkpoints between the writes: PASSIVE, and RESTART/TRUNCATE make the next writer start the WAL over
    for i, mode in enumerate(["none", "PASSIVE", "RESTART", "TRUNCATE", "none", "TRUNCATE"]):
        copy_in_another_process(lib_path, f"b{i}", mode)
        names.append(f"b{i}")
        seen.clear()
        table = lib.goal_table("uav2d")
        assert table.names == tuple(sorted(names)), mode
        assert seen  # read again
        seen.clear()
        assert lib.goal_table("uav2d") is table and not seen


def test_every_commit_of_another_connection_changes_the_header(lib: Library, lib_path: Path) -> None:
    lib.add("a", make_dmp((1.0, 1.0)), system="uav2d")
    lib.goal_table("uav2d")
    assert lib._wal is not None
    before = lib._wal.header()
    headers = {before}
    with open_library(lib_path) as other:
        for i in range(12):
            other.add(f"c{i}", make_dmp((2.0, 1.0 + i)), system="uav2d")
            if i % 4 == 3:
                other.conn.execute("PRAGMA wal_checkpoint(TRUNCATE)")
            h = lib._wal.header()
            assert h is not None and h not in headers  # never a header seen before
            headers.add(h)
            assert f"c{i}" in lib.goal_table("uav2d").names


def test_without_a_trusted_header_data_version_answers(lib: Library, lib_path: Path, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    lib.add("a", make_dmp((1.0, 1.0)), system="uav2d")
    table = lib.goal_table("uav2d")
    assert lib._wal is not None
    monkeypatch.setattr(lib._wal, "header", lambda: None)  # e.g. a writer between its two copies
    seen = _statements(lib)
    assert lib.goal_table("uav2d") is not table  # the token changed kind: read again ...
    assert any("data_version" in s for s in seen)
    seen.clear()
    table = lib.goal_table("uav2d")
    assert [s for s in seen if "data_version" in s] and not [s for s in seen if "SELECT" in s]  # ... once
    with open_library(lib_path) as other:
        other.add("b", make_dmp((2.0, 1.0)), system="uav2d")
    assert lib.goal_table("uav2d").names == ("a", "b")


def _shm(first: bytes, second: bytes) -> WalIndex:
    return WalIndex(memoryview(bytearray(first + second)))


def test_the_header_is_trusted_only_when_both_copies_agree_and_it_is_initialised() -> None:
    version = WAL_INDEX_VERSION.to_bytes(4, sys.byteorder)
    good = version + bytes(4) + (7).to_bytes(4, sys.byteorder) + b"\x01" + bytes(HEADER_BYTES - 13)
    assert _shm(good, good).header() == good
    moved = good[:20] + b"\x05" + good[21:]  # mxFrame of a commit under way: the second copy written first
    assert _shm(good, moved).header() is None
    not_init = good[:12] + b"\x00" + good[13:]
    assert _shm(not_init, not_init).header() is None
    other = (3007001).to_bytes(4, sys.byteorder) + good[4:]
    assert _shm(other, other).header() is None
    index = _shm(good, good)
    index.close()
    index.close()
    assert index.header() is None and not index.mapped


def test_no_index_to_read_outside_wal_mode(tmp_path: Path) -> None:
    conn = sqlite3.connect(tmp_path / "plain.sqlite")
    try:
        conn.execute("CREATE TABLE t (x)")
        assert not WalIndex.open(conn).mapped  # a rollback journal: PRAGMA data_version answers
        conn.execute("PRAGMA journal_mode = WAL")
        conn.execute("INSERT INTO t VALUES (1)")
        conn.commit()
        index = WalIndex.open(conn)
        assert index.mapped
        index.close()
        conn.execute("PRAGMA locking_mode = EXCLUSIVE")
        assert not WalIndex.open(conn).mapped
    finally:
        conn.close()
    memory = sqlite3.connect(":memory:")
    assert not WalIndex.open(memory).mapped
    memory.close()


def test_a_read_only_library_still_sees_writes(lib: Library, lib_path: Path) -> None:
    lib.add("a", make_dmp((1.0, 1.0)), system="uav2d")
    with open_library(lib_path, readonly=True) as ro:
        assert ro.goal_table("uav2d").names == ("a",)
        lib.add("b", make_dmp((2.0, 1.0)), system="uav2d")
        assert ro.goal_table("uav2d").names == ("a", "b")
