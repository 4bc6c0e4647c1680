"""A demonstration piped in: ``aeroprim imitate -`` (or ``/dev/stdin``) reads standard input, within the size limit.

Readers want a regular file (they check its kind and size before reading, so that a FIFO or a device never
blocks them or fills memory). Standard input that is a pipe is therefore copied into a temporary regular file
first, reading at most ``$AEROPRIM_MAX_FILE_BYTES`` (default 2 GiB) bytes: one byte more and the command is
refused. Standard input redirected from a file (``< demo.csv``) is that file and is read directly; a terminal
is refused (nothing was piped in). Named FIFOs given by path stay refused, as everywhere else.
"""

from __future__ import annotations

import contextlib
import os
import stat
import sys
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import BinaryIO

from aeroprim._errors import DataError

__all__ = ["STDIN_NAMES", "demonstration_file", "is_stdin"]

#: Arguments that mean standard input.
STDIN_NAMES = ("-", "/dev/stdin")

_CHUNK = 1 << 20


def is_stdin(path: str | os.PathLike[str]) -> bool:
    """Whether a demonstration argument names standard input."""
    return str(path) in STDIN_NAMES


def _suffix(head: bytes) -> str:
    """The suffix the loaders recognize for these first bytes: ULog, NPZ (zip) or CSV."""
    from aeroprim.io import is_ulog

    if is_ulog(head):
        return ".ulg"
    return ".npz" if head.startswith(b"PK\x03\x04") else ".csv"


def _stdin_kind(stream: BinaryIO) -> str:
    """``"file"`` (a redirect from a regular file), ``"tty"`` or ``"pipe"`` (anything else that can be read)."""
    try:
        mode = os.fstat(stream.fileno()).st_mode
    except (OSError, ValueError, AttributeError):  # no descriptor (a test runner's buffer): read it as a pipe
        return "pipe"
    if stat.S_ISREG(mode):
        return "file"
    return "tty" if stream.isatty() else "pipe"


@contextlib.contextmanager
def demonstration_file(path: Path, stream: BinaryIO | None = None) -> Iterator[Path]:
    """The regular file to load for the demonstration argument ``path`` (see the module notes).

    Parameters
    ----------
    path : Path
        The argument; anything but ``-`` or ``/dev/stdin`` is yielded unchanged.
    stream : binary stream, optional
        Standard input (default ``sys.stdin.buffer``).

    Raises
    ------
    DataError
        Standard input is a terminal, is empty, or holds more than the size limit.
    """
    if not is_stdin(path):
        yield path
        return
    from aeroprim._budget import format_bytes
    from aeroprim._files import MAX_FILE_ENV_VAR, max_file_bytes

    source = stream if stream is not None else sys.stdin.buffer
    kind = _stdin_kind(source)
    if kind == "file":
        yield Path(f"/dev/fd/{source.fileno()}") if str(path) == "-" else path
        return
    if kind == "tty":
        raise DataError(f"{path}: standard input is a terminal; pipe a demonstration in "
                        "(e.g. `cat demo.csv | aeroprim imitate -`) or give a file")
    limit = max_file_bytes()
    with tempfile.TemporaryDirectory(prefix="aeroprim-stdin-") as tmp:
        head = source.read(min(_CHUNK, limit + 1))
        if not head:
            raise DataError(f"{path}: standard input is empty; expected a demonstration (CSV, NPZ or ULog)")
        target = Path(tmp) / f"stdin{_suffix(head)}"
        size = len(head)
        with target.open("wb") as fh:
            fh.write(head)
            while size <= limit:
                chunk = source.read(min(_CHUNK, limit + 1 - size))
                if not chunk:
                    break
                fh.write(chunk)
                size += len(chunk)
        if size > limit:
            raise DataError(f"{path}: standard input holds more than the {format_bytes(limit)} that aeroprim reads "
                            f"(${MAX_FILE_ENV_VAR} changes the limit)")
        yield target
