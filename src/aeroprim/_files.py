"""Input files are regular files of bounded size, checked before a byte is read.

A FIFO, a character device (``/dev/zero``, ``/dev/urandom``, a terminal) or a socket given as an input is
refused at once instead of blocking or filling memory; a regular file larger than the limit
(``$AEROPRIM_MAX_FILE_BYTES``, bytes or with a unit such as ``4GiB``; default 2 GiB) is refused with its size.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

from aeroprim._budget import format_bytes
from aeroprim._errors import DataError, ValidationError

__all__ = ["MAX_FILE_ENV_VAR", "check_input_file", "check_npz_file", "max_file_bytes"]

MAX_FILE_ENV_VAR = "AEROPRIM_MAX_FILE_BYTES"
_DEFAULT_MAX = 2 * 2**30


def max_file_bytes() -> int:
    """The largest input file aeroprim reads, in bytes."""
    from aeroprim._budget import _SIZE, _UNITS

    text = os.environ.get(MAX_FILE_ENV_VAR, "").strip()
    if not text:
        return _DEFAULT_MAX
    m = _SIZE.match(text)
    unit = m.group(2).lower() if m else ""
    if m is None or unit not in _UNITS:
        raise ValidationError(f"{MAX_FILE_ENV_VAR}: expected a size such as 4GiB or 100000000, got {text!r}")
    return int(float(m.group(1)) * _UNITS[unit])


def check_input_file(path: str | os.PathLike[str], what: str = "input") -> Path:
    """``path`` as a Path if it is a regular file within the size limit.

    Raises
    ------
    FileNotFoundError, IsADirectoryError
        As ``open`` would, with the path in the message.
    DataError
        A FIFO, device or socket; a file over :func:`max_file_bytes`.
    """
    p = Path(path)
    try:
        st = p.stat()
    except FileNotFoundError:
        raise FileNotFoundError(f"{p}: no such file ({what})") from None
    if stat.S_ISDIR(st.st_mode):
        raise IsADirectoryError(f"{p}: Is a directory, expected a file ({what})")
    if not stat.S_ISREG(st.st_mode):
        kind = ("a FIFO (named pipe)" if stat.S_ISFIFO(st.st_mode) else "a device" if (
            stat.S_ISCHR(st.st_mode) or stat.S_ISBLK(st.st_mode)) else "a socket" if stat.S_ISSOCK(st.st_mode)
            else "not a regular file")
        raise DataError(f"{p}: is {kind}; expected a regular file ({what}); save the data to a file first")
    limit = max_file_bytes()
    if st.st_size > limit:
        raise DataError(f"{p}: is {format_bytes(st.st_size)}, larger than the {format_bytes(limit)} that aeroprim "
                        f"reads (${MAX_FILE_ENV_VAR} changes the limit)")
    return p


def check_npz_file(path: str | os.PathLike[str], what: str = "input") -> Path:
    """:func:`check_input_file`, then the sum of the archive's unpacked member sizes against the memory budget
    (a small compressed archive can unpack to gigabytes). Not a zip archive: left to the reader to refuse."""
    import zipfile

    from aeroprim._budget import check_memory

    p = check_input_file(path, what)
    try:
        with zipfile.ZipFile(p) as archive:
            unpacked = sum(info.file_size for info in archive.infolist())
    except (zipfile.BadZipFile, OSError, ValueError):
        return p
    check_memory(float(unpacked), f"{p}: an NPZ archive that unpacks to {format_bytes(unpacked)}")
    return p
