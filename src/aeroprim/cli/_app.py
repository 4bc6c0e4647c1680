"""The top-level ``aeroprim`` Typer application and its error handling."""

from __future__ import annotations

import contextlib
import importlib
import io
import logging
import os
import sys
from typing import Any

import typer
from typer._click.core import Context
from typer.core import TyperGroup

from aeroprim import __version__
from aeroprim._errors import AeroprimError
from aeroprim._interrupt import install as install_interrupt_handler
from aeroprim._interrupt import interrupted

__all__ = ["app", "main"]

#: CLI modules, each with ``register(app: typer.Typer) -> None``.
_COMMAND_MODULES: tuple[str, ...] = (
    "aeroprim.cli._imitate",
    "aeroprim.cli._mpc",
    "aeroprim.cli._demos",
    "aeroprim.cli._simulate",
    "aeroprim.cli._learn",
    "aeroprim.cli._certify",
    "aeroprim.cli._reproduce",
    "aeroprim.cli._library",
    "aeroprim.cli._build",
    # one line per CLI module, e.g. "aeroprim.cli._mpc",
)


#: Exit code of a command ended by Ctrl-C (128 + SIGINT), as shells report it.
EXIT_INTERRUPTED = 130


def _quiet_stdout() -> None:
    """Point stdout at /dev/null so that the interpreter's final flush into a closed pipe stays silent."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):  # no real file descriptor (a test runner's buffer)
        pass


def _interrupt() -> typer.Exit:
    typer.echo("aeroprim: interrupted", err=True)
    return typer.Exit(code=EXIT_INTERRUPTED)


class _Group(TyperGroup):
    """Turns aeroprim's errors (and missing files) into one line on stderr and exit code 2; Ctrl-C into one
    line and exit code 130; a closed output pipe (``| head``) into a quiet exit 0."""

    def invoke(self, ctx: Context) -> Any:
        try:
            result = super().invoke(ctx)
        except KeyboardInterrupt:
            raise _interrupt() from None
        except BrokenPipeError:
            _quiet_stdout()
            raise typer.Exit(code=0) from None
        except (AeroprimError, OSError) as exc:
            if interrupted():  # a solver that caught Ctrl-C and reported it as its own failure
                raise _interrupt() from None
            debug = bool((ctx.obj or {}).get("debug")) or os.environ.get("AEROPRIM_DEBUG") == "1"
            if debug:
                raise
            kind = type(exc).__name__
            typer.echo(f"aeroprim: error: {kind}: {exc}", err=True)
            raise typer.Exit(code=2) from None
        if interrupted():  # Ctrl-C swallowed by native code: the run must not look complete
            raise _interrupt()
        return result


app = typer.Typer(
    name="aeroprim",
    cls=_Group,
    help="Safe motion planning and learning for unmanned aerial systems.",
    no_args_is_help=False,
    invoke_without_command=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


def _version_callback(value: bool) -> None:
    if value:
        typer.echo(f"aeroprim {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    ctx: typer.Context,
    version: bool = typer.Option(
        False, "--version", callback=_version_callback, is_eager=True, help="Show the version and exit."
    ),
    debug: bool = typer.Option(False, "--debug", help="Show full tracebacks instead of one-line errors."),
    verbose: bool = typer.Option(False, "--verbose", "-v", help="Log progress at INFO level to stderr."),
) -> None:
    """Safe motion planning and learning for unmanned aerial systems."""
    if ctx.invoked_subcommand is None:  # `aeroprim` alone: the help, on stdout, exit 0
        buffer = io.StringIO()
        with contextlib.redirect_stdout(buffer):  # typer's rich help prints itself; keep pipes our business
            text = ctx.get_help()
        typer.echo(buffer.getvalue() + (text or ""), nl=False)
        raise typer.Exit()
    ctx.obj = {"debug": debug}
    if verbose:
        logging.basicConfig(level=logging.INFO, stream=sys.stderr, format="%(name)s: %(message)s")


for _module in _COMMAND_MODULES:
    importlib.import_module(_module).register(app)


def _ascii_safe_streams() -> None:
    """On a terminal that is not UTF-8, replace what it cannot show instead of failing with UnicodeEncodeError."""
    for stream in (sys.stdout, sys.stderr):
        encoding = (getattr(stream, "encoding", None) or "").lower().replace("-", "")
        if not encoding.startswith("utf") and hasattr(stream, "reconfigure"):
            stream.reconfigure(errors="replace")


def main() -> None:
    """Entry point of the ``aeroprim`` console script."""
    install_interrupt_handler()
    _ascii_safe_streams()
    try:
        app()
    except BrokenPipeError:  # raised while flushing after the command
        _quiet_stdout()
        sys.exit(0)
    except KeyboardInterrupt:  # before or after a command (start-up, shutdown)
        sys.stderr.write("aeroprim: interrupted\n")
        sys.exit(EXIT_INTERRUPTED)
