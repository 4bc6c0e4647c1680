"""Result types of :func:`aeroprim.experiments.reproduce`: figure outcomes, agreement rows, certificates."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from aeroprim._checks import check_choice
from aeroprim._errors import ShapeError, ValidationError

__all__ = ["FIGURE_KEYS", "FIGURE_TITLES", "ROW_KINDS", "AgreementRow", "CertificateEntry", "FigureOutcome", "jsonable"]

#: The paper's figures that ``reproduce`` runs, in the paper's order.
FIGURE_KEYS: tuple[str, ...] = ("fig4", "fig6", "fig7", "fig8", "fig9", "fig10", "fig11", "fig12")

FIGURE_TITLES: dict[str, str] = {
    "fig4": "Figure 4: helicopter pitch and travel tracking of a combined primitive",
    "fig6": "Figure 6: MPC point stabilization to (1.5, 1.5, 0) with predicted horizons",
    "fig7": "Figure 7: DMP internals for the x-axis",
    "fig8": "Figure 8: combination of the (1, 1, 0) and (1.5, 1.5, 0) primitives",
    "fig9": "Figure 9: MPC following the combined trajectory",
    "fig10": "Figure 10: PI^2 learned flight maneuver to (1.5, 1.5)",
    "fig11": "Figure 11: PI^2 learning curves of the two primitives",
    "fig12": "Figure 12: learning curve of the combined primitive",
}

_COMPARISONS = ("equal", "at_most", "below")
#: What an agreement row is: an input copied from the paper (``setting``), true because of how it was computed
#: (``by_construction``, with the reason), or a result of the run (``measured``). Only measured rows count.
ROW_KINDS = ("setting", "by_construction", "measured")


def jsonable(value: Any) -> Any:
    """Plain JSON values from numpy arrays/scalars, tuples, mappings and paths (non-finite floats -> None)."""
    if isinstance(value, Mapping):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        f = float(value)
        return f if math.isfinite(f) else None
    if isinstance(value, Path):
        return str(value)
    return value


@dataclass(frozen=True, eq=False)
class FigureOutcome:
    """One figure of the run.

    Attributes
    ----------
    key : str
        ``"fig4"`` ... ``"fig12"``.
    title : str
    available : bool
        False when the experiment the figure needs is not part of this installation (then ``result`` is None).
    reason : str
        Why it is not available (empty when it is).
    result : object or None
        The experiment's result object (what the plotting functions draw).
    numbers : dict
        JSON-safe scalars and small arrays measured for the figure.
    seconds : float
        Wall time of the figure's own computation, s (not deterministic; kept out of comparisons).
    """

    key: str
    title: str
    available: bool
    reason: str = ""
    result: Any = None
    numbers: dict[str, Any] = field(default_factory=dict)
    seconds: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe: key, title, available, reason, numbers (timings under ``seconds``)."""
        return {
            "key": self.key,
            "title": self.title,
            "available": self.available,
            "reason": self.reason,
            "numbers": jsonable(self.numbers),
            "seconds": float(self.seconds),
        }


@dataclass(frozen=True)
class AgreementRow:
    """One number the paper states, next to what this run measured.

    Attributes
    ----------
    figure : str
    claim : str
        What the paper says, in words.
    paper : float or tuple of float
        The paper's value (a bound for ``comparison`` ``"at_most"``/``"below"``).
    measured : float or tuple of float
    tolerance : float
        ``|measured - paper| <= tolerance`` for every component (``"equal"``), or
        ``measured <= paper + tolerance`` (``"at_most"``), or ``measured < paper - tolerance`` (``"below"``).
    comparison : {"equal", "at_most", "below"}
    unit : str
    note : str
        How the measured value was obtained, and every way the run's setting differs from the paper's.
    kind : {"setting", "by_construction", "measured"}
        See :data:`ROW_KINDS`; only ``measured`` rows are claims the run can confirm or refute.
    reason : str
        For ``by_construction``: why it holds whatever the run does (required, non-empty).
    """

    figure: str
    claim: str
    paper: float | tuple[float, ...]
    measured: float | tuple[float, ...]
    tolerance: float
    comparison: str = "equal"
    unit: str = ""
    note: str = ""
    kind: str = "measured"
    reason: str = ""

    def __post_init__(self) -> None:
        check_choice(self.comparison, "comparison", _COMPARISONS)
        check_choice(self.kind, "kind", ROW_KINDS)
        if self.kind == "by_construction" and not self.reason:
            raise ValidationError(f"reason: expected why {self.claim!r} holds by construction, got nothing")
        p, m = np.atleast_1d(np.asarray(self.paper, float)), np.atleast_1d(np.asarray(self.measured, float))
        if p.shape != m.shape:
            raise ShapeError(f"measured: expected the paper's shape {p.shape}, got {m.shape} ({self.claim})")

    @property
    def agrees(self) -> bool:
        """Whether the measured value agrees with the paper's within the tolerance."""
        p = np.atleast_1d(np.asarray(self.paper, dtype=np.float64))
        m = np.atleast_1d(np.asarray(self.measured, dtype=np.float64))
        if not np.all(np.isfinite(m)):
            return False
        if self.comparison == "equal":
            return bool(np.all(np.abs(m - p) <= self.tolerance))
        if self.comparison == "at_most":
            return bool(np.all(m <= p + self.tolerance))
        return bool(np.all(m < p - self.tolerance))

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe mapping including ``agrees``."""
        return {
            "figure": self.figure,
            "claim": self.claim,
            "paper": jsonable(self.paper),
            "measured": jsonable(self.measured),
            "tolerance": float(self.tolerance),
            "comparison": self.comparison,
            "unit": self.unit,
            "note": self.note,
            "kind": self.kind,
            "reason": self.reason,
            "agrees": self.agrees,
        }


@dataclass(frozen=True, eq=False)
class CertificateEntry:
    """A contraction certificate (or a reachable tube) of something the pipeline flew.

    Attributes
    ----------
    figure : str
    name : str
        What was certified, e.g. ``"fig4/combined"``.
    kind : str
        ``"primitive"``, ``"combination"`` (Appendix B.4 rule) or ``"tube"``.
    summary : dict
        JSON-safe numbers (rate, method, metric condition number; for tubes widths and Monte-Carlo soundness).
    certificate : object or None
        The :class:`aeroprim.analysis.ContractionCertificate` (None for tubes).
    tube : object or None
        The :class:`aeroprim.analysis.ReachableTube` (None for certificates).
    """

    figure: str
    name: str
    kind: str
    summary: dict[str, Any]
    certificate: Any = None
    tube: Any = None

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe mapping (the full certificate as its own ``to_dict`` when present)."""
        out: dict[str, Any] = {"figure": self.figure, "name": self.name, "kind": self.kind,
                               "summary": jsonable(self.summary)}
        if self.certificate is not None:
            out["certificate"] = jsonable(self.certificate.to_dict())
        return out
