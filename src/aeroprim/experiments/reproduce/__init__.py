"""The paper's section 3 end to end: :func:`reproduce` -> :class:`ReproduceResult`.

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

from aeroprim.experiments.reproduce._failures import failures
from aeroprim.experiments.reproduce._pipeline import ProgressCallback, ReproduceResult, reproduce
from aeroprim.experiments.reproduce._registry import FIGURE_KEYS, FIGURE_TITLES, FIGURES, FigureSpec
from aeroprim.experiments.reproduce._settings import ReproduceSettings
from aeroprim.experiments.reproduce._types import AgreementRow, CertificateEntry, FigureOutcome, FigureResult

__all__ = [
    "FIGURES",
    "FIGURE_KEYS",
    "FIGURE_TITLES",
    "AgreementRow",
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
