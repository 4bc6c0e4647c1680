"""Closed-loop certificate and reachable tube of the Figure 4 flight (helicopter + feedback linearization).

The closed loop ``x' = f(x, sat(u(t, x)))`` is certified along the flown trajectory with a constant metric
(:func:`aeroprim.analysis.certify_closed_loop`); the reachable tube from a box of initial states around the
start (+-0.5 deg in the angles, +-1 deg/s in the rates) uses that metric (matrix-measure growth bound) and is
checked by Monte-Carlo simulation. Either may fail honestly (e.g. while the roll command saturates, the travel
loop is open and the closed loop is not contracting); the failure is then reported, not hidden.
"""

from __future__ import annotations

import logging
from typing import Any

import numpy as np

from aeroprim._errors import AeroprimError
from aeroprim.analysis import certify_closed_loop, reachable_tube, validate_tube
from aeroprim.control import HelicopterFeedbackLinearization
from aeroprim.experiments._figure4_helicopter import Figure4Result
from aeroprim.experiments.reproduce._settings import ReproduceSettings
from aeroprim.experiments.reproduce._types import CertificateEntry
from aeroprim.systems import Helicopter3DOF

__all__ = ["INITIAL_BOX_HALF_WIDTH", "helicopter_closed_loop_entries"]

logger = logging.getLogger(__name__)

#: Half-widths of the initial box around the start: (alpha, gamma, phi) 0.5 deg, their rates 1 deg/s.
INITIAL_BOX_HALF_WIDTH = np.radians([0.5, 0.5, 0.5, 1.0, 1.0, 1.0])


def helicopter_closed_loop_entries(
    result: Figure4Result, settings: ReproduceSettings, seed: int
) -> list[CertificateEntry]:
    """Certificate of the Figure 4 closed loop along its flight, and its reachable tube (or why there is none).

    Parameters
    ----------
    result : Figure4Result
    settings : ReproduceSettings
        ``tube_step`` (grid, s) and ``tube_samples`` (Monte-Carlo trajectories).
    seed : int

    Returns
    -------
    list of CertificateEntry
        ``kind="closed-loop"`` and ``kind="tube"``.
    """
    system = Helicopter3DOF()
    controller = HelicopterFeedbackLinearization()
    x0 = np.asarray(result.closed_loop.x[0], dtype=np.float64)
    t_end = float(result.reference.t[-1])
    grid = np.linspace(0.0, t_end, max(2, round(t_end / settings.tube_step) + 1))
    cl = certify_closed_loop(system, controller, result.reference, x0, grid)
    cert = cl.certificate
    jac = cl.field.jac(cl.x, grid)
    neutral = grid[np.max(np.linalg.eigvals(jac).real, axis=1) > -1e-6]
    summary: dict[str, Any] = dict(cert.summary())
    summary["overshoot"] = cert.overshoot
    summary["times_not_strictly_stable_s"] = (
        [float(neutral.min()), float(neutral.max())] if neutral.size else None
    )
    if cl.why_not:
        summary["why_not"] = cl.why_not
    name = "fig4/closed loop (helicopter + feedback linearization)"
    out = [CertificateEntry("fig4", name, "closed-loop", summary, certificate=cert)]
    lo, hi = x0 - INITIAL_BOX_HALF_WIDTH, x0 + INITIAL_BOX_HALF_WIDTH
    tube_summary: dict[str, Any] = {"initial_half_width_deg": np.degrees(INITIAL_BOX_HALF_WIDTH),
                                    "method": "matrix-measure", "t_end_s": t_end}
    tube = None
    try:
        tube = reachable_tube(cl.field.f, cl.field.jac, grid, lo, hi, method="matrix-measure",
                              metric=cert.metric, rng=seed)
        check = validate_tube(tube, cl.field.f, n_trajectories=settings.tube_samples, rng=seed + 1)
        tube_summary.update(computed=True, sound=check.sound, n_trajectories=check.n_trajectories,
                            n_outside=check.n_outside, median_tightness=check.median_tightness,
                            final_half_width_deg=np.degrees(tube.radius[-1]))
    except AeroprimError as exc:
        logger.info("figure 4 tube: %s", exc)
        tube_summary.update(computed=False, sound=None, reason=str(exc))
    out.append(CertificateEntry("fig4", "fig4/reachable tube of the closed loop", "tube", tube_summary, tube=tube))
    logger.info("figure 4 closed loop: contracting %s (rate %.3g), tube computed %s", cert.contracting, cert.rate,
                tube_summary["computed"])
    return out
