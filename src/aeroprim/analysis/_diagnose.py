"""Where and why a closed loop is not certified along its trajectory: times, saturation, the spectrum.

Given the nominal closed-loop trajectory and the certificate's metric, :func:`diagnose_closed_loop` finds the
times at which the measure ``mu(Theta J Theta^-1)`` is not negative, which inputs are clipped to which limit
there (a saturated input is constant, so its feedback is cut and the loop is partly open), and whether the
Jacobian itself has an eigenvalue with non-negative real part there (then no constant metric can certify
those times). It returns a sentence for people and the arrays behind it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from aeroprim.analysis._contraction_certificate import ContractionCertificate
from aeroprim.analysis._measures import matrix_measure

__all__ = ["ClosedLoopDiagnosis", "diagnose_closed_loop"]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]


@dataclass(frozen=True, eq=False)
class ClosedLoopDiagnosis:
    """What limits a closed-loop certificate along its trajectory.

    Attributes
    ----------
    mu : ndarray, shape (N,)
        ``mu_2(Theta J(x_k, t_k) Theta^-1)`` at the samples (1/s).
    spectral_abscissa : ndarray, shape (N,)
        ``max Re eig J(x_k, t_k)`` (1/s).
    saturated : ndarray of bool, shape (N, m)
        Input ``j`` clipped at sample ``k``.
    at_upper : ndarray of bool, shape (N, m)
        Clipped at its upper (True) or lower (False) limit, where ``saturated``.
    why_not : str
        Empty when the certificate is contracting, else where and why not.
    """

    mu: FloatArray
    spectral_abscissa: FloatArray
    saturated: BoolArray
    at_upper: BoolArray
    why_not: str


def _spans(t: FloatArray, mask: BoolArray) -> str:
    """``"[0.4, 0.7] s"`` style list of the time intervals where ``mask`` holds (at most three)."""
    if not np.any(mask):
        return ""
    idx = np.flatnonzero(mask)
    breaks = np.flatnonzero(np.diff(idx) > 1)
    starts = np.concatenate([[idx[0]], idx[breaks + 1]])
    ends = np.concatenate([idx[breaks], [idx[-1]]])
    parts = [f"[{t[a]:.3g}, {t[b]:.3g}]" if b > a else f"{{{t[a]:.3g}}}" for a, b in zip(starts, ends, strict=True)]
    more = f" and {len(parts) - 3} more" if len(parts) > 3 else ""
    return ", ".join(parts[:3]) + more + " s"


def diagnose_closed_loop(
    field: Any, t: FloatArray, x: FloatArray, certificate: ContractionCertificate, *, jac: Any = None
) -> ClosedLoopDiagnosis:
    """Diagnose a closed-loop certificate along its nominal trajectory.

    Parameters
    ----------
    field : ClosedLoopField
        The closed loop (its plant's input limits and names are used).
    t : ndarray, shape (N,)
    x : ndarray, shape (N, n)
        Nominal plant trajectory.
    certificate : ContractionCertificate
        Its certificate along ``(t, x)``.
    jac : callable, optional
        The Jacobian the certificate measured (``jac(x, t)``; e.g. a generalized Jacobian in other
        coordinates); default ``field.jac``.

    Returns
    -------
    ClosedLoopDiagnosis
    """
    tt = np.asarray(t, dtype=np.float64)
    xx = np.asarray(x, dtype=np.float64)
    jacs = (field.jac if jac is None else jac)(xx, tt)
    mu = np.asarray(matrix_measure(jacs, 2, transform=certificate.transform), dtype=np.float64).reshape(-1)
    spec = np.max(np.linalg.eigvals(jacs).real, axis=-1)
    plant = field.plant
    lower, upper = np.asarray(plant.input_lower, float), np.asarray(plant.input_upper, float)
    raw = np.stack([np.asarray(field.policy(float(tk), xk), dtype=np.float64) for tk, xk in zip(tt, xx, strict=True)])
    slack = 1e-9 * (1.0 + np.abs(np.where(np.isfinite(upper), upper, 0.0)))
    hi, lo = raw > upper + slack, raw < lower - slack
    saturated, at_upper = hi | lo, hi
    if certificate.contracting:
        return ClosedLoopDiagnosis(mu=mu, spectral_abscissa=spec, saturated=saturated, at_upper=at_upper, why_not="")
    names = tuple(getattr(plant, "input_names", ())) or tuple(f"u{j}" for j in range(raw.shape[1]))
    units = tuple(getattr(plant, "input_units", ())) or ("",) * raw.shape[1]
    bad = mu >= 0.0
    parts: list[str] = []
    if np.any(bad):
        k = int(np.argmax(mu))
        parts.append(f"mu in the metric >= 0 on t in {_spans(tt, bad)} (worst {mu[k]:.3g} 1/s at t = {tt[k]:.3g} s)")
    else:
        parts.append(
            f"every sample contracts (sampled rate {certificate.sampled_rate:.3g} 1/s) but the bound between "
            f"samples ({certificate.interpolation_bound:.3g} 1/s) exceeds it: use a finer time grid"
        )
    where = bad if np.any(bad) else np.ones_like(bad)
    for j, name in enumerate(names):
        for side, mask, limits in (("upper", hi[:, j], upper), ("lower", lo[:, j], lower)):
            overlap = mask & where
            if np.any(overlap):
                parts.append(
                    f"input {name} saturated at its {side} limit {limits[j]:.4g} {units[j]} on t in "
                    f"{_spans(tt, mask)} (its feedback is cut there)"
                )
    unstable = spec >= -1e-9
    if np.any(unstable & where):
        parts.append(
            f"the Jacobian has an eigenvalue with Re >= 0 on t in {_spans(tt, unstable)} "
            "(no constant metric can certify these times)"
        )
    why = "not contracting: " + "; ".join(parts)
    return ClosedLoopDiagnosis(mu=mu, spectral_abscissa=spec, saturated=saturated, at_upper=at_upper, why_not=why)
