"""The top-level ``aeroprim`` Typer application and its error handling."""

from __future__ import annotations

import importlib
import logging
import os
import sys
from typing import Any

import typer
from typer._click.core import Context
from typer.core import TyperGroup

from aeroprim import __version__
from aeroprim._errors import AeroprimError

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


class _Group(TyperGroup):
    """Turns aeroprim's errors (and missing files) into one line on stderr and exit code 2."""

    def invoke(self, ctx: Context) -> Any:
        try:
            return super().invoke(ctx)
        except (AeroprimError, OSError) as exc:
            debug = bool((ctx.obj or {}).get("debug")) or os.environ.get("AEROPRIM_DEBUG") == "1"
            if debug:
                raise
            kind = type(exc).__name__
            typer.echo(f"aeroprim: error: {kind}: {exc}", err=True)
            raise typer.Exit(code=2) from None


app = typer.Typer(
    name="aeroprim",
    cls=_Group,
    help="Safe motion planning and learning for unmanned aerial systems.",
    no_args_is_help=True,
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
    ctx.obj = {"debug": debug}
    if verbose:
        logging.basicConfig(level=logging.INFO, stream=sys.stderr, format="%(name)s: %(message)s")


for _module in _COMMAND_MODULES:
    importlib.import_module(_module).register(app)


def main() -> None:
    """Entry point of the ``aeroprim`` console script."""
    app()
