"""Store the primitives a ``reproduce`` run made in a maneuver library (a real one, to keep using)."""

from __future__ import annotations

import logging
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from aeroprim import __version__
from aeroprim._json import to_json_value
from aeroprim.analysis import certify_dmp
from aeroprim.experiments._figure4_helicopter import Figure4Result
from aeroprim.experiments._figure7_dmp_internals import Figure7Result
from aeroprim.experiments._figure8_combination import Figure8Result
from aeroprim.experiments._figure10_pi2_transfer import Figure10Result
from aeroprim.experiments.reproduce._types import FigureOutcome, figure_result
from aeroprim.library import open_library
from aeroprim.primitives import DMP

__all__ = ["primitives_of", "store_primitives"]

logger = logging.getLogger(__name__)

#: One primitive to store: (name, dmp, system, provenance extras, learning history or None).
Entry = tuple[str, DMP, str, dict[str, Any], dict[str, Any] | None]


def primitives_of(figures: Mapping[str, FigureOutcome]) -> list[Entry]:
    """The primitives the figures that ran produced, with names, systems and provenance."""
    out: list[Entry] = []
    if (r := figure_result(figures, "fig4", Figure4Result)) is not None:
        for dmp, goal in zip(r.dmps, ("13.7", "20.3"), strict=True):
            out.append((f"paper/fig4/pitch-to-{goal}deg", dmp, "helicopter",
                        {"experiment": "figure4_helicopter", "demonstration": "pilot-like step, flown by FL"}, None))
        out.append(("paper/fig4/combined-peak-16.7deg", r.combined, "helicopter",
                    {"experiment": "figure4_helicopter", "combination": {"alpha": r.alpha,
                                                                         "of": ["paper/fig4/pitch-to-13.7deg",
                                                                                "paper/fig4/pitch-to-20.3deg"]}},
                    None))
    if (r7 := figure_result(figures, "fig7", Figure7Result)) is not None:
        out.append(("paper/fig7/mpc-to-1.5-1.5-0", r7.fit.dmp, "uav2d",
                    {"experiment": "figure7_dmp_internals",
                     "demonstration": "figure 8 MPC point stabilization (default preset) to (1.5, 1.5, 0)"},
                    None))
    if (r8 := figure_result(figures, "fig8", Figure8Result)) is not None:
        names = []
        for dmp, prov in zip(r8.primitives, r8.provenance, strict=True):
            tag = "-".join(f"{v:g}" for v in dmp.goal)
            names.append(f"paper/fig8/mpc-to-{tag}")
            out.append((names[-1], dmp, "uav2d", {"experiment": "figure8_combination", "demonstration": prov}, None))
        out.append(("paper/fig8/combined-to-1.25-1.25-0", r8.combined, "uav2d",
                    {"experiment": "figure8_combination", "combination": {"alpha": r8.alpha, "of": names}}, None))
    learned = (figure_result(figures, key, Figure10Result) for key in ("fig10", "fig11", "fig12"))
    if (r10 := next((r for r in learned if r is not None), None)) is not None:
        names = []
        for p in r10.primitives:
            tag = "-".join(f"{v:g}" for v in p.goal)
            names.append(f"paper/fig11/learned-to-{tag}")
            out.append((names[-1], p.learned, "uav2d",  # the kept update, as `aeroprim learn` stores it
                        {"experiment": "figure10_pi2_transfer", "demonstration": f"{r10.source} to {tag}"},
                        p.learning.history()))
        kept = r10.from_learned.dmp if r10.chosen_from_learned is None else r10.chosen_from_learned[0]
        out.append(("paper/fig12/combined-learned-to-1.25-1.25-0", kept, "uav2d",
                    {"experiment": "figure10_pi2_transfer", "combination": {"alpha": r10.alpha, "of": names}},
                    r10.from_learned.history()))
    return out


def store_primitives(figures: Mapping[str, FigureOutcome], path: str | Path, *, seed: int) -> tuple[str, ...]:
    """Add (or revise, when the name exists) every primitive of the run in the library at ``path``.

    Each record carries the system, provenance (experiment, seed, aeroprim version), the PI^2 history when it
    was learned, and its contraction certificate.

    Returns
    -------
    tuple of str
        The names stored.
    """
    entries = primitives_of(figures)
    with open_library(path) as lib:
        for name, dmp, system, extra, learning in entries:
            provenance = to_json_value({"source": "aeroprim reproduce", "paper": "Perk & Inalhan 2022",
                                   "aeroprim_version": __version__, "seed": seed, **extra})
            certificate = certify_dmp(dmp).to_dict()
            if name in lib:
                lib.update(name, dmp, provenance=provenance, learning=learning, certificate=certificate)
            else:
                lib.add(name, dmp, system=system, provenance=provenance, learning=learning, certificate=certificate)
    logger.info("stored %d primitives in %s", len(entries), path)
    return tuple(e[0] for e in entries)
