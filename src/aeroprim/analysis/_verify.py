"""Independent re-verification of a certificate's metric and rate.

A certificate is only as good as its floating-point numbers. :func:`verify_metric` re-checks a metric ``M``
found by any method (Jordan chain, Schur, SDP) against the Jacobians it claims to certify, without using the
transform ``Theta`` the method returned:

* the conditioning: ``cond(M) <= MAX_CONDITION`` (1e8). Beyond it, distances measured in ``M`` and
  Euclidean distances differ by ``sqrt(cond M) > 1e4`` and rounding in ``Theta A Theta^-1`` can be as
  large as the rate itself;
* the rate, from the symmetric generalized eigenproblem ``(A^T M + M A) v = 2 mu M v``: with
  ``M = U diag(w) U^T`` (a symmetric eigendecomposition) and ``W = M^-1/2 = U diag(w^-1/2) U^T``, the measure
  ``mu_{2,M}(A) = lambda_max(W sym(M A) W)``. It must agree with the reported sampled rate to
  ``RATE_RTOL`` (1e-6, relative);
* a rounding margin ``64 n eps cond(M) max_k ||A_k||_2`` (a backward-error bound on both computations, with
  a safety factor); a contracting certificate must keep ``rate > margin``.

Only a certificate that passes all three may be called rigorous.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from aeroprim._checks import check_array
from aeroprim._errors import ShapeError

__all__ = ["MAX_CONDITION", "RATE_RTOL", "MetricVerification", "verify_metric"]

FloatArray = NDArray[np.float64]

#: Largest ``cond(M)`` a rigorous certificate may have.
MAX_CONDITION = 1.0e8
#: Relative agreement required between the reported and the re-verified rate.
RATE_RTOL = 1.0e-6


@dataclass(frozen=True)
class MetricVerification:
    """Outcome of :func:`verify_metric`.

    Attributes
    ----------
    rate : float
        ``-max_k mu_{2,M}(A_k)`` from the generalized symmetric eigenproblem (1/s).
    reported_rate : float
        The rate it was compared with.
    condition_number : float
        ``cond(M)`` from the eigenvalues of ``M``.
    rounding_margin : float
        Bound on the rounding error of either rate (1/s).
    well_conditioned : bool
        ``condition_number <= MAX_CONDITION``.
    agrees : bool
        ``|rate - reported_rate| <= RATE_RTOL * scale`` with ``scale = max(|reported_rate|, 1e-6 max ||A_k||)``.
    reason : str
        Empty when :attr:`passed`, else why not.
    """

    rate: float
    reported_rate: float
    condition_number: float
    rounding_margin: float
    well_conditioned: bool
    agrees: bool
    reason: str

    @property
    def passed(self) -> bool:
        """True when the metric is well conditioned, the rates agree and rounding cannot flip the sign."""
        return not self.reason


def verify_metric(jacobians: ArrayLike, metric: ArrayLike, reported_rate: float) -> MetricVerification:
    """Re-verify ``reported_rate`` for ``metric`` on ``jacobians`` (independently of any transform).

    Parameters
    ----------
    jacobians : array_like, shape (K, n, n) or (n, n)
    metric : array_like, shape (n, n)
        Symmetric positive definite ``M``.
    reported_rate : float
        The rate a method reported at these Jacobians (``-max_k mu(Theta A_k Theta^-1)``).

    Returns
    -------
    MetricVerification
    """
    jacs = check_array(jacobians, "jacobians", ndim=None)
    if jacs.ndim == 2:
        jacs = jacs[None]
    m = check_array(metric, "metric", ndim=2)
    n = m.shape[0]
    if jacs.ndim != 3 or jacs.shape[1:] != (n, n) or m.shape != (n, n):
        raise ShapeError(f"jacobians, metric: expected (K, {n}, {n}) and ({n}, {n}), got {jacs.shape} and {m.shape}")
    sym_m = 0.5 * (m + m.T)
    w, u = np.linalg.eigh(sym_m)
    reported = float(reported_rate)
    if not np.all(np.isfinite(w)) or float(w[0]) <= 0.0:
        return MetricVerification(
            rate=-np.inf,
            reported_rate=reported,
            condition_number=np.inf,
            rounding_margin=np.inf,
            well_conditioned=False,
            agrees=False,
            reason=f"metric is not positive definite (smallest eigenvalue {float(w[0]):.3g})",
        )
    cond = float(w[-1] / w[0])
    inv_sqrt = (u / np.sqrt(w)) @ u.T
    ma = sym_m @ jacs
    sym = 0.5 * (ma + np.swapaxes(ma, -1, -2))
    mu = np.linalg.eigvalsh(inv_sqrt @ sym @ inv_sqrt)[..., -1]
    rate = float(-np.max(mu))
    a_norm = float(np.max(np.linalg.norm(jacs, ord=2, axis=(-2, -1))))
    margin = 64.0 * n * float(np.finfo(np.float64).eps) * cond * max(a_norm, 1e-300)
    scale = max(abs(reported), 1e-6 * a_norm, 1e-300)
    well = cond <= MAX_CONDITION
    agrees = abs(rate - reported) <= RATE_RTOL * scale
    reasons = []
    if not well:
        reasons.append(f"cond(M) = {cond:.3g} exceeds {MAX_CONDITION:.0e}")
    if not agrees:
        reasons.append(f"re-verified rate {rate:.9g} differs from the reported {reported:.9g}")
    if reported > 0.0 and min(rate, reported) <= margin:
        reasons.append(f"rate {min(rate, reported):.3g} within the rounding margin {margin:.3g}")
    return MetricVerification(
        rate=rate,
        reported_rate=reported,
        condition_number=cond,
        rounding_margin=margin,
        well_conditioned=well,
        agrees=agrees,
        reason="; ".join(reasons),
    )
