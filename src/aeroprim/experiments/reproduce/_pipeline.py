"""The paper's section 3 end to end: every figure's experiment, the numbers the paper states, certificates.

:func:`reproduce` runs the experiments (no plotting inside; :mod:`aeroprim.plotting` draws the result and
writes the report), compares every number the paper states with what was measured, certifies the flown
primitives, and stores the primitives it made in a maneuver library when a path is given.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from aeroprim import __version__
from aeroprim._checks import check_int
from aeroprim._errors import ValidationError
from aeroprim._json import to_json_value
from aeroprim.experiments.reproduce._beyond import BEYOND, BEYOND_KEYS, BeyondOutcome, BeyondSkipped
from aeroprim.experiments.reproduce._certificates import certificate_entries
from aeroprim.experiments.reproduce._library_store import store_primitives
from aeroprim.experiments.reproduce._registry import FIGURE_KEYS, FIGURES, agreement_rows
from aeroprim.experiments.reproduce._settings import ReproduceSettings
from aeroprim.experiments.reproduce._steps import PipelineContext
from aeroprim.experiments.reproduce._types import AgreementRow, CertificateEntry, FigureOutcome

__all__ = ["ProgressCallback", "ReproduceResult", "reproduce"]

logger = logging.getLogger(__name__)

#: ``progress(description, completed, total)``: called before each step and once at the end.
ProgressCallback = Callable[[str, int, int], None]

#: Version of the layout of :meth:`ReproduceResult.to_dict`.
RESULTS_SCHEMA = 3  # 3: ``beyond_paper`` (aeroprim's own experiments); 2: figures have no ``available``/``reason``

#: What ``results.json`` says of its ``beyond_paper`` section.
BEYOND_NOTE = ("aeroprim's own experiments, not in Perk & Inalhan 2022: the paper states nothing about them, so "
               "nothing here is an agreement with it; every number is measured in this run")


@dataclass(frozen=True, eq=False)
class ReproduceResult:
    """Everything one run of the pipeline produced.

    Attributes
    ----------
    figures : dict of str to FigureOutcome
        The requested figures in the paper's order.
    beyond : dict of str to BeyondOutcome
        The requested beyond-the-paper entries (:data:`BEYOND`), apart from the paper's figures.
    agreement : tuple of AgreementRow
        "paper says / measured / agrees?" for every number the paper states about the figures that ran.
    certificates : tuple of CertificateEntry
        Contraction certificates of the flown primitives and their combinations; reachable tubes.
    settings : ReproduceSettings
    seed : int
    reduced : bool
    library_path : Path or None
        The maneuver library the primitives were stored in.
    library_entries : tuple of str
        Names stored (or revised) in it by this run.
    seconds : float
        Wall time of the whole run, s.
    """

    figures: dict[str, FigureOutcome]
    agreement: tuple[AgreementRow, ...]
    certificates: tuple[CertificateEntry, ...]
    settings: ReproduceSettings
    seed: int
    reduced: bool
    library_path: Path | None
    library_entries: tuple[str, ...]
    seconds: float
    beyond: dict[str, BeyondOutcome] = field(default_factory=dict)

    @property
    def measured(self) -> tuple[AgreementRow, ...]:
        """The agreement rows of ``kind == "measured"`` (the claims the run can confirm or refute)."""
        return tuple(r for r in self.agreement if r.kind == "measured")

    @property
    def n_agree(self) -> int:
        """Number of measured rows that agree (settings and by-construction rows are not counted)."""
        return sum(r.agrees for r in self.measured)

    def count(self, kind: str) -> int:
        """Number of agreement rows of ``kind`` (``"setting"``, ``"by_construction"``, ``"measured"``)."""
        return sum(r.kind == kind for r in self.agreement)

    @property
    def headline(self) -> str:
        """``"N of M measured claims agree; K settings; J by construction"``."""
        return (f"{self.n_agree} of {len(self.measured)} measured claims agree; {self.count('setting')} settings; "
                f"{self.count('by_construction')} by construction")

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe mapping (strict JSON: non-finite numbers become None). Timings are under ``seconds`` keys."""
        return to_json_value({
            "schema": RESULTS_SCHEMA,
            "aeroprim_version": __version__,
            "paper": "Perk & Inalhan 2022, Safe Motion Planning and Learning for Unmanned Aerial Systems, "
                     "Aerospace 9(2):56",
            "seed": self.seed,
            "reduced": self.reduced,
            "settings": self.settings.to_dict(),
            "figures": {k: o.to_dict() for k, o in self.figures.items()},
            "agreement": [r.to_dict() for r in self.agreement],
            "n_agree": self.n_agree,
            "n_claims": len(self.measured),
            "n_settings": self.count("setting"),
            "n_by_construction": self.count("by_construction"),
            "headline": self.headline,
            "certificates": [c.to_dict() for c in self.certificates],
            "library": {"path": self.library_path, "entries": list(self.library_entries)},
            "beyond_paper": {"note": BEYOND_NOTE, "entries": {k: o.to_dict() for k, o in self.beyond.items()}},
            "seconds": self.seconds,
        })


def _parse_only(only: Iterable[str] | str | None) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """(figure keys, beyond-the-paper keys) to run; everything by default."""
    if only is None:
        return FIGURE_KEYS, BEYOND_KEYS
    items = [s.strip().lower() for s in (only.split(",") if isinstance(only, str) else only)]
    items = [s if s.startswith(("fig", "beyond")) else f"fig{s}" for s in items if s]
    if "beyond" in items:  # every beyond-the-paper entry
        items = [s for s in items if s != "beyond"] + list(BEYOND_KEYS)
    unknown = [s for s in items if s not in FIGURE_KEYS and s not in BEYOND_KEYS]
    if unknown or not items:
        raise ValidationError(f"only: expected some of {', '.join(FIGURE_KEYS + BEYOND_KEYS)} (or beyond), "
                              f"got {unknown or 'nothing'}")
    return tuple(k for k in FIGURE_KEYS if k in items), tuple(k for k in BEYOND_KEYS if k in items)


def _run_beyond(key: str, ctx: PipelineContext) -> BeyondOutcome:
    spec = BEYOND[key]
    t0 = time.perf_counter()
    try:
        result, numbers, rows = spec.step(ctx)
    except BeyondSkipped as why:
        logger.warning("%s: skipped: %s", key, why)
        return BeyondOutcome(key, spec.title, skipped=str(why), seconds=time.perf_counter() - t0)
    outcome = BeyondOutcome(key, spec.title, result, numbers, tuple(rows), seconds=time.perf_counter() - t0)
    logger.info("%s: done in %.2f s", key, outcome.seconds)
    return outcome


def reproduce(
    *,
    only: Iterable[str] | str | None = None,
    seed: int = 0,
    reduced: bool = False,
    library_path: str | Path | None = None,
    progress: ProgressCallback | None = None,
    px4_log: str | Path | None = None,
) -> ReproduceResult:
    """Run the paper's section 3 (Figures 4, 6-12), compare with its numbers, certify what was flown; then
    aeroprim's own experiments beyond the paper (:data:`BEYOND`), kept apart.

    Parameters
    ----------
    only : iterable of str or str, optional
        Figures and beyond-the-paper entries to run, e.g. ``("fig6", "fig8")`` or ``"fig6,fig8"`` (``"6"``
        works too; ``"beyond"`` is every beyond-the-paper entry); all by default.
        What a figure needs from others is computed but only the requested figures are reported.
    seed : int
        Seed of every random choice (PI^2 exploration, Monte-Carlo checks of tubes). Same seed, same numbers.
    reduced : bool
        Small sizes (:meth:`ReproduceSettings.reduced`) for tests; the paper's protocol rows then disagree.
    library_path : str or Path, optional
        Maneuver library to store the primitives in (created if missing; existing names get a new revision).
    progress : callable, optional
        ``progress(description, completed, total)``.
    px4_log : str or Path, optional
        The PX4 log of the beyond-the-paper hop (default: ``$AEROPRIM_PX4_LOG``, or ``../shared/data/px4``;
        without one that entry is skipped, with the reason).

    Returns
    -------
    ReproduceResult
    """
    keys, beyond_keys = _parse_only(only)
    seed = check_int(seed, "seed", minimum=0)
    settings = ReproduceSettings.reduced() if reduced else ReproduceSettings.full()
    if px4_log is not None:  # a wrong path is refused before any work, not after the figures
        from aeroprim.experiments._beyond_quadrotor import find_px4_log

        px4_log = find_px4_log(px4_log)
    ctx = PipelineContext(settings, seed, px4_log)
    total = len(keys) + len(beyond_keys) + 1
    t_start = time.perf_counter()
    figures: dict[str, FigureOutcome] = {}
    for i, key in enumerate(keys):
        spec = FIGURES[key]
        if progress is not None:
            progress(spec.title, i, total)
        t0 = time.perf_counter()
        result, numbers = spec.step(ctx)
        figures[key] = FigureOutcome(key, spec.title, result, numbers=numbers, seconds=time.perf_counter() - t0)
        logger.info("%s: done in %.2f s", key, figures[key].seconds)
    if progress is not None:
        progress("contraction certificates and reachable tubes", len(keys), total)
    certificates = tuple(certificate_entries(figures, ctx))
    rows = agreement_rows(figures)
    beyond: dict[str, BeyondOutcome] = {}
    for i, key in enumerate(beyond_keys):
        if progress is not None:
            progress(BEYOND[key].title, len(keys) + i, total)
        beyond[key] = _run_beyond(key, ctx)
    stored: tuple[str, ...] = ()
    if library_path is not None:
        if progress is not None:
            progress(f"storing the primitives in {library_path}", total - 1, total)
        stored = store_primitives(figures, library_path, seed=seed)
    if progress is not None:
        progress("done", total, total)
    return ReproduceResult(
        figures=figures,
        agreement=rows,
        certificates=certificates,
        settings=settings,
        seed=seed,
        reduced=bool(reduced),
        library_path=None if library_path is None else Path(library_path),
        library_entries=stored,
        seconds=time.perf_counter() - t_start,
        beyond=beyond,
    )
