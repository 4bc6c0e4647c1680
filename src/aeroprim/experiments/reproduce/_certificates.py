"""Contraction certificates of the primitives the pipeline flies (Appendix B) and of their combinations (B.4)."""

from __future__ import annotations

import logging
from collections.abc import Mapping, Sequence

import numpy as np
from numpy.typing import ArrayLike

from aeroprim.analysis import ContractionCertificate, certify_dmp, combine_certificates
from aeroprim.experiments._figure4_helicopter import Figure4Result
from aeroprim.experiments._figure8_combination import Figure8Result
from aeroprim.experiments._figure10_pi2_transfer import Figure10Result
from aeroprim.experiments.reproduce._steps import PipelineContext
from aeroprim.experiments.reproduce._tube import helicopter_closed_loop_entries
from aeroprim.experiments.reproduce._types import CertificateEntry, FigureOutcome, figure_result
from aeroprim.primitives import DMP

__all__ = ["certificate_entries", "primitive_certificates"]

logger = logging.getLogger(__name__)


def _entry(figure: str, name: str, kind: str, cert: ContractionCertificate) -> CertificateEntry:
    summary = dict(cert.summary())
    summary["overshoot"] = cert.overshoot
    return CertificateEntry(figure=figure, name=name, kind=kind, summary=summary, certificate=cert)


def primitive_certificates(
    figure: str, names: Sequence[str], dmps: Sequence[DMP], combined: DMP, alpha: ArrayLike
) -> list[CertificateEntry]:
    """Certificates of each primitive, of the combined primitive, and the B.4 combination rule.

    Parameters
    ----------
    figure : str
    names : sequence of str
        One per primitive in ``dmps``.
    dmps : sequence of DMP
        The primitives that were combined.
    combined : DMP
        Their parallel combination.
    alpha : array_like, shape (n_primitives,)
        The combination weights.

    Returns
    -------
    list of CertificateEntry
        ``kind="primitive"`` for each primitive and the combined one, ``kind="combination"`` for the rule
        (minimum rate in the common metric, the primitives retimed to the combination's duration as
        :func:`~aeroprim.primitives.combine_parallel` does), which must not exceed the combined primitive's rate.
    """
    certs = [certify_dmp(d) for d in dmps]
    out = [_entry(figure, f"{figure}/{n}", "primitive", c) for n, c in zip(names, certs, strict=True)]
    direct = certify_dmp(combined)
    out.append(_entry(figure, f"{figure}/combined", "primitive", direct))
    # B.4 needs one metric: the primitives as combined, i.e. retimed to the combination's duration
    same = [c if d.duration == combined.duration else certify_dmp(d.with_(duration=combined.duration))
            for d, c in zip(dmps, certs, strict=True)]
    rule = combine_certificates(same, [float(a) for a in np.asarray(alpha, dtype=np.float64).reshape(-1)])
    entry = _entry(figure, f"{figure}/combination rule (B.4)", "combination", rule)
    entry.summary["rate_of_combined_primitive"] = direct.rate
    entry.summary["rule_is_conservative"] = bool(rule.rate <= direct.rate + 1e-12)
    out.append(entry)
    return out


def certificate_entries(figures: Mapping[str, FigureOutcome], ctx: PipelineContext) -> list[CertificateEntry]:
    """Certificates of every flown primitive of the figures that ran, the Figure 4 closed loop and its tube."""
    out: list[CertificateEntry] = []
    if (r4 := figure_result(figures, "fig4", Figure4Result)) is not None:
        out.extend(primitive_certificates("fig4", ("pitch 13.7 deg", "pitch 20.3 deg"), r4.dmps, r4.combined,
                                          r4.alpha))
        out.extend(helicopter_closed_loop_entries(r4, ctx.settings, ctx.seed))
    if (r8 := figure_result(figures, "fig8", Figure8Result)) is not None:
        out.extend(primitive_certificates("fig8", ("to (1, 1, 0)", "to (1.5, 1.5, 0)"), r8.primitives,
                                          r8.combined, r8.alpha))
    if (r12 := figure_result(figures, "fig12", Figure10Result)) is not None:
        out.extend(primitive_certificates("fig12", ("learned to (1.5, 1.5)", "learned to (1, 1)"),
                                          [p.learned for p in r12.primitives], r12.from_learned.initial_dmp,
                                          r12.alpha))
    logger.info("%d certificates", len(out))
    return out
