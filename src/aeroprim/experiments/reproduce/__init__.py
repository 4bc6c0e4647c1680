"""The paper's section 3 end to end: :func:`reproduce` -> :class:`ReproduceResult`.

- :mod:`._beyond`: aeroprim's own experiments beyond the paper, registered once in :data:`BEYOND`
  (:class:`BeyondSpec`; outcomes :class:`BeyondOutcome` with :class:`BeyondRow` lines), kept apart from the
  paper's figures (``results.json`` key ``beyond_paper``).
- :mod:`._registry`: every figure once (:class:`FigureSpec`: key, title, step, claims); :data:`FIGURE_KEYS`.
- :mod:`._steps`: each figure's step (runs its experiment through a shared :class:`PipelineContext`, measures).
- :mod:`._claims`: the numbers the paper states, each next to what was measured (:class:`AgreementRow`).
- :mod:`._certificates`, :mod:`._tube`: contraction certificates of what was flown, the Figure 4 tube;
  :mod:`._failures`: which of them failed, read from the results document (:func:`failures`).
- :mod:`._library_store`: the primitives made, stored in a maneuver library.
- :mod:`._settings`: :class:`ReproduceSettings` (the paper's sizes, or reduced ones for tests).
- :mod:`._types`: :class:`FigureOutcome`, :class:`AgreementRow`, :class:`CertificateEntry`.
- :mod:`._pipeline`: :func:`reproduce` itself.
"""

from __future__ import annotations

from aeroprim.experiments.reproduce._beyond import (
    BEYOND,
    BEYOND_KEYS,
    BeyondOutcome,
    BeyondRow,
    BeyondSkipped,
    BeyondSpec,
)
from aeroprim.experiments.reproduce._failures import failures
from aeroprim.experiments.reproduce._pipeline import ProgressCallback, ReproduceResult, reproduce
from aeroprim.experiments.reproduce._registry import FIGURE_KEYS, FIGURE_TITLES, FIGURES, FigureSpec
from aeroprim.experiments.reproduce._settings import ReproduceSettings
from aeroprim.experiments.reproduce._types import AgreementRow, CertificateEntry, FigureOutcome, FigureResult

__all__ = [
    "BEYOND",
    "BEYOND_KEYS",
    "FIGURES",
    "FIGURE_KEYS",
    "FIGURE_TITLES",
    "AgreementRow",
    "BeyondOutcome",
    "BeyondRow",
    "BeyondSkipped",
    "BeyondSpec",
    "CertificateEntry",
    "FigureOutcome",
    "FigureResult",
    "FigureSpec",
    "ProgressCallback",
    "ReproduceResult",
    "ReproduceSettings",
    "failures",
    "reproduce",
]
