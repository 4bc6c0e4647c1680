"""No command destroys data it was not asked to replace: every output target is checked before any work.

A property over (command, kind of target, ``--force``): the target is the library in use, another library, a
symbolic link to either, a directory, a device, a FIFO, a file aeroprim did not write, or a new file in a
read-only directory. Whatever the combination, no pre-existing file changes (same kind, same bytes, links
still links to the same place) unless ``--force`` was given and the target is an ordinary file aeroprim may
replace; the library in use, directories, devices and FIFOs are never replaced.
"""

from __future__ import annotations

import json
import os
import stat
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from aeroprim.cli import app
from aeroprim.library import open_library
from aeroprim.primitives import DMPParams, fit_dmp

runner = CliRunner()
T = np.linspace(0.0, 1.0, 101)
Y = np.stack([T**2, np.sin(T)], axis=1)
KINDS = ("library-in-use", "other-library", "link-to-library", "link-to-other-library", "directory", "device",
         "fifo", "foreign-file", "read-only-directory")
#: Kinds that ``--force`` may replace (their bytes, never their kind).
FORCEABLE = {"other-library", "link-to-other-library", "foreign-file", "read-only-directory"}


def _snapshot(root: Path) -> dict[str, tuple[str, bytes | str | None]]:
    out: dict[str, tuple[str, bytes | str | None]] = {}
    for dirpath, dirnames, filenames in os.walk(root):
        for name in [*dirnames, *filenames]:
            p = Path(dirpath) / name
            mode = p.lstat().st_mode
            if stat.S_ISLNK(mode):
                out[str(p)] = ("link", os.readlink(p))
            elif stat.S_ISREG(mode):
                out[str(p)] = ("file", p.read_bytes())
            else:
                out[str(p)] = (oct(stat.S_IFMT(mode)), None)
    return out


def _make_library(path: Path) -> None:
    with open_library(path) as lib:
        lib.add("a", fit_dmp(T, Y, params=DMPParams(n_basis=10)).dmp, system="uav2d")


def _target(tmp: Path, kind: str, suffix: str) -> Path:
    """Create the target of ``kind`` in ``tmp`` and return the path to pass as the output."""
    if kind == "library-in-use":
        return tmp / "lib.sqlite"
    if kind == "other-library":
        _make_library(tmp / f"other{suffix}")
        return tmp / f"other{suffix}"
    if kind == "link-to-library":
        (tmp / f"link{suffix}").symlink_to(tmp / "lib.sqlite")
        return tmp / f"link{suffix}"
    if kind == "link-to-other-library":
        _make_library(tmp / "other.sqlite")
        (tmp / f"link{suffix}").symlink_to(tmp / "other.sqlite")
        return tmp / f"link{suffix}"
    if kind == "directory":
        (tmp / f"dir{suffix}").mkdir()
        return tmp / f"dir{suffix}"
    if kind == "device":
        try:
            os.mknod(tmp / f"dev{suffix}", 0o600 | stat.S_IFCHR, os.makedev(1, 3))  # like /dev/null
        except (PermissionError, AttributeError):
            (tmp / f"dev{suffix}").symlink_to("/dev/null")
        return tmp / f"dev{suffix}"
    if kind == "fifo":
        os.mkfifo(tmp / f"fifo{suffix}")
        return tmp / f"fifo{suffix}"
    if kind == "foreign-file":
        (tmp / f"notes{suffix}").write_text("my notes, not an aeroprim file\n")
        return tmp / f"notes{suffix}"
    assert kind == "read-only-directory"
    (tmp / "ro").mkdir()
    (tmp / "ro" / "keep.txt").write_text("keep")
    (tmp / "ro").chmod(0o555)
    return tmp / "ro" / f"new{suffix}"


def _imitate(tmp: Path, out: Path) -> list[str]:
    return ["imitate", str(tmp / "demo.npz"), "--n-basis", "10", "--name", "new", "--library", str(tmp / "lib.sqlite"),
            "--out", str(out)]


def _rollout(tmp: Path, out: Path) -> list[str]:
    return ["rollout", "a", "--library", str(tmp / "lib.sqlite"), "--out", str(out)]


def _export(tmp: Path, out: Path) -> list[str]:
    return ["library", "export", "a", str(out), "--library", str(tmp / "lib.sqlite")]


COMMANDS: dict[str, tuple[Callable[[Path, Path], list[str]], str]] = {
    "imitate": (_imitate, ".npz"), "rollout-npz": (_rollout, ".npz"), "rollout-csv": (_rollout, ".csv"),
    "export": (_export, ".npz"),
}


def _run_case(tmp: Path, command: str, kind: str, force: bool) -> None:
    tmp.mkdir()
    np.savez(tmp / "demo.npz", t=T, y=Y)
    _make_library(tmp / "lib.sqlite")
    build, suffix = COMMANDS[command]
    out = _target(tmp, kind, suffix if kind != "library-in-use" else ".sqlite")
    before = _snapshot(tmp)
    argv = build(tmp, out) + (["--force"] if force else [])
    try:
        result = runner.invoke(app, argv)
    finally:
        if (tmp / "ro").exists():
            (tmp / "ro").chmod(0o755)
    after = _snapshot(tmp)
    changed = {p for p in before if before[p] != after.get(p)}
    if command == "imitate" and result.exit_code == 0:
        changed.discard(str(tmp / "lib.sqlite"))  # it stored the new primitive, as asked
    if force and kind in FORCEABLE:
        allowed = {str(out), str(tmp / "other.sqlite")} | {p for p in before if p.startswith(str(tmp / "other"))}
        assert changed <= allowed, (argv, changed)
        for p in changed:  # replaced in place: same kind (a link stays a link)
            assert before[p][0] == after[p][0], (p, before[p][0], after[p][0])
        assert result.exit_code == 0, result.output
    else:
        assert not changed, (argv, result.output, changed)
        if kind != "read-only-directory":  # root may still write a new file there; nothing existing changed
            assert result.exit_code == 2, (argv, result.output)
            assert "aeroprim: error: ValidationError" in result.stderr, result.stderr
    with open_library(tmp / "lib.sqlite") as lib:  # the library in use is intact
        assert lib.integrity_check() == "ok"
        expected = {"a", "new"} if (command == "imitate" and result.exit_code == 0) else {"a"}
        assert set(lib.names()) == expected


_counter = iter(range(10**9))


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(command=st.sampled_from(sorted(COMMANDS)), kind=st.sampled_from(KINDS), force=st.booleans())
def test_no_pre_existing_file_changes_unless_forced(tmp_path: Path, command: str, kind: str, force: bool) -> None:
    _run_case(tmp_path / f"case{next(_counter)}", command, kind, force)


@pytest.mark.parametrize("kind", KINDS)
def test_every_kind_of_target_is_refused_without_force(tmp_path: Path, kind: str) -> None:
    _run_case(tmp_path / "c", "imitate", kind, False)


def test_a_symlink_to_an_aeroprim_file_is_followed_and_stays_a_link(tmp_path: Path) -> None:
    _make_library(tmp_path / "lib.sqlite")
    real = tmp_path / "real.npz"
    np.savez(real, t=T)
    (tmp_path / "link.npz").symlink_to(real)
    res = runner.invoke(app, ["rollout", "a", "--library", str(tmp_path / "lib.sqlite"), "--out",
                              str(tmp_path / "link.npz"), "--json"])
    assert res.exit_code == 0, res.output
    assert (tmp_path / "link.npz").is_symlink() and os.readlink(tmp_path / "link.npz") == str(real)
    with np.load(real) as data:
        assert {"t", "y", "yd", "ydd"} <= set(data.files)


def test_imitate_stores_nothing_when_the_out_directory_is_missing(tmp_path: Path) -> None:
    np.savez(tmp_path / "demo.npz", t=T, y=Y)
    lib = tmp_path / "lib.sqlite"
    argv = ["imitate", str(tmp_path / "demo.npz"), "--n-basis", "10", "--name", "pp", "--library", str(lib)]
    res = runner.invoke(app, [*argv, "--out", str(tmp_path / "missing" / "dir" / "p.npz")])
    assert res.exit_code == 2 and "does not exist" in res.stderr
    assert not lib.exists() or "pp" not in open_library(lib, readonly=True).names()
    res = runner.invoke(app, [*argv, "--out", str(tmp_path / "p.npz"), "--json"])  # the rerun works
    assert res.exit_code == 0, res.output
    assert json.loads(res.stdout)["name"] == "pp" and (tmp_path / "p.npz").is_file()


def test_imitate_writes_no_file_when_the_name_exists(tmp_path: Path) -> None:
    np.savez(tmp_path / "demo.npz", t=T, y=Y)
    _make_library(tmp_path / "lib.sqlite")
    res = runner.invoke(app, ["imitate", str(tmp_path / "demo.npz"), "--n-basis", "10", "--name", "a",
                              "--library", str(tmp_path / "lib.sqlite"), "--out", str(tmp_path / "p.npz")])
    assert res.exit_code == 2 and "DuplicateNameError" in res.stderr
    assert not (tmp_path / "p.npz").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["demo.npz", "lib.sqlite"]
