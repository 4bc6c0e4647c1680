"""Atomic file writes: a crash leaves the old file or the new one, never half of one."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["file_mode", "write_npz_atomic"]


def file_mode(target: Path) -> int:
    """Permissions for a file replacing ``target``: its own if it exists, else ``0o666`` less the umask
    (what ``open`` would give; ``mkstemp``'s temporary files start as ``0o600``)."""
    try:
        return target.stat().st_mode & 0o7777
    except OSError:
        mask = os.umask(0)
        os.umask(mask)
        return 0o666 & ~mask


def write_npz_atomic(path: str | os.PathLike[str], arrays: Mapping[str, Any]) -> Path:
    """Write ``arrays`` as an ``.npz`` file at ``path`` via a synced temporary file and an atomic rename.

    Raises
    ------
    FileNotFoundError
        When the target's directory does not exist (named in the message).
    """
    target = Path(path)
    if not target.parent.is_dir():
        raise FileNotFoundError(f"{target.parent}: no such directory (cannot write {target.name})")
    fd, tmp = tempfile.mkstemp(dir=target.parent, suffix=".npz.tmp")
    try:
        os.chmod(tmp, file_mode(target))
        with os.fdopen(fd, "wb") as fh:
            np.savez(fh, **dict(arrays))
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return target
