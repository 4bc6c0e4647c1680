"""The figures of the ``reproduce`` pipeline, registered once: key, title, step and the paper's claims.

Adding a figure is one :class:`FigureSpec` in :data:`FIGURES` (and a ``plot_figure<N>`` in
:mod:`aeroprim.plotting`, found by the figure's number); :data:`FIGURE_KEYS` and :data:`FIGURE_TITLES` are read
from it.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from aeroprim.experiments.reproduce._claims import (
    claims_fig4,
    claims_fig6,
    claims_fig8,
    claims_fig9,
    claims_fig10,
    claims_fig11,
    claims_fig12,
)
from aeroprim.experiments.reproduce._steps import (
    Step,
    step_fig4,
    step_fig6,
    step_fig7,
    step_fig8,
    step_fig9,
    step_fig10,
    step_fig11,
    step_fig12,
)
from aeroprim.experiments.reproduce._types import AgreementRow, FigureOutcome

__all__ = ["FIGURES", "FIGURE_KEYS", "FIGURE_TITLES", "FigureSpec", "agreement_rows"]


@dataclass(frozen=True)
class FigureSpec:
    """One figure of the paper that the pipeline reproduces.

    Attributes
    ----------
    key : str
        ``"fig<N>"``, N the paper's figure number.
    title : str
    step : callable
        ``step(ctx) -> (result, numbers)``: the experiment's result (what is drawn) and the numbers measured.
    claims : callable or None
        ``claims(result) -> list of AgreementRow``: what the paper states about the figure, next to what was
        measured; None for a figure about which the paper states no number.
    """

    key: str
    title: str
    step: Step
    claims: Callable[[Any], list[AgreementRow]] | None = None

    @property
    def number(self) -> int:
        """The paper's figure number."""
        return int(self.key.removeprefix("fig"))


#: The paper's figures that ``reproduce`` runs, in the paper's order.
FIGURES: dict[str, FigureSpec] = {spec.key: spec for spec in (
    FigureSpec("fig4", "Figure 4: helicopter pitch and travel tracking of a combined primitive", step_fig4,
               claims_fig4),
    FigureSpec("fig6", "Figure 6: MPC point stabilization to (1.5, 1.5, 0) with predicted horizons", step_fig6,
               claims_fig6),
    FigureSpec("fig7", "Figure 7: DMP internals for the x-axis", step_fig7),
    FigureSpec("fig8", "Figure 8: combination of the (1, 1, 0) and (1.5, 1.5, 0) primitives", step_fig8,
               claims_fig8),
    FigureSpec("fig9", "Figure 9: MPC following the combined trajectory", step_fig9, claims_fig9),
    FigureSpec("fig10", "Figure 10: PI^2 learned flight maneuver to (1.5, 1.5)", step_fig10, claims_fig10),
    FigureSpec("fig11", "Figure 11: PI^2 learning curves of the two primitives", step_fig11, claims_fig11),
    FigureSpec("fig12", "Figure 12: learning curve of the combined primitive", step_fig12, claims_fig12),
)}

#: Keys of :data:`FIGURES`, in the paper's order.
FIGURE_KEYS: tuple[str, ...] = tuple(FIGURES)

#: Key -> title of every figure.
FIGURE_TITLES: dict[str, str] = {key: spec.title for key, spec in FIGURES.items()}


def agreement_rows(figures: Mapping[str, FigureOutcome]) -> tuple[AgreementRow, ...]:
    """All rows of the figures that ran, in figure order."""
    rows: list[AgreementRow] = []
    for key, outcome in figures.items():
        claims = FIGURES[key].claims
        if claims is not None:
            rows.extend(claims(outcome.result))
    return tuple(rows)
