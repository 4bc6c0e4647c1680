"""stderr without CasADi's own report of a Ctrl-C: the command's ``aeroprim: interrupted`` is the one line.

CasADi writes its warnings through ``sys.stderr`` (``PySys_WriteStderr``) in fragments:
``"CasADi - "``, the date and time piece by piece, ``' WARNING("'``, the message, ``'") ['``, the source
location and ``"]\\n"``. When IPOPT is interrupted it reports ``WARNING("KeyboardInterruptException")`` before
the CLI prints its own line. :class:`CasadiInterruptFilter` holds a line that starts with ``"CasADi - "``
until its newline and drops it if it is that report; every other write goes straight through.
"""

from __future__ import annotations

import sys
from typing import Any, TextIO

__all__ = ["CasadiInterruptFilter", "install"]

_PREFIX = "CasADi - "
_DROPPED = 'WARNING("KeyboardInterruptException")'


class CasadiInterruptFilter:
    """A text stream over ``stream`` that drops CasADi's ``KeyboardInterruptException`` warning lines.

    Parameters
    ----------
    stream : TextIO
        The real stderr; every attribute other than ``write``/``flush`` is its own.
    """

    def __init__(self, stream: TextIO) -> None:
        self._stream = stream
        self._held = ""

    def write(self, text: str) -> int:
        """Write ``text``, holding back a CasADi line until it is complete; returns ``len(text)``."""
        n = len(text)
        if not self._held and not text.startswith(_PREFIX):
            self._stream.write(text)
            return n
        self._held += text
        while "\n" in self._held:
            line, _, rest = self._held.partition("\n")
            if _DROPPED not in line:
                self._stream.write(line + "\n")
            self._held = rest
            if rest and not rest.startswith(_PREFIX):
                self._stream.write(rest)
                self._held = ""
        return n

    def flush(self) -> None:
        """Flush the real stream (a held, incomplete CasADi line stays held until its newline)."""
        self._stream.flush()

    def release(self) -> None:
        """Write out a held incomplete line (at exit) unless it is the dropped warning."""
        if self._held and _DROPPED not in self._held:
            self._stream.write(self._held)
        self._held = ""
        self._stream.flush()

    def __getattr__(self, name: str) -> Any:
        return getattr(self._stream, name)


def install() -> CasadiInterruptFilter:
    """Put a :class:`CasadiInterruptFilter` over ``sys.stderr`` (once) and return it."""
    current: Any = sys.stderr
    if isinstance(current, CasadiInterruptFilter):
        return current
    wrapped = CasadiInterruptFilter(current)
    sys.stderr = wrapped
    return wrapped
