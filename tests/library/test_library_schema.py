"""The file itself: foreign, corrupt, truncated and newer files are refused unchanged; migrations are atomic."""

from __future__ import annotations

import hashlib
import sqlite3
from pathlib import Path

import pytest
from _libhelpers import make_dmp

from aeroprim._errors import LibraryError, SchemaError
from aeroprim.library import SCHEMA_VERSION, open_library
from aeroprim.library import _schema as schema
from aeroprim.library._schema import APPLICATION_ID


def _fingerprint(path: Path) -> tuple[str, list[str]]:
    """The file's hash and the names of the files beside it (no -wal/-shm may appear)."""
    return hashlib.sha256(path.read_bytes()).hexdigest(), sorted(p.name for p in path.parent.iterdir())


def _filled(path: Path, n: int = 3) -> Path:
    with open_library(path) as lib:
        for i in range(n):
            lib.add(f"p{i}", make_dmp((1.0 + i, 1.0, 0.0), seed=i), system="uav2d")
    assert not Path(f"{path}-wal").exists()  # the last close checkpoints the WAL into the file
    return path


def test_new_file_is_stamped_as_an_aeroprim_library(lib_path: Path) -> None:
    _filled(lib_path, 1)
    with sqlite3.connect(lib_path) as c:
        assert c.execute("PRAGMA application_id").fetchone()[0] == APPLICATION_ID
        assert c.execute("PRAGMA user_version").fetchone()[0] == SCHEMA_VERSION
        assert c.execute("PRAGMA journal_mode").fetchone()[0] == "wal"


def test_an_empty_file_becomes_a_library(lib_path: Path) -> None:
    lib_path.write_bytes(b"")
    with open_library(lib_path) as lib:
        lib.add("p", make_dmp((1.0, 1.0)), system="uav2d")
        assert lib.names() == ["p"]


@pytest.mark.parametrize("content", [b"hello, I am a text file\n" * 100, bytes(range(256)) * 40])
def test_a_file_that_is_not_sqlite_is_refused_unchanged(lib_path: Path, content: bytes) -> None:
    lib_path.write_bytes(content)
    before = _fingerprint(lib_path)
    with pytest.raises(SchemaError, match="not an SQLite database"):
        open_library(lib_path)
    assert _fingerprint(lib_path) == before


def test_a_foreign_sqlite_database_is_refused_unchanged(lib_path: Path) -> None:
    with sqlite3.connect(lib_path) as c:
        c.execute("CREATE TABLE photos (id INTEGER PRIMARY KEY, path TEXT)")
        c.execute("INSERT INTO photos (path) VALUES ('a.jpg')")
    c.close()
    before = _fingerprint(lib_path)
    with pytest.raises(SchemaError, match="not an aeroprim library"):
        open_library(lib_path)
    assert _fingerprint(lib_path) == before


def test_a_newer_schema_is_refused_unchanged(lib_path: Path) -> None:
    _filled(lib_path)
    with sqlite3.connect(lib_path) as c:
        c.execute(f"PRAGMA user_version = {SCHEMA_VERSION + 1}")
    c.close()
    before = _fingerprint(lib_path)
    with pytest.raises(SchemaError, match=f"schema version {SCHEMA_VERSION + 1} is newer"):
        open_library(lib_path)
    assert _fingerprint(lib_path) == before


def test_a_corrupt_library_is_refused_unchanged(lib_path: Path) -> None:
    _filled(lib_path, 20)
    data = bytearray(lib_path.read_bytes())
    page = 4096
    assert len(data) > 4 * page
    data[2 * page: 3 * page] = b"\xa5" * page  # trash a b-tree page in the middle
    lib_path.write_bytes(bytes(data))
    before = _fingerprint(lib_path)
    with pytest.raises(SchemaError, match="corrupt|not a readable"):
        open_library(lib_path)
    assert _fingerprint(lib_path) == before


def test_a_truncated_library_is_refused_unchanged(lib_path: Path) -> None:
    _filled(lib_path, 20)
    data = lib_path.read_bytes()
    lib_path.write_bytes(data[: len(data) // 3])
    before = _fingerprint(lib_path)
    with pytest.raises(SchemaError):
        open_library(lib_path)
    assert _fingerprint(lib_path) == before


def test_a_directory_is_refused(tmp_path: Path) -> None:
    with pytest.raises(SchemaError, match="directory"):
        open_library(tmp_path)


def test_a_migration_upgrades_in_place_and_keeps_the_data(lib_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    _filled(lib_path)
    step = "ALTER TABLE entries ADD COLUMN note TEXT"
    monkeypatch.setattr(schema, "MIGRATIONS", [*schema.MIGRATIONS, step])
    monkeypatch.setattr(schema, "SCHEMA_VERSION", SCHEMA_VERSION + 1)
    with open_library(lib_path) as lib:
        assert lib.names() == ["p0", "p1", "p2"] and lib.get("p1").goal.tolist() == [2.0, 1.0, 0.0]
        assert lib.conn.execute("PRAGMA user_version").fetchone()[0] == SCHEMA_VERSION + 1
        cols = [r[1] for r in lib.conn.execute("PRAGMA table_info(entries)")]
        assert "note" in cols


def test_a_failing_migration_changes_nothing(lib_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    _filled(lib_path)
    steps = "ALTER TABLE entries ADD COLUMN note TEXT; ALTER TABLE no_such_table ADD COLUMN x TEXT"
    monkeypatch.setattr(schema, "MIGRATIONS", [*schema.MIGRATIONS, steps])
    monkeypatch.setattr(schema, "SCHEMA_VERSION", SCHEMA_VERSION + 1)
    with pytest.raises(LibraryError, match="rolled back"):
        open_library(lib_path)
    with sqlite3.connect(lib_path) as c:
        assert c.execute("PRAGMA user_version").fetchone()[0] == SCHEMA_VERSION
        assert "note" not in [r[1] for r in c.execute("PRAGMA table_info(entries)")]
        assert c.execute("SELECT count(*) FROM entries").fetchone()[0] == 3
    c.close()
    monkeypatch.undo()
    with open_library(lib_path) as lib:
        assert lib.names() == ["p0", "p1", "p2"]


def test_loading_never_unpickles(lib_path: Path) -> None:
    """A stored array whose dtype says 'object' is refused: the decoder builds numeric arrays only."""
    _filled(lib_path, 1)
    with sqlite3.connect(lib_path) as c:
        c.execute("UPDATE arrays SET dtype = '|O' WHERE key = 'weights'")
    c.close()
    with open_library(lib_path) as lib, pytest.raises(SchemaError, match="dtype"):
        lib.get("p0")


def test_opening_checks_a_bounded_part_and_a_damaged_record_is_found_when_read(lib_path: Path) -> None:
    _filled(lib_path, 20)
    with sqlite3.connect(lib_path) as c:
        c.execute("PRAGMA wal_checkpoint(TRUNCATE)")
        root = c.execute("SELECT rootpage FROM sqlite_master WHERE name = 'arrays'").fetchone()[0]
    c.close()
    data = bytearray(lib_path.read_bytes())
    page = 4096
    data[(root - 1) * page + 100: root * page] = b"\xa5" * (page - 100)  # the arrays b-tree, not the schema
    lib_path.write_bytes(bytes(data))
    with open_library(lib_path) as lib:  # no pass over the whole file on open
        assert lib.names()[:2] == ["p0", "p1"]
        with pytest.raises(SchemaError, match="damaged"):
            lib.list()
        assert lib.integrity_check() != "ok"
