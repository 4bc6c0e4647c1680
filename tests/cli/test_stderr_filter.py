"""CasADi's own Ctrl-C warning is dropped from stderr; everything else passes through unchanged and in order."""

from __future__ import annotations

import io

from hypothesis import given
from hypothesis import strategies as st

from aeroprim.cli._stderr import CasadiInterruptFilter

#: As CasADi 3.7 writes it through PySys_WriteStderr when IPOPT is interrupted (recorded fragments).
WARNING = ['CasADi - ', '2026', '-', '12', '-', '21', ' ', '19', ':', '27', ':', '34', ' WARNING("',
           'KeyboardInterruptException', '") [', '.../casadi/interfaces/ipopt/ipopt_nlp.cpp:114', ']\n']


def test_the_interrupt_warning_is_dropped_and_the_cli_line_kept() -> None:
    out = io.StringIO()
    err = CasadiInterruptFilter(out)
    for piece in WARNING:
        err.write(piece)
    err.write("aeroprim: interrupted\n")
    err.release()
    assert out.getvalue() == "aeroprim: interrupted\n"


def test_other_casadi_warnings_pass_whole() -> None:
    out = io.StringIO()
    err = CasadiInterruptFilter(out)
    other = [p.replace("KeyboardInterruptException", "Option 'x' is deprecated") for p in WARNING]
    for piece in other:
        err.write(piece)
    assert out.getvalue() == "".join(other)


@given(st.lists(st.text(alphabet="ab\nC:\r ", max_size=12), max_size=20), st.integers(0, 20))
def test_everything_else_is_unchanged(texts: list[str], where: int) -> None:
    out = io.StringIO()
    err = CasadiInterruptFilter(out)
    pieces = [*texts[:where], *WARNING, *texts[where:]] if not any(t.startswith("CasADi") for t in texts) else texts
    for piece in pieces:
        err.write(piece)
    err.release()
    expected = "".join(texts)
    # The warning is a whole line of its own: text before it ends at a newline only if the caller wrote one.
    assert out.getvalue() == expected
