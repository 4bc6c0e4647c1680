"""Ctrl-C that always ends a command: a SIGINT handler that remembers it was pressed.

Native solvers (IPOPT inside CasADi) catch the ``KeyboardInterrupt`` raised by Python's handler and turn it
into a solver status (``User_Requested_Stop``, ``NonIpopt_Exception_Thrown``) or carry on. The CLI installs
:func:`install`; code right after a native call runs :func:`raise_if_interrupted`, and the CLI treats any
error raised after an interrupt as the interrupt (exit 130, one line).
"""

from __future__ import annotations

import contextlib
import signal
from types import FrameType

__all__ = ["install", "interrupted", "raise_if_interrupted", "reset"]

_state = {"hit": False}


def _handler(signum: int, frame: FrameType | None) -> None:
    _state["hit"] = True
    raise KeyboardInterrupt


def install() -> None:
    """Handle SIGINT with :func:`_handler` (main thread only; a no-op elsewhere)."""
    with contextlib.suppress(ValueError):  # not the main thread
        signal.signal(signal.SIGINT, _handler)


def interrupted() -> bool:
    """Whether Ctrl-C was pressed since the last :func:`reset`."""
    return _state["hit"]


def reset() -> None:
    """Forget an earlier interrupt (tests, long-lived processes)."""
    _state["hit"] = False


def raise_if_interrupted() -> None:
    """``KeyboardInterrupt`` if Ctrl-C was pressed (e.g. while a native solver swallowed it)."""
    if _state["hit"]:
        raise KeyboardInterrupt
