"""Output targets of CLI commands, checked before any work so that no command destroys data it was not asked to.

Rules for every output file (``--out`` and friends), applied by :func:`check_output` before a command
computes anything:

* never the maneuver library in use (nor its ``-wal``/``-shm`` files), not even with ``--force``;
* never a directory, device, FIFO or socket;
* a symbolic link is followed: the file it points to is the target, and the link stays a link;
* an existing SQLite database (another library) or any other file that aeroprim did not write (judged by
  its content: a NumPy ``.npz`` archive for ``.npz`` targets, a CSV whose header starts with ``t,`` for
  ``.csv`` targets, a PNG drawn by matplotlib for ``.png`` targets) is replaced only with ``--force``;
* the target's directory must exist and be writable.

Writes stay atomic: :func:`staged_output` gives a temporary file in the target's directory that is renamed
onto the target only when the command has completed (and removed otherwise).
"""

from __future__ import annotations

import contextlib
import os
import stat
import tempfile
import zipfile
from collections.abc import Iterator
from pathlib import Path

from aeroprim._errors import ValidationError
from aeroprim._interrupt import raise_if_interrupted

__all__ = ["check_output", "check_output_dir", "commit_staged", "staged_output", "write_text_atomic"]

_SQLITE_HEADER = b"SQLite format 3\x00"


def _file_mode(target: Path) -> int:
    from aeroprim._atomic import file_mode  # numpy is imported there; the CLI starts without it

    return file_mode(target)


def _kind(mode: int) -> str:
    if stat.S_ISDIR(mode):
        return "a directory"
    if stat.S_ISFIFO(mode):
        return "a FIFO (named pipe)"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "not a regular file"


def _same_file(a: Path, b: Path) -> bool:
    try:
        return os.path.samefile(a, b)
    except OSError:
        return os.path.realpath(a) == os.path.realpath(b)


def _ours(path: Path, suffix: str) -> bool:
    """Whether the existing regular file ``path`` looks like an aeroprim output of the kind ``suffix``."""
    try:
        with path.open("rb") as fh:
            head = fh.read(256)
    except OSError:
        return False
    if head.startswith(_SQLITE_HEADER):
        return False
    if suffix == ".npz":
        try:
            with zipfile.ZipFile(path) as archive:
                names = archive.namelist()
        except (zipfile.BadZipFile, OSError, ValueError):
            return False
        return bool(names) and all(n.endswith(".npy") for n in names)
    if suffix == ".csv":
        return head.startswith(b"t,")
    if suffix == ".png":  # aeroprim's figures are matplotlib's: its Software text chunk follows the header
        return head.startswith(b"\x89PNG\r\n\x1a\n") and b"Software\x00Matplotlib" in head
    return False


def check_output(
    path: Path,
    option: str,
    *,
    force: bool = False,
    library: Path | None = None,
    suffixes: tuple[str, ...] = (".npz",),
) -> Path:
    """Check that ``path`` may be written by this command; return the file to write (symlinks resolved).

    Parameters
    ----------
    path : Path
        The requested output file.
    option : str
        The option it came from (``"--out"``), named in every message.
    force : bool
        Allow replacing an existing file that aeroprim did not write (another library, any other file).
    library : Path, optional
        The library the command uses (never a target, not even with ``force``).
    suffixes : tuple of str
        Allowed file suffixes.

    Raises
    ------
    ValidationError
        Naming ``option``, the path and why it cannot be written.
    """
    path = Path(path).expanduser()
    if path.suffix not in suffixes:
        raise ValidationError(f"{option}: expected a {' or '.join(suffixes)} path, got {path.name!r}")
    target = Path(os.path.realpath(path)) if path.is_symlink() else path
    if library is not None:
        for sibling in ("", "-wal", "-shm", "-journal"):
            other = Path(str(library) + sibling)
            if os.path.realpath(target) == os.path.realpath(other) or (
                    other.exists() and target.exists() and _same_file(target, other)):
                raise ValidationError(f"{option}: {path} is the maneuver library this command uses; "
                                      "choose another file")
    try:
        st = target.stat()
    except FileNotFoundError:
        st = None
    except OSError as exc:
        raise ValidationError(f"{option}: cannot inspect {path} ({exc.strerror or exc})") from None
    if st is not None:
        if not stat.S_ISREG(st.st_mode):
            raise ValidationError(f"{option}: {path} is {_kind(st.st_mode)}; expected a file to write")
        if not force and not _ours(target, path.suffix):
            what = ("an SQLite database (a maneuver library?)" if _is_sqlite(target)
                    else f"a file that aeroprim did not write as {path.suffix}")
            raise ValidationError(f"{option}: {path} exists and is {what}; refusing to replace it "
                                  "(pass --force to replace it)")
    parent = target.parent if str(target.parent) else Path(".")
    if not parent.is_dir():
        raise ValidationError(f"{option}: the directory {parent} does not exist (cannot write {path.name})")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise ValidationError(f"{option}: the directory {parent} is not writable (cannot write {path.name})")
    return target


def _is_sqlite(path: Path) -> bool:
    try:
        with path.open("rb") as fh:
            return fh.read(len(_SQLITE_HEADER)) == _SQLITE_HEADER
    except OSError:
        return False


def check_output_dir(path: Path, option: str) -> Path:
    """Check that ``path`` can be (or is) a folder of outputs: an existing directory or a new name in a
    writable directory; never a file, device or FIFO."""
    path = Path(path).expanduser()
    if path.exists():
        if not path.is_dir():
            mode = path.stat().st_mode
            what = "a file" if stat.S_ISREG(mode) else _kind(mode)
            raise ValidationError(f"{option}: {path} is {what}; expected a folder for the outputs")
        parent = path.resolve().parent
    else:
        parent = path.absolute().parent
        if not parent.is_dir():
            raise ValidationError(f"{option}: the directory {parent} does not exist (cannot create {path.name})")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise ValidationError(f"{option}: the directory {parent} is not writable")
    return path


@contextlib.contextmanager
def staged_output(target: Path | None) -> Iterator[Path | None]:
    """A temporary path beside ``target``; renamed onto ``target`` when the block completes, removed if not.

    ``None`` in, ``None`` out (a command without that output). The temporary file keeps ``target``'s
    suffix so writers that look at it behave the same.
    """
    if target is None:
        yield None
        return
    fd, name = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=target.suffix)
    os.close(fd)
    tmp = Path(name)
    os.chmod(tmp, _file_mode(target))
    try:
        yield tmp
        if tmp.exists():  # not committed inside the block (commit_staged)
            commit_staged(tmp, target)
    finally:
        tmp.unlink(missing_ok=True)


def commit_staged(tmp: Path | None, target: Path | None) -> None:
    """Rename the staged file ``tmp`` onto ``target`` now (inside a :func:`staged_output` block), so that a
    command can undo its other outputs when this last step fails; ``None`` does nothing."""
    if tmp is None or target is None:
        return
    raise_if_interrupted()  # Ctrl-C swallowed by native code: the output is not complete
    os.replace(tmp, target)


def write_text_atomic(path: Path, text: str) -> Path:
    """Write ``text`` to ``path`` through a synced temporary file in its directory and an atomic rename."""
    fd, name = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        os.chmod(name, _file_mode(path))
        with os.fdopen(fd, "w", encoding="utf-8", newline="") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(name, path)
    finally:
        Path(name).unlink(missing_ok=True)
    return path
