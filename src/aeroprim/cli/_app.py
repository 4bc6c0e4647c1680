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
import typer.main
from typer._click.core import Command, Context
from typer._click.exceptions import UsageError
from typer._click.formatting import HelpFormatter
from typer.core import TyperCommand, TyperGroup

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
    "aeroprim.cli._plan",
    # one line per CLI module, e.g. "aeroprim.cli._mpc",
)

#: Top-level commands loaded on first use, in help order: name -> (module, one-line help). A module in
#: ``_COMMAND_MODULES`` that is not listed here is imported at start-up (slower, but always works).
_LAZY: dict[str, tuple[str, str]] = {
    "imitate": ("aeroprim.cli._imitate", "Imitate a demonstration with a DMP; report the imitation error."),
    "rollout": ("aeroprim.cli._imitate", "Roll a primitive out (optionally to a new goal, start, duration)."),
    "learn": ("aeroprim.cli._learn", "Improve a stored primitive with PI^2 (a new revision)."),
    "certify": ("aeroprim.cli._certify", "Certify contraction: rate, metric, region and margins."),
    "reproduce": ("aeroprim.cli._reproduce", "Reproduce the paper's section 3: figures, agreement table."),
    "combine": ("aeroprim.cli._library", "Combine stored primitives in parallel (eq. 25)."),
    "synthesize": ("aeroprim.cli._library", "Synthesize a maneuver to a new goal from the library."),
    "sequence": ("aeroprim.cli._library", "Chain stored primitives serially and store the sequence."),
    "mpc": ("aeroprim.cli._mpc", "Model predictive control of the 2D UAV (CasADi + IPOPT)."),
    "demos": ("aeroprim.cli._demos", "Inspect demonstration files and find maneuvers in them."),
    "simulate": ("aeroprim.cli._simulate", "Fly a primitive on a vehicle model and report the tracking."),
    "library": ("aeroprim.cli._library", "The maneuver library: build, list, show, coverage, import, export."),
    "plan": ("aeroprim.cli._plan", "Plan through obstacles from the library; certify the clearance."),
}


#: The library reads its busy timeout from this variable (``aeroprim.library._schema.BUSY_ENV_VAR``; not imported
#: here, the library costs start-up time).
_BUSY_ENV = "AEROPRIM_BUSY_TIMEOUT"


#: Hints the library words for Python callers, as the command line spells them (option names, not arguments).
_CLI_TERMS: tuple[tuple[str, str], ...] = (
    ("nan_policy='refuse' (choose 'drop' or 'interpolate'", "--nan-policy refuse (choose --nan-policy drop or "
     "interpolate"),
    ("Pass allow_damaged=True to load the intact part", "Pass --allow-damaged to load the intact part"),
    ("pass duration= to retime them", "pass --duration max, min, weighted or SECONDS to retime them"),
    ("extrapolate=True", "--extrapolate"),
    (f"(or wait longer with ${_BUSY_ENV}=seconds)", "(or wait longer: aeroprim --busy-timeout SECONDS COMMAND ...)"),
)


def cli_terms(message: str) -> str:
    """``message`` with the library's Python-argument hints replaced by the command-line options."""
    for python, cli in _CLI_TERMS:
        message = message.replace(python, cli)
    return message


class _Listed(TyperCommand):
    """A lazily loaded command as the top-level help lists it (name and one line; never invoked)."""


def _plain_flags(cmd: Command) -> Command:
    """Show on/off options as plain flags in help (``--json``, not ``--json <bool>``), sub-commands included."""
    for param in [*cmd.params, cmd.get_help_option(Context(cmd))]:
        if param is not None and getattr(param, "is_flag", False) and param.metavar is None:
            param.metavar = ""
    for sub in getattr(cmd, "_loaded" if isinstance(cmd, _Group) else "commands", {}).values():
        _plain_flags(sub)
    return cmd


def _load_module(module: str) -> dict[str, Command]:
    """The click commands that ``module.register`` adds, by name."""
    scratch = typer.Typer(add_completion=False)
    importlib.import_module(module).register(scratch)
    return {name: _plain_flags(cmd) for name, cmd in typer.main.get_group(scratch).commands.items()}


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
    """Loads sub-commands on first use; turns aeroprim's errors (and missing files) into one line on stderr and
    exit code 2, Ctrl-C into one line and exit code 130, a closed output pipe (``| head``) into a quiet exit 0."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        self._loaded: dict[str, Command] = {}
        self._listing = False
        super().__init__(*args, **kwargs)

    @property  # type: ignore[override]
    def commands(self) -> dict[str, Command]:
        """Every sub-command, all modules loaded (for introspection; the group itself loads on demand)."""
        for name in _LAZY:
            self._load(name)
        return self._loaded

    @commands.setter
    def commands(self, value: Any) -> None:
        self._loaded.update(dict(value))

    def add_command(self, cmd: Command, name: str | None = None) -> None:
        self._loaded[name or cmd.name or ""] = cmd

    def _load(self, name: str) -> Command | None:
        if name not in self._loaded and name in _LAZY:
            for found, cmd in _load_module(_LAZY[name][0]).items():
                self._loaded.setdefault(found, cmd)
        return self._loaded.get(name)

    def list_commands(self, ctx: Context) -> list[str]:
        return [*_LAZY, *(n for n in self._loaded if n not in _LAZY)]

    def get_command(self, ctx: Context, cmd_name: str) -> Command | None:
        if self._listing and cmd_name in _LAZY and cmd_name not in self._loaded:
            return _Listed(cmd_name, help=_LAZY[cmd_name][1])
        return self._load(cmd_name)

    def format_help(self, ctx: Context, formatter: HelpFormatter) -> None:
        _plain_flags(self)
        self._listing = True
        try:
            super().format_help(ctx, formatter)
        finally:
            self._listing = False

    def resolve_command(self, ctx: Context, args: list[str]) -> Any:
        name = args[0] if args else ""
        if name not in self._loaded and name not in _LAZY:
            import difflib

            close = difflib.get_close_matches(name, self.list_commands(ctx))
            hint = f" Did you mean {', '.join(repr(c) for c in close)}?" if close else ""
            raise UsageError(f"No such command {name!r}.{hint}", ctx)
        return super().resolve_command(ctx, args)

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
            typer.echo(f"aeroprim: error: {kind}: {cli_terms(str(exc))}", err=True)
            raise typer.Exit(code=2) from None
        except Exception:
            # Ctrl-C inside native code can surface as any error (CasADi's DM.__array__ wraps the pending
            # KeyboardInterrupt in a SystemError): after an interrupt, every error is the interrupt.
            if interrupted():
                raise _interrupt() from None
            raise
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


def _set_busy_timeout(ctx: typer.Context, text: str) -> None:
    """``--busy-timeout`` for this command: checked, then handed to the library for the command's duration."""
    import math

    from aeroprim._errors import ValidationError

    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and 0.0 <= value <= 86_400.0):
        raise ValidationError(f"--busy-timeout: expected seconds in [0, 86400], got {text!r}")
    before = os.environ.get(_BUSY_ENV)
    os.environ[_BUSY_ENV] = repr(value)

    def restore() -> None:
        if before is None:
            os.environ.pop(_BUSY_ENV, None)
        else:
            os.environ[_BUSY_ENV] = before

    ctx.call_on_close(restore)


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
    busy_timeout: str | None = typer.Option(
        None, "--busy-timeout", metavar="SECONDS",
        help=f"How long a library write waits for another aeroprim process's write lock before failing "
             f"(0-86400 s; default ${_BUSY_ENV} or 30).",
    ),
) -> None:
    """Safe motion planning and learning for unmanned aerial systems."""
    if ctx.invoked_subcommand is None:  # `aeroprim` alone: the help, on stdout, exit 0
        buffer = io.StringIO()
        with contextlib.redirect_stdout(buffer):  # typer's rich help prints itself; keep pipes our business
            text = ctx.get_help()
        typer.echo(buffer.getvalue() + (text or ""), nl=False)
        raise typer.Exit()
    ctx.obj = {"debug": debug}
    if busy_timeout is not None:
        _set_busy_timeout(ctx, busy_timeout)
    if verbose:
        logging.basicConfig(level=logging.INFO, stream=sys.stderr, format="%(name)s: %(message)s")


for _module in _COMMAND_MODULES:
    if _module not in {m for m, _ in _LAZY.values()}:
        importlib.import_module(_module).register(app)


def _ascii_safe_streams() -> None:
    """On a terminal that is not UTF-8, replace what it cannot show instead of failing with UnicodeEncodeError."""
    for stream in (sys.stdout, sys.stderr):
        encoding = (getattr(stream, "encoding", None) or "").lower().replace("-", "")
        if not encoding.startswith("utf") and hasattr(stream, "reconfigure"):
            stream.reconfigure(errors="replace")


def main() -> None:
    """Entry point of the ``aeroprim`` console script."""
    from aeroprim.cli._stderr import install as filter_stderr

    install_interrupt_handler()
    _ascii_safe_streams()
    stderr = filter_stderr()  # Ctrl-C inside IPOPT: no CasADi warning line before "aeroprim: interrupted"
    try:
        app()
    except BrokenPipeError:  # raised while flushing after the command
        _quiet_stdout()
        sys.exit(0)
    except KeyboardInterrupt:  # before or after a command (start-up, shutdown)
        sys.stderr.write("aeroprim: interrupted\n")
        sys.exit(EXIT_INTERRUPTED)
    finally:
        stderr.release()
