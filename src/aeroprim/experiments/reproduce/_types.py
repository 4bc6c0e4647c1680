"""Result types of :func:`aeroprim.experiments.reproduce`: figure outcomes, agreement rows, certificates."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, TypeVar

import numpy as np

from aeroprim._checks import check_choice
from aeroprim._errors import ShapeError, ValidationError
from aeroprim._json import to_json_value
from aeroprim.analysis import ContractionCertificate, ReachableTube
from aeroprim.experiments._figure4_helicopter import Figure4Result
from aeroprim.experiments._figure6_figure9_mpc import Figure6Result, Figure9Result
from aeroprim.experiments._figure7_dmp_internals import Figure7Result
from aeroprim.experiments._figure8_combination import Figure8Result
from aeroprim.experiments._figure10_pi2_transfer import Figure10Result

__all__ = ["ROW_KINDS", "AgreementRow", "CertificateEntry", "FigureOutcome", "FigureResult", "figure_result"]

#: What a figure's experiment returns (Figures 10, 11 and 12 share one PI^2 run, :class:`Figure10Result`).
FigureResult = Figure4Result | Figure6Result | Figure7Result | Figure8Result | Figure9Result | Figure10Result

_COMPARISONS = ("equal", "at_most", "below")
#: What an agreement row is: an input copied from the paper (``setting``), true because of how it was computed
#: (``by_construction``, with the reason), or a result of the run (``measured``). Only measured rows count.
ROW_KINDS = ("setting", "by_construction", "measured")


@dataclass(frozen=True, eq=False)
class FigureOutcome:
    """One figure of the run.

    Attributes
    ----------
    key : str
        ``"fig4"`` ... ``"fig12"``.
    title : str
    result : FigureResult
        The experiment's result object (what the plotting functions draw).
    numbers : dict
        JSON-safe scalars and small arrays measured for the figure.
    seconds : float
        Wall time of the figure's own computation, s (not deterministic; kept out of comparisons).
    """

    key: str
    title: str
    result: FigureResult
    numbers: dict[str, Any] = field(default_factory=dict)
    seconds: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe: key, title, numbers (timings under ``seconds``)."""
        return {
            "key": self.key,
            "title": self.title,
            "numbers": to_json_value(self.numbers, "numbers"),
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
            "paper": to_json_value(self.paper),
            "measured": to_json_value(self.measured),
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
    certificate : ContractionCertificate or None
        None for tubes.
    tube : ReachableTube or None
        None for certificates (and for a tube that could not be computed: ``summary`` says why).
    """

    figure: str
    name: str
    kind: str
    summary: dict[str, Any]
    certificate: ContractionCertificate | None = None
    tube: ReachableTube | None = None

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe mapping (the full certificate as its own ``to_dict`` when present)."""
        out: dict[str, Any] = {"figure": self.figure, "name": self.name, "kind": self.kind,
                               "summary": to_json_value(self.summary, "summary")}
        if self.certificate is not None:
            out["certificate"] = to_json_value(self.certificate.to_dict(), "certificate")
        return out


R = TypeVar("R")


def figure_result(figures: Mapping[str, FigureOutcome], key: str, kind: type[R]) -> R | None:
    """The result of figure ``key`` if it ran, else None; a :class:`ValidationError` if it is not a ``kind``."""
    outcome = figures.get(key)
    if outcome is None:
        return None
    if not isinstance(outcome.result, kind):
        raise ValidationError(f"figures[{key!r}]: expected a {kind.__name__} result, "
                              f"got {type(outcome.result).__name__}")
    return outcome.result
