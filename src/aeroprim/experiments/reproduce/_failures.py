"""Which contraction certificates and reachable tubes of a ``reproduce`` run failed, and why.

Read from the results document (:meth:`ReproduceResult.to_dict`, i.e. ``results.json``), so that the report,
the terminal summary and a reader of a stored ``results.json`` give the same list.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from aeroprim._format import format_short

__all__ = ["failures"]


def failures(data: Mapping[str, Any]) -> list[tuple[str, str]]:
    """Every certificate or tube of the run that failed, with its reason: ``[(name, reason), ...]``.

    A certificate fails when it is not contracting or not rigorous; a tube when it could not be computed or
    a Monte-Carlo sample left it.
    """
    out: list[tuple[str, str]] = []
    for c in data.get("certificates", []):
        s = c.get("summary", {})
        cert = c.get("certificate") or {}
        notes = str(cert.get("notes", ""))
        if c.get("kind") == "tube":
            if not s.get("computed", True):
                out.append((c["name"], f"no tube: {s.get('reason', 'not computed')}"))
            elif s.get("sound") is False:
                out.append((c["name"], f"{s.get('n_outside')} of {s.get('n_trajectories')} Monte-Carlo "
                                       "trajectories left the tube"))
            continue
        if s.get("contracting") is False:
            why = str(s.get("why_not") or notes or "rate <= 0").removeprefix("not contracting: ")
            out.append((c["name"], f"not contracting: rate {format_short(s.get('rate'))} 1/s; {why}"))
        elif s.get("rigorous") is False:
            why = notes[notes.index("not rigorous"):] if "not rigorous" in notes else (notes or "not rigorous")
            out.append((c["name"], f"contracting at rate {format_short(s.get('rate'))} 1/s but {why}"))
    return out
