"""Output helpers for CLI commands: one JSON object on stdout, or rich tables for people."""

from __future__ import annotations

import json
import math
import os
import re
import sys
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from typing import TYPE_CHECKING, Any

import typer

from aeroprim._errors import DivergenceError, ValidationError
from aeroprim._interrupt import raise_if_interrupted
from aeroprim._json import to_json_value

if TYPE_CHECKING:
    import numpy as np
    from rich.console import Console

__all__ = ["check_finite_result", "console", "emit_json", "option_names", "parse_names", "parse_vector",
           "print_mapping"]


def _quiet_pipe_console() -> Console:
    """A rich console whose output into a closed pipe (``aeroprim ... | head``) ends the command with exit 0.

    (rich's own handling exits with 1, which makes ``set -o pipefail`` scripts fail for an ordinary ``head``.)
    """
    from rich.console import Console

    class QuietPipeConsole(Console):
        def on_broken_pipe(self) -> None:
            self.quiet = True
            try:
                devnull = os.open(os.devnull, os.O_WRONLY)
                os.dup2(devnull, sys.stdout.fileno())
            except (OSError, ValueError, AttributeError):
                pass
            raise SystemExit(0)

    # no markup: names, paths and labels are the user's or the data's ("time per stage [s]", a primitive called
    # "[bold]x"); rich would read "[s]" as a style and drop it. Styles are given as Text/style= where wanted.
    return QuietPipeConsole(markup=False)


class _Console:
    """The rich console, made on first use (importing rich costs start-up time that ``--help`` need not pay)."""

    _console: Console | None = None

    def __getattr__(self, name: str) -> Any:
        if self._console is None:
            self._console = _quiet_pipe_console()
        return getattr(self._console, name)


console: Any = _Console()


def emit_json(obj: Mapping[str, Any]) -> None:
    """Print ``obj`` as one JSON object on stdout (not after Ctrl-C: an interrupted run prints no result)."""
    raise_if_interrupted()
    typer.echo(json.dumps(to_json_value(obj, "result"), allow_nan=False))


def print_mapping(title: str, obj: Mapping[str, Any], *, state_units: Sequence[str] | None = None,
                  units: Mapping[str, str] | None = None) -> None:
    """Print ``obj`` for a person: a two-column table (see :mod:`aeroprim.cli._render`); not after Ctrl-C."""
    raise_if_interrupted()
    from rich.table import Table

    from aeroprim.cli._render import render_rows

    table = Table(title=title, show_header=False)
    table.add_column("quantity", style="bold", no_wrap=True)
    table.add_column("value", overflow="fold")  # a long path or name wraps at 80 columns, never cut with "…"
    for label, text in render_rows(obj, state_units, units):
        table.add_row(label, text)
    console.print(table)


#: One number of a list: ASCII decimal digits, an optional sign, point and exponent ("1.5", "-2e-3").
_NUMBER = re.compile(r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?\Z")


def parse_vector(text: str, name: str, *, size: int | None = None) -> np.ndarray:
    """Parse ``"1.5,1.5,0"`` into a float array: comma-separated ASCII decimal numbers, no empty fields.

    Spaces around a field are allowed; anything else (an empty field, ``1_0``, non-ASCII digits, ``inf``,
    ``nan``, a number too large for a float) is a :class:`ValidationError` naming ``name`` and the field.
    """
    from aeroprim._checks import check_array

    fields = text.split(",")
    values: list[float] = []
    for i, raw in enumerate(fields):
        field = raw.strip(" \t")
        if field == "":
            where = "empty field" if len(fields) > 1 else "nothing"
            raise ValidationError(f"{name}: expected comma-separated numbers such as 1.5,1.5,0, got {where} "
                                  f"{'at position ' + str(i + 1) + ' ' if len(fields) > 1 else ''}in {text!r}")
        if not field.isascii() or _NUMBER.match(field) is None:
            raise ValidationError(f"{name}: field {i + 1} ({field!r}) is not an ASCII decimal number; expected "
                                  f"comma-separated numbers such as 1.5,1.5,0, got {text!r}")
        value = float(field)
        if not math.isfinite(value):
            raise ValidationError(f"{name}: field {i + 1} ({field!r}) is too large for a floating-point number")
        values.append(value)
    arr = check_array(values, name, ndim=1, min_size=1)
    if size is not None and arr.size != size:
        raise ValidationError(f"{name}: expected {size} comma-separated numbers, got {arr.size} ({text!r})")
    return arr


def parse_names(text: str, name: str) -> list[str]:
    """Parse ``"x,y,z"`` into names: no empty field, no name twice (a :class:`ValidationError` naming ``name``)."""
    names = [part.strip() for part in text.split(",")]
    for i, part in enumerate(names):
        if not part:
            raise ValidationError(f"{name}: expected comma-separated names such as x,y, got an empty field at "
                                  f"position {i + 1} in {text!r}")
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:
        raise ValidationError(f"{name}: each name once, got {', '.join(repeated)} more than once in {text!r}")
    return names


def check_finite_result(arrays: Mapping[str, Any], what: str) -> None:
    """:class:`DivergenceError` if any of ``arrays`` holds a non-finite value (a result is never ``null``)."""
    import numpy as np

    for key, value in arrays.items():
        arr = np.asarray(value, dtype=np.float64)
        bad = ~np.isfinite(arr)
        if bad.any():
            raise DivergenceError(f"{what}: the result {key} left the floating-point range ({int(bad.sum())} "
                                  "non-finite value(s)); use smaller goals, durations or gains")


@contextmanager
def option_names(names: Mapping[str, str]) -> Iterator[None]:
    """Re-raise a :class:`ValidationError` about a library argument under the command-line option it came from.

    ``names`` maps argument names (as the library's messages start, ``"phi_max: ..."``) to options
    (``"--phi-max"``); the error keeps its type and the rest of its message.
    """
    try:
        yield
    except ValidationError as exc:
        text = str(exc)
        head, sep, rest = text.partition(":")
        if sep and head in names:
            raise type(exc)(f"{names[head]}:{rest}") from None
        raise
