"""A careless or hostile user at the command line: every case of issue 21, refused in one line or done right.

``REFUSED``: an ``aeroprim`` command line (placeholders from the ``files`` fixture) that must end with exit code
2, nothing on stdout and one line ``aeroprim: error: <ErrorClass>: <message>`` on stderr, before any work and
with nothing written. Cases are grouped as the issue counts them: ``destructive`` (would lose or corrupt
data), ``limit`` (a size that cannot fit, refused before allocation), ``bad-input`` (nonsense accepted in
silence, tracebacks, hangs). ``ACCEPTED``: valid-but-odd requests that used to be refused and now work.
"""

from __future__ import annotations

import json
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from typer.testing import CliRunner

import aeroprim._interrupt as interrupt
import aeroprim.experiments as experiments
from aeroprim.cli import app
from aeroprim.library import export_primitive, open_library
from aeroprim.primitives import DMPParams, fit_dmp, save_dmp

runner = CliRunner()
T = np.linspace(0.0, 1.0, 101)
Y = np.stack([T**2, np.sin(T)], axis=1)
REPO = Path(__file__).resolve().parents[2]
PX4 = REPO.parent / "shared" / "data" / "px4" / "sample.ulg"


@pytest.fixture(scope="module")
def files(tmp_path_factory: pytest.TempPathFactory) -> dict[str, str]:
    tmp = tmp_path_factory.mktemp("adversarial")
    np.savez(tmp / "demo.npz", t=T, y=Y)
    (tmp / "demo.csv").write_text("t,x,y\n" + "\n".join(f"{a},{b},{c}" for a, b, c in zip(T, Y[:, 0], Y[:, 1],
                                                                                            strict=True)))
    dmp = fit_dmp(T, Y, params=DMPParams(n_basis=10)).dmp
    save_dmp(tmp / "p.npz", dmp)
    with open_library(tmp / "lib.sqlite") as lib:
        for name in ("a", "b", "hover.npz"):
            lib.add(name, dmp, system="demo")
        rec = lib.get("a")
    with open_library(tmp / "other.sqlite") as other:
        other.add("x", dmp, system="uav2d")
    export_primitive(rec, tmp / "a_export.npz")
    nested = "[" * 5000 + "1" + "]" * 5000  # deeper than Python's recursion limit
    with np.load(tmp / "a_export.npz") as data:
        arrays = {k: data[k] for k in data.files}
    doc = json.loads(str(arrays["record"]))
    text = json.dumps({**doc, "metadata": {"deep": 0}}).replace('"deep": 0', '"deep": ' + nested)
    np.savez(tmp / "nested_export.npz", **{**arrays, "record": np.str_(text)})
    os.mkfifo(tmp / "fifo")
    os.mkfifo(tmp / "pipe.npz")
    (tmp / "other_lib.npz").write_bytes((tmp / "other.sqlite").read_bytes())
    (tmp / "notes.npz").write_text("my notes\n")
    (tmp / "header.ulg").write_bytes(b"ULog\x01\x12\x35\x01" + (1000).to_bytes(8, "little"))
    (tmp / "dir.npz").mkdir()
    (tmp / "link.npz").symlink_to(tmp / "lib.sqlite")
    return {"tmp": str(tmp), "lib": str(tmp / "lib.sqlite"), "other": str(tmp / "other.sqlite"),
            **{p.stem.replace(".", "_") + p.suffix.replace(".", "_"): str(p) for p in tmp.iterdir()}}


L = ["--library", "{lib}"]

#: (id, group, argv, error class, message fragment)
REFUSED: list[tuple[str, str, list[str], str, str]] = [
    # -- destructive: outputs that would replace data nobody asked to replace
    ("out-is-library", "destructive", ["imitate", "{demo_npz}", "--name", "n1", *L, "--out", "{lib}"],
     "ValidationError", "--out: expected a .npz path"),
    ("out-is-library-npz-name", "destructive", ["imitate", "{demo_npz}", "--name", "n1", *L, "--out", "{link_npz}"],
     "ValidationError", "is the maneuver library this command uses"),
    ("export-onto-library", "destructive", ["library", "export", "a", "{link_npz}", *L], "ValidationError",
     "is the maneuver library this command uses"),
    ("export-onto-library-forced", "destructive", ["library", "export", "a", "{link_npz}", *L, "--force"],
     "ValidationError", "is the maneuver library this command uses"),
    ("export-onto-other-library", "destructive", ["library", "export", "a", "{other_lib_npz}", *L],
     "ValidationError", "exists and is an SQLite database"),
    ("export-onto-foreign", "destructive", ["library", "export", "a", "{notes_npz}", *L], "ValidationError",
     "a file that aeroprim did not write"),
    ("export-onto-dir", "destructive", ["library", "export", "a", "{dir_npz}", *L], "ValidationError",
     "is a directory"),
    ("export-onto-device", "destructive", ["library", "export", "a", "/dev/null", *L], "ValidationError",
     "expected a .npz path"),
    ("rollout-out-foreign", "destructive", ["rollout", "a", *L, "--out", "{notes_npz}"], "ValidationError",
     "refusing to replace it"),
    ("rollout-out-library", "destructive", ["rollout", "a", *L, "--out", "{link_npz}"], "ValidationError",
     "is the maneuver library"),
    ("rollout-out-dir", "destructive", ["rollout", "a", *L, "--out", "{dir_npz}"], "ValidationError",
     "is a directory"),
    ("rollout-out-missing-dir", "destructive", ["rollout", "a", *L, "--out", "{tmp}/no/such/r.csv"],
     "ValidationError", "does not exist"),
    ("rollout-out-suffix", "destructive", ["rollout", "a", *L, "--out", "{tmp}/r.txt"], "ValidationError",
     "expected a .npz or .csv path"),
    ("imitate-out-missing-dir", "destructive", ["imitate", "{demo_npz}", "--name", "pp", *L, "--out",
                                                "{tmp}/missing/dir/p.npz"], "ValidationError", "does not exist"),
    ("imitate-out-fifo", "destructive", ["imitate", "{demo_npz}", "--out", "{pipe_npz}"], "ValidationError",
     "is a FIFO"),
    ("imitate-out-foreign", "destructive", ["imitate", "{demo_npz}", "--out", "{notes_npz}"], "ValidationError",
     "pass --force to replace it"),
    ("imitate-duplicate-name", "destructive", ["imitate", "{demo_npz}", "--name", "a", *L, "--out", "{tmp}/q.npz"],
     "DuplicateNameError", "exists already"),
    ("mpc-out-library", "destructive", ["mpc", "stabilize", "--out", "{link_npz}"], "ValidationError",
     "an SQLite database"),
    ("mpc-out-dir", "destructive", ["mpc", "stabilize", "--out", "{dir_npz}"], "ValidationError", "is a directory"),
    ("reproduce-out-file", "destructive", ["reproduce", "--out", "{notes_npz}"], "ValidationError",
     "is a file; expected a folder"),
    ("reproduce-out-fifo", "destructive", ["reproduce", "--out", "{fifo}"], "ValidationError", "is a FIFO"),
    ("reproduce-out-missing-parent", "destructive", ["reproduce", "--out", "{tmp}/no/such/out"], "ValidationError",
     "does not exist"),
    # -- limits: sizes that cannot fit, refused before allocation, naming the option
    ("n-basis-over-cap", "limit", ["imitate", "{demo_npz}", "--n-basis", "100000000"], "ValidationError",
     "n_basis: expected an integer <= 10000"),
    ("learn-dt-tiny", "limit", ["learn", "a", *L, "--dt", "1e-9"], "ValidationError", "--dt 1e-09 s over the"),
    ("learn-dt-long", "limit", ["learn", "a", *L, "--dt", "5"], "ValidationError", "--dt: expected a step no longer"),
    ("learn-dt-nan", "limit", ["learn", "a", *L, "--dt", "nan"], "ValidationError", "dt: expected a finite number"),
    ("learn-rollouts-over-cap", "limit", ["learn", "a", *L, "--rollouts", "100000000"], "ValidationError",
     "n_rollouts: expected an integer <= 100000"),
    ("mpc-horizon-huge", "limit", ["mpc", "stabilize", "--horizon", "100000"], "ValidationError",
     "with --horizon 100,000 needs about"),
    ("mpc-horizon-memory", "limit", ["mpc", "stabilize", "--horizon", "100000000000"], "ValidationError",
     "--horizon 100,000,000,000 needs"),
    ("mpc-dt-tiny", "limit", ["mpc", "stabilize", "--dt", "1e-9"], "ValidationError", "only a larger --dt would fit"),
    ("rollout-dt-huge", "limit", ["rollout", "a", *L, "--dt", "1e300"], "ValidationError",
     "--dt: expected a step no longer than the rollout"),
    ("rollout-duration-huge", "limit", ["rollout", "a", *L, "--duration", "1e300"], "ValidationError",
     "--duration: expected a duration in (0, 100000]"),
    ("rollout-duration-tiny", "limit", ["rollout", "a", *L, "--duration", "1e-300"], "ValidationError",
     "--dt: expected a step no longer than the rollout"),
    ("rollout-t-end-huge", "limit", ["rollout", "a", *L, "--t-end", "1e300"], "ValidationError",
     "--t-end: expected a duration"),
    ("combine-duration-huge", "limit", ["combine", "a", "b", "--alpha", "0.5,0.5", "--name", "c", *L,
                                        "--duration", "1e300"], "ValidationError", "--duration: expected a duration"),
    ("show-revision-overflow", "limit", ["library", "show", "a", "--revision", "9223372036854775808", *L],
     "ValidationError", "revision: expected an integer in [1, 9223372036854775807]"),
    # -- bad input: nonsense numbers, devices, FIFOs, damaged files
    ("goal-empty-field", "bad-input", ["rollout", "a", *L, "--goal", "1,,2"], "ValidationError",
     "--goal: expected comma-separated numbers such as 1.5,1.5,0, got empty field at position 2"),
    ("goal-leading-commas", "bad-input", ["mpc", "stabilize", "--goal", ",,,1,2,3"], "ValidationError",
     "empty field at position 1"),
    ("goal-trailing-comma", "bad-input", ["rollout", "a", *L, "--goal", "1,2,"], "ValidationError",
     "empty field at position 3"),
    ("goal-underscore", "bad-input", ["mpc", "stabilize", "--goal", "1_0,0,0"], "ValidationError",
     "field 1 ('1_0') is not an ASCII decimal number"),
    ("goal-arabic-indic", "bad-input", ["rollout", "a", *L, "--goal", "\u0661,\u0662"], "ValidationError",
     "is not an ASCII decimal number"),
    ("goal-fullwidth", "bad-input", ["rollout", "a", *L, "--goal", "\uff11,2"], "ValidationError",
     "is not an ASCII decimal number"),
    ("goal-inf", "bad-input", ["rollout", "a", *L, "--goal", "inf,1"], "ValidationError",
     "field 1 ('inf') is not an ASCII decimal number"),
    ("goal-nan", "bad-input", ["rollout", "a", *L, "--goal", "1,nan"], "ValidationError",
     "field 2 ('nan') is not an ASCII decimal number"),
    ("goal-overflow", "bad-input", ["rollout", "a", *L, "--goal", "1e400,1"], "ValidationError",
     "too large for a floating-point number"),
    ("goal-hex", "bad-input", ["rollout", "a", *L, "--goal", "0x10,1"], "ValidationError",
     "is not an ASCII decimal number"),
    ("goal-spaces-inside", "bad-input", ["rollout", "a", *L, "--goal", "1 2,3"], "ValidationError",
     "is not an ASCII decimal number"),
    ("goal-semicolon", "bad-input", ["rollout", "a", *L, "--goal", "1;2"], "ValidationError",
     "is not an ASCII decimal number"),
    ("goal-empty", "bad-input", ["rollout", "a", *L, "--goal", ""], "ValidationError", "got nothing"),
    ("start-empty-field", "bad-input", ["rollout", "a", *L, "--start", "0,,0"], "ValidationError",
     "--start: expected comma-separated numbers"),
    ("alpha-empty-field", "bad-input", ["combine", "a", "b", "--alpha", "0.5,,0.5", "--name", "c", *L],
     "ValidationError", "--alpha: expected comma-separated numbers"),
    ("alpha-one-primitive", "bad-input", ["combine", "a", "--alpha", "1", "--name", "c", *L], "ValidationError",
     "needs two or more primitives"),
    ("combine-same-twice", "bad-input", ["combine", "a", "a", "--alpha", "0.5,0.5", "--name", "c", *L],
     "ValidationError", "each primitive once"),
    ("mpc-q-empty-field", "bad-input", ["mpc", "stabilize", "--q", "1,,5,0.1"], "ValidationError",
     "--q: expected comma-separated numbers"),
    ("mpc-r-fullwidth", "bad-input", ["mpc", "stabilize", "--r", "0.5,\uff10"], "ValidationError",
     "--r: field 2"),
    ("synthesize-goal-empty-field", "bad-input", ["synthesize", "--system", "uav2d", "--goal", "1,,1", *L],
     "ValidationError", "--goal: expected comma-separated numbers"),
    ("learn-via-without-cost", "bad-input", ["learn", "a", *L, "--via", "1,1"], "ValidationError",
     "--via: applies to --cost via only"),
    ("learn-via-time-without-cost", "bad-input", ["learn", "a", *L, "--via-time", "0.5"], "ValidationError",
     "--via-time: applies to --cost via only"),
    ("learn-via-time-after-end", "bad-input", ["learn", "a", *L, "--cost", "via", "--via", "1,1", "--via-time",
                                               "5"], "ValidationError", "--via-time: expected a time within"),
    ("learn-via-time-negative", "bad-input", ["learn", "a", *L, "--cost", "via", "--via", "1,1", "--via-time",
                                              "-1"], "ValidationError", "--via-time: expected a time within"),
    ("learn-q-huge", "bad-input", ["learn", "a", *L, "--cost", "eq47-raw", "--q", "1e308", "--updates", "1",
                                   "--rollouts", "3", "--reuse", "1"], "DivergenceError", "no finite cost"),
    ("rollout-goal-huge", "bad-input", ["rollout", "a", *L, "--goal", "1e308,1e308"], "DivergenceError",
     "left the floating-point range"),
    ("imitate-fields-twice", "bad-input", ["imitate", "{demo_npz}", "--fields", "y0,y0"], "ValidationError",
     "--fields: each name once"),
    ("imitate-fields-empty", "bad-input", ["imitate", "{demo_csv}", "--fields", "x,,y"], "ValidationError",
     "--fields: expected comma-separated names"),
    ("imitate-dev-zero", "bad-input", ["imitate", "/dev/zero"], "DataError", "is a device"),
    ("imitate-dev-urandom", "bad-input", ["imitate", "/dev/urandom"], "DataError", "is a device"),
    ("imitate-fifo", "bad-input", ["imitate", "{fifo}"], "DataError", "is a FIFO"),
    ("demos-list-fifo", "bad-input", ["demos", "list", "{fifo}"], "DataError", "is a FIFO"),
    ("demos-segment-fifo", "bad-input", ["demos", "segment", "{fifo}", "--field", "z"], "DataError", "is a FIFO"),
    ("rollout-fifo", "bad-input", ["rollout", "{fifo}"], "DataError", "is a FIFO"),
    ("mpc-track-fifo", "bad-input", ["mpc", "track", "{fifo}"], "DataError", "is a FIFO"),
    ("import-fifo", "bad-input", ["library", "import", "{fifo}", *L], "DataError", "is a FIFO"),
    ("import-dev-zero", "bad-input", ["library", "import", "/dev/zero", *L], "DataError", "is a device"),
    ("import-nested-json", "bad-input", ["library", "import", "{nested_export_npz}", "--name", "deep", *L],
     "DataError", "nested"),
    ("library-dev-null", "bad-input", ["library", "list", "--library", "/dev/null"], "SchemaError", "is a device"),
    ("library-fifo", "bad-input", ["library", "list", "--library", "{fifo}"], "SchemaError", "is a FIFO"),
    ("library-fifo-write", "bad-input", ["imitate", "{demo_npz}", "--name", "z", "--library", "{fifo}"],
     "SchemaError", "is a FIFO"),
    ("library-dir", "bad-input", ["library", "list", "--library", "{tmp}"], "SchemaError", "is a directory"),
    ("library-missing-read", "bad-input", ["library", "list", "--library", "{tmp}/none.sqlite"], "LibraryError",
     "no maneuver library at"),
    ("library-not-sqlite", "bad-input", ["library", "list", "--library", "{notes_npz}"], "SchemaError",
     "not an SQLite database"),
    ("ulog-header-only", "bad-input", ["demos", "list", "{header_ulg}"], "DataError", "holds no logged data"),
    ("ulog-header-only-imitate", "bad-input", ["imitate", "{header_ulg}", "--topic", "x"], "DataError",
     "holds no logged data"),
    ("certify-unknown", "bad-input", ["certify", "nothing-like-this"], "UnknownNameError",
     "target: expected a primitive file"),
    ("certify-path-missing", "bad-input", ["certify", "./nope.npz"], "UnknownNameError", "got './nope.npz'"),
    ("certify-store-system", "bad-input", ["certify", "dmp", "--store"], "ValidationError", "--store"),
    ("rollout-name-missing", "bad-input", ["rollout", "zz", *L], "NotFoundError", "no primitive named 'zz'"),
    ("rollout-path-missing", "bad-input", ["rollout", "./zz.npz", *L], "FileNotFoundError", "no such primitive"),
]


def _argv(argv: list[str], files: dict[str, str]) -> list[str]:
    return [a.format(**files) for a in argv]


def _snapshot(root: Path) -> dict[str, bytes]:
    return {str(p): p.read_bytes() for p in root.rglob("*") if p.is_file() and not p.is_symlink()
            and not p.name.endswith(("-wal", "-shm"))}


@pytest.mark.parametrize(("argv", "kind", "fragment"), [c[2:] for c in REFUSED], ids=[c[0] for c in REFUSED])
def test_refused_in_one_line_and_nothing_changes(files: dict[str, str], argv: list[str], kind: str,
                                                 fragment: str) -> None:
    before = _snapshot(Path(files["tmp"]))
    result = runner.invoke(app, _argv(argv, files))
    assert result.exit_code == 2, (result.exit_code, result.stderr, result.exception)
    assert result.stdout == ""
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith(f"aeroprim: error: {kind}: "), lines[0]
    assert fragment in lines[0], lines[0]
    assert _snapshot(Path(files["tmp"])) == before


@pytest.mark.parametrize(("env", "argv", "fragment"), [
    ({"AEROPRIM_LIBRARY": "/dev/stdin"}, ["library", "list"], "/dev/stdin: is a"),
    ({"AEROPRIM_LIBRARY": "/dev/null"}, ["imitate", "{demo_npz}", "--name", "q"], "/dev/null: is a device"),
    ({"AEROPRIM_BUSY_TIMEOUT": "soon"}, ["imitate", "{demo_npz}", "--name", "q", *L], "AEROPRIM_BUSY_TIMEOUT"),
    ({"AEROPRIM_MEMORY_BUDGET": "lots"}, ["imitate", "{demo_npz}"], "AEROPRIM_MEMORY_BUDGET"),
    ({"AEROPRIM_MEMORY_BUDGET": "1KiB"}, ["imitate", "{demo_csv}"], "at most 25 B of CSV text fit"),
    ({"AEROPRIM_MAX_FILE_BYTES": "100"}, ["imitate", "{demo_csv}"], "larger than the 100 B that aeroprim reads"),
    ({"AEROPRIM_TIME_BUDGET": "1e-9"}, ["mpc", "stabilize"], "only a larger --dt would fit in the 1e-09 s time"),
    ({"AEROPRIM_MEMORY_BUDGET": "1MiB"}, ["imitate", "{demo_npz}", "--n-basis", "1000"],
     "--n-basis 1000 with 101 samples of 2 dimension(s) needs 9.18 MiB; at most 272 basis functions fit in the"),
    ({"AEROPRIM_MEMORY_BUDGET": "1MiB"}, ["learn", "a", *L, "--rollouts", "1000"],
     "with 1005 rollouts (--rollouts + --reuse) in 2 dimension(s) needs"),
], ids=["env-library-stdin", "env-library-dev-null", "env-busy-timeout", "env-memory-budget", "env-memory-csv",
        "env-max-file", "env-time-budget", "env-memory-fit", "env-memory-learn"])
def test_environment_limits_refused_in_one_line(files: dict[str, str], monkeypatch: pytest.MonkeyPatch,
                                                env: dict[str, str], argv: list[str], fragment: str) -> None:
    for key, value in env.items():
        monkeypatch.setenv(key, value)
    result = runner.invoke(app, _argv(argv, files))
    assert result.exit_code == 2, result.output
    assert len(result.stderr.strip().splitlines()) == 1 and fragment in result.stderr, result.stderr


ENV_CASES = 9


def test_the_tables_grow_past_250_cases() -> None:
    sys.path.insert(0, str(Path(__file__).parent))
    import test_bad_inputs as old

    ids = [c[0] for c in REFUSED] + [c[0] for c in ACCEPTED]
    assert len(ids) == len(set(ids))
    total = len(old.API_CASES) + len(old.CLI_CASES) + len(ids) + ENV_CASES
    assert total > 250, total


# ---------------------------------------------------------------------------------------------- valid but odd
#: (id, argv, what the JSON answer must hold)
ACCEPTED: list[tuple[str, list[str], dict[str, Any]]] = [
    ("name-like-a-file", ["rollout", "hover.npz", *L, "--json"], {"n_steps": 101}),
    ("path-with-separator", ["rollout", "{p_npz}", "--json"], {"n_steps": 101}),
    ("goal-with-spaces", ["rollout", "a", *L, "--goal", " 1.0, 2e0 ", "--json"], {"goal": [1.0, 2.0]}),
    ("goal-signs-and-points", ["rollout", "a", *L, "--goal", "+.5,-1.", "--json"], {"goal": [0.5, -1.0]}),
    ("export-replaces-own-file", ["library", "export", "a", "{tmp}/again.npz", *L, "--json"], {"name": "a"}),
    ("export-forced-over-foreign", ["library", "export", "a", "{tmp}/forced.npz", *L, "--force", "--json"],
     {"name": "a"}),
    ("certify-env-library", ["certify", "a", "--json"], {"target": "library:a"}),
]


@pytest.mark.parametrize(("argv", "expected"), [c[1:] for c in ACCEPTED], ids=[c[0] for c in ACCEPTED])
def test_valid_but_odd_requests_work(files: dict[str, str], monkeypatch: pytest.MonkeyPatch, argv: list[str],
                                     expected: dict[str, Any]) -> None:
    monkeypatch.setenv("AEROPRIM_LIBRARY", files["lib"])
    if "forced.npz" in " ".join(argv):
        Path(files["tmp"], "forced.npz").write_text("not ours")
    if "again.npz" in " ".join(argv):
        runner.invoke(app, _argv(["library", "export", "a", "{tmp}/again.npz", *L], files))
    result = runner.invoke(app, _argv(argv, files))
    assert result.exit_code == 0, result.output
    payload = json.loads(result.stdout)
    for key, value in expected.items():
        assert payload[key] == value, (key, payload[key])


def test_bare_aeroprim_prints_help_and_exits_0() -> None:
    result = runner.invoke(app, [])
    assert result.exit_code == 0
    assert "Usage" in result.stdout and "imitate" in result.stdout


def test_a_read_only_library_opens_read_only(files: dict[str, str], tmp_path: Path) -> None:
    ro = tmp_path / "ro"
    ro.mkdir()
    lib = ro / "lib.sqlite"
    lib.write_bytes(Path(files["lib"]).read_bytes())
    lib.chmod(0o444)
    ro.chmod(0o555)
    try:
        before = lib.read_bytes()
        result = runner.invoke(app, ["library", "list", "--library", str(lib), "--json"])
        assert result.exit_code == 0, result.output
        assert sorted(p["name"] for p in json.loads(result.stdout)["primitives"]) == ["a", "b", "hover.npz"]
        result = runner.invoke(app, ["rollout", "a", "--library", str(lib), "--json"])
        assert result.exit_code == 0, result.output
        assert lib.read_bytes() == before
        assert sorted(p.name for p in ro.iterdir()) == ["lib.sqlite"]  # no -wal, -shm or journal left
    finally:
        ro.chmod(0o755)


def test_a_busy_library_fails_fast_and_readers_do_not_wait(files: dict[str, str], tmp_path: Path,
                                                           monkeypatch: pytest.MonkeyPatch) -> None:
    lib = tmp_path / "busy.sqlite"
    lib.write_bytes(Path(files["lib"]).read_bytes())
    holder = sqlite3.connect(lib, isolation_level=None)
    holder.execute("PRAGMA journal_mode = WAL")
    holder.execute("BEGIN IMMEDIATE")  # another process's write lock, for as long as it likes
    holder.execute("DELETE FROM info WHERE key = 'nothing'")
    try:
        monkeypatch.setenv("AEROPRIM_BUSY_TIMEOUT", "0.3")
        result = runner.invoke(app, ["imitate", files["demo_npz"], "--n-basis", "10", "--name", "z",
                                     "--library", str(lib)])
        assert result.exit_code == 2
        assert result.stderr.startswith("aeroprim: error: LibraryBusyError: library is busy: another aeroprim "
                                        "process is writing"), result.stderr
        assert "retry" in result.stderr and "-wal" in result.stderr
        result = runner.invoke(app, ["library", "list", "--library", str(lib), "--json"])  # WAL: no waiting
        assert result.exit_code == 0, result.output
    finally:
        holder.execute("ROLLBACK")
        holder.close()
    with open_library(lib, readonly=True) as check:
        assert "z" not in check.names()


def test_busy_timeout_is_a_cli_option_scoped_to_its_command(files: dict[str, str], tmp_path: Path,
                                                             monkeypatch: pytest.MonkeyPatch) -> None:
    lib = tmp_path / "busy.sqlite"
    lib.write_bytes(Path(files["lib"]).read_bytes())
    monkeypatch.delenv("AEROPRIM_BUSY_TIMEOUT", raising=False)
    holder = sqlite3.connect(lib, isolation_level=None)
    holder.execute("PRAGMA journal_mode = WAL")
    holder.execute("BEGIN IMMEDIATE")
    holder.execute("DELETE FROM info WHERE key = 'nothing'")
    try:
        result = runner.invoke(app, ["--busy-timeout", "0.2", "imitate", files["demo_npz"], "--n-basis", "10",
                                     "--name", "z", "--library", str(lib)])
        assert result.exit_code == 2 and "LibraryBusyError" in result.stderr, result.output
        waited = float(result.stderr.split("gave up after ")[1].split(" s")[0])
        assert 0.2 <= waited < 30.0  # the option's 0.2 s, not the default 30 s
        assert "--busy-timeout SECONDS" in result.stderr
        assert "AEROPRIM_BUSY_TIMEOUT" not in os.environ  # the option held for that command only
        for bad in ("-1", "nan", "1e9", "soon"):
            refused = runner.invoke(app, ["--busy-timeout", bad, "library", "list", "--library", str(lib)])
            assert refused.exit_code == 2 and "--busy-timeout: expected seconds in [0, 86400]" in refused.stderr
    finally:
        holder.execute("ROLLBACK")
        holder.close()


def _run_cli(args: list[str], **kw: Any) -> subprocess.CompletedProcess[bytes]:
    env = {**os.environ, "PYTHONPATH": str(REPO / "src"), **kw.pop("env", {})}
    code = "import sys; from aeroprim.cli import main; sys.argv = ['aeroprim', *sys.argv[1:]]; main()"
    return subprocess.run([sys.executable, "-c", code, *args], capture_output=True, env=env, timeout=300, **kw)


@pytest.mark.slow
def test_a_closed_pipe_ends_quietly_with_exit_0(files: dict[str, str]) -> None:
    env = {**os.environ, "PYTHONPATH": str(REPO / "src"), "AEROPRIM_LIBRARY": files["lib"]}
    code = "import sys; from aeroprim.cli import main; sys.argv = ['aeroprim', *sys.argv[1:]]; main()"
    for args in (["library", "list"], ["library", "list", "--json"], []):
        producer = subprocess.Popen([sys.executable, "-c", code, *args], stdout=subprocess.PIPE,
                                    stderr=subprocess.PIPE, env=env)
        assert producer.stdout is not None
        producer.stdout.read(1)
        producer.stdout.close()  # like `| head -c1`
        _, err = producer.communicate(timeout=300)
        assert producer.returncode == 0, (args, err)
        assert b"Traceback" not in err and b"BrokenPipe" not in err, err


def test_an_ascii_terminal_gets_ascii(files: dict[str, str]) -> None:
    res = _run_cli(["library", "list", "--library", files["lib"]], env={"PYTHONIOENCODING": "ascii"})
    assert res.returncode == 0, res.stderr
    assert b"hover.npz" in res.stdout
    res.stdout.decode("ascii")  # every byte is ASCII


def _wait_until_mapped(pid: int, library: str, timeout: float = 120.0) -> None:
    """Wait until a shared library whose path contains ``library`` is mapped into process ``pid`` (Linux)."""
    maps = Path(f"/proc/{pid}/maps")
    if not maps.exists():  # pragma: no cover - not Linux: fall back on the fixed delay alone
        return
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        try:
            if library in maps.read_text():
                return
        except OSError:  # the process ended
            return
        time.sleep(0.01)
    raise AssertionError(f"{library} was not loaded within {timeout:g} s")


@pytest.mark.parametrize("delay", [0.0, 1.0, 6.0])
def test_ctrl_c_ends_with_130_and_one_line(tmp_path: Path, delay: float) -> None:
    env = {**os.environ, "PYTHONPATH": str(REPO / "src")}
    code = "import sys; from aeroprim.cli import main; sys.argv = ['aeroprim', *sys.argv[1:]]; main()"
    proc = subprocess.Popen([sys.executable, "-c", code, "mpc", "stabilize", "--preset", "paper",
                             "--max-time", "600", "--goal", "1.9,1.9,3", "--goal-tolerance", "1e-9"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            env=env, start_new_session=True)
    # The paper's preset never meets a 1e-9 tolerance, so the run lasts its 600 s (3,000 solves) unless
    # interrupted; the default preset reaches this goal exactly in under a second on a quiet machine.
    # The clock starts once numpy is mapped into the process: aeroprim.cli.main has installed its handler and is
    # importing the commands. Before that, the interpreter itself is starting (Python's own start-up, the same for
    # every console script; on a loaded machine it can take over a second).
    _wait_until_mapped(proc.pid, "_multiarray_umath")
    time.sleep(delay)  # anywhere: importing, building the NLP or (mostly, after 6 s) inside IPOPT
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=300)
    assert proc.returncode == 130, err
    assert out == b""
    # exactly one line: CasADi's own WARNING("KeyboardInterruptException") is not shown (cli/_stderr.py)
    assert err.decode().strip().splitlines() == ["aeroprim: interrupted"], err


def test_an_interrupt_swallowed_by_a_solver_still_ends_the_command(files: dict[str, str],
                                                                   monkeypatch: pytest.MonkeyPatch) -> None:
    import aeroprim.primitives as primitives

    real = primitives.fit_dmp

    def swallowing(*args: Any, **kwargs: Any) -> Any:
        interrupt._state["hit"] = True  # Ctrl-C arrived, and native code carried on
        return real(*args, **kwargs)

    monkeypatch.setattr(primitives, "fit_dmp", swallowing)
    try:
        result = runner.invoke(app, ["imitate", files["demo_npz"], "--n-basis", "10", "--json"])
    finally:
        interrupt.reset()
    assert result.exit_code == 130
    assert result.stdout == ""
    assert result.stderr.strip() == "aeroprim: interrupted"


def test_an_interrupted_reproduce_leaves_the_previous_out_as_it_was(tmp_path: Path,
                                                                    monkeypatch: pytest.MonkeyPatch) -> None:
    out = tmp_path / "out"
    out.mkdir()
    (out / "results.json").write_text('{"previous": true}')
    (out / "mine.txt").write_text("my notes")
    before = _snapshot(tmp_path)

    def interrupted(**kwargs: Any) -> Any:
        with open_library(kwargs["library_path"]) as lib:  # half-way: a library with a revision in it
            lib.add("half", fit_dmp(T, Y, params=DMPParams(n_basis=10)).dmp, system="uav2d")
        raise KeyboardInterrupt

    monkeypatch.setattr(experiments, "reproduce", interrupted)
    result = runner.invoke(app, ["reproduce", "--reduced", "--out", str(out)])
    assert result.exit_code == 130
    assert _snapshot(tmp_path) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]  # the temporary folder is gone
