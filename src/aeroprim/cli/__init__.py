"""The ``aeroprim`` command line: a thin layer over the library.

Every command that computes something accepts ``--json`` and then prints exactly one JSON object on
stdout. Errors raised by aeroprim become a one-line message on stderr and exit code 2 (``--debug``
shows the traceback instead).
"""

from __future__ import annotations

import sys
from typing import Any

__all__ = ["app", "main"]


def main() -> None:
    """Entry point of the ``aeroprim`` console script.

    The Ctrl-C handler is installed before the command modules (numpy, CasADi, ...) are imported, so an
    interrupt during start-up also ends with one line and exit code 130.
    """
    from aeroprim._interrupt import install

    install()
    try:
        from aeroprim.cli._app import main as run
    except KeyboardInterrupt:
        sys.stderr.write("aeroprim: interrupted\n")
        sys.exit(130)
    run()


def __getattr__(name: str) -> Any:  # ``aeroprim.cli.app`` is imported on first use
    if name == "app":
        from aeroprim.cli._app import app

        return app
    raise AttributeError(f"module 'aeroprim.cli' has no attribute {name!r}")
