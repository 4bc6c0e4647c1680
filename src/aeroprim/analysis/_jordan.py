"""The Jordan-form metric of Appendix B.3, computed stably from the real Schur form and a scaling.

A Jordan transform ``z = Theta x`` with ``Theta A Theta^-1 = Lambda`` (eq. A9) makes the generalized Jacobian
(block) diagonal. For a defective matrix (such as the critically damped DMP transformation system) the
Jordan form keeps ones above the diagonal and ``mu_2(Lambda) > max Re eig``; scaling the off-diagonal part
by ``1/s`` recovers ``max Re eig`` as ``s -> inf`` at the price of a condition number growing like ``s^(m-1)``.
A numerical Jordan form is ill-posed, so the same effect is obtained from the real Schur form
``A = Q T Q^T`` (T quasi-upper-triangular, orthogonal Q):

1. every 2x2 block ``[[a, b], [c, a]]`` (complex pair ``a +- i sqrt(-bc)``) is balanced by
   ``diag(1, sqrt(|c/b|))`` into ``[[a, w], [-w, a]]``, whose symmetric part is ``a I``;
2. block ``k`` is scaled by ``s^-k`` (``D = diag(s^-k)``), so every entry above the block diagonal in block
   row ``i`` and column ``j > i`` is multiplied by ``s^(i - j)``.

With ``Theta = D^-1 S^-1 Q^T``, ``Theta A Theta^-1 = D^-1 S^-1 T S D`` tends to a block-diagonal matrix whose
blocks have symmetric parts ``Re(lambda_k) I``, so ``mu_2 -> max Re eig(A)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike, NDArray

from aeroprim._checks import check_array, check_int, check_range
from aeroprim._errors import NotCertifiedError, ShapeError
from aeroprim.analysis._measures import matrix_measure

__all__ = ["JordanMetric", "jordan_metric"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class JordanMetric:
    """A scaled Schur/Jordan transform and what it certifies.

    Attributes
    ----------
    transform : ndarray, shape (n, n)
        ``Theta``; the metric is ``Theta^T Theta``.
    metric : ndarray, shape (n, n)
    scale : float
        The scaling ``s`` that was used.
    rate : float
        ``-mu_2(Theta A Theta^-1)`` for the matrix it was built from.
    limit_rate : float
        ``-max Re eig(A)``, approached as ``s -> inf``.
    condition_number : float
        ``cond(metric)``.
    """

    transform: FloatArray
    metric: FloatArray
    scale: float
    rate: float
    limit_rate: float
    condition_number: float


def _blocks(t: FloatArray, tol: float) -> list[tuple[int, int]]:
    n = t.shape[0]
    out: list[tuple[int, int]] = []
    i = 0
    while i < n:
        if i + 1 < n and abs(t[i + 1, i]) > tol:
            out.append((i, 2))
            i += 2
        else:
            out.append((i, 1))
            i += 1
    return out


def _split_spurious(t: FloatArray, q: FloatArray, tol: float) -> tuple[FloatArray, FloatArray]:
    """Undo 2x2 Schur blocks that rounding made from a defective real eigenvalue.

    LAPACK may return ``[[a, 4e-16], [-425, a]]`` for a double real eigenvalue with one Jordan block: a
    "complex pair" ``a +- i sqrt(|bc|)`` with an imaginary part at rounding level. Balancing it would scale by
    ``sqrt(|c/b|) ~ 1e9``. Swapping the two Schur vectors (an orthogonal permutation) puts the large entry
    above the diagonal and leaves a rounding-level entry below it, which is then treated as zero (the rate is
    always measured on the original matrix, so nothing is hidden).
    """
    t, q = t.copy(), q.copy()
    norm = max(1.0, float(np.max(np.abs(t))))
    for i, size in _blocks(t, tol):
        if size != 2:
            continue
        b, c = t[i, i + 1], t[i + 1, i]
        if np.sqrt(abs(b * c)) > 1e-7 * norm:
            continue  # a genuine complex pair
        if abs(c) > abs(b):
            perm = np.arange(t.shape[0])
            perm[[i, i + 1]] = perm[[i + 1, i]]
            t, q = t[np.ix_(perm, perm)], q[:, perm]
        t[i + 1, i] = 0.0
    return t, q


def _transform(a: FloatArray, scale: float) -> FloatArray:
    t, q = scipy.linalg.schur(a, output="real")
    n = a.shape[0]
    tol = 1e-12 * max(1.0, float(np.max(np.abs(t))))
    t, q = _split_spurious(t, q, tol)
    s_diag = np.ones(n)
    d_diag = np.ones(n)
    for k, (i, size) in enumerate(_blocks(t, tol)):
        if size == 2:
            b, c = t[i, i + 1], t[i + 1, i]
            s_diag[i + 1] = np.sqrt(abs(c / b)) if b != 0 else 1.0
        d_diag[i : i + size] = scale ** (-float(k))
    # Theta = D^-1 S^-1 Q^T
    return (1.0 / (d_diag * s_diag))[:, None] * q.T


def jordan_metric(
    a: ArrayLike,
    *,
    scale: float | None = None,
    target_fraction: float = 0.99,
    max_scale: float = 1.0e8,
    max_doublings: int = 60,
) -> JordanMetric:
    """The (scaled) Jordan-form metric of Appendix B.3 for one Hurwitz matrix.

    Parameters
    ----------
    a : array_like, shape (n, n)
        A linearization (e.g. a Jacobian at an equilibrium); must be Hurwitz.
    scale : float, optional
        The scaling ``s >= 1``. If omitted, ``s`` is doubled from 1 until the rate reaches
        ``target_fraction * (-max Re eig)`` or ``max_scale`` is exceeded.
    target_fraction : float
        In (0, 1]; only used when ``scale`` is omitted.
    max_scale : float
    max_doublings : int

    Returns
    -------
    JordanMetric

    Raises
    ------
    NotCertifiedError
        If ``A`` is not Hurwitz (no metric can make it contract).
    """
    arr = check_array(a, "a", ndim=2)
    if arr.shape[0] != arr.shape[1]:
        raise ShapeError(f"a: expected a square matrix, got {arr.shape}")
    frac = check_range(target_fraction, "target_fraction", 0.0, 1.0, inclusive=True)
    max_scale = check_range(max_scale, "max_scale", 1.0, None)
    max_doublings = check_int(max_doublings, "max_doublings", minimum=0)
    limit = float(-np.max(np.linalg.eigvals(arr).real))
    if limit <= 0:
        raise NotCertifiedError(
            f"a: expected a Hurwitz matrix (every eigenvalue with negative real part) for a Jordan metric, "
            f"got max Re eig = {-limit:.6g}"
        )

    def rate_of(s: float) -> tuple[FloatArray, float]:
        theta = _transform(arr, s)
        return theta, float(-matrix_measure(arr, 2, transform=theta))

    if scale is not None:
        s = check_range(scale, "scale", 1.0, None)
        theta, rate = rate_of(s)
    else:
        s = 1.0
        theta, rate = rate_of(s)
        for _ in range(max_doublings):
            if rate >= frac * limit or 2.0 * s > max_scale:
                break
            s *= 2.0
            theta, rate = rate_of(s)
    metric = theta.T @ theta
    return JordanMetric(
        transform=theta,
        metric=metric,
        scale=s,
        rate=rate,
        limit_rate=limit,
        condition_number=float(np.linalg.cond(metric)),
    )
