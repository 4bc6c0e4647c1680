"""The arithmetic of one PI^2 update (Theodorou, Buchli & Schaal 2010; the paper's eqs. 19-24), vectorized.

These functions state the equations one by one; :func:`~aeroprim.learning.learn` runs the fused
:class:`~aeroprim.learning._kernel.UpdateKernel`, and ``tests/learning/test_pi2_kernel.py`` replays ``learn`` with
the functions here as its oracle. :func:`probabilities` (robust to non-finite costs), :func:`time_weights`,
:func:`gram` and :func:`projections` are shared by both: one implementation each.

With exploration ``eps_k`` (constant over a rollout, as in Schaal's reference code) and the basis vector ``g_i``
(eq. 20's ``g_t``: normalized activations times the gate) at step ``i``:

- cost-to-go ``S_ik = r_T,k + sum_{j>=i} q_jk + sum_{j>i} 0.5 (theta + M_j eps_k)^T R (theta + M_j eps_k) dt_j``
  (eq. 19), with ``M_j = g_j g_j^T / (g_j^T g_j)`` (eq. 20 for ``R = r I``, where ``R^-1`` cancels);
- ``P_ik = exp(-h (S_ik - min_k S_ik) / (max_k S_ik - min_k S_ik))`` normalized over ``k`` (eq. 21 with Schaal's
  automatic ``1 / lambda``);
- ``dtheta_i = sum_k P_ik M_i eps_k`` (eq. 22), averaged over time with ``(N - i) psi_j(t_i)`` (eq. 23).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from aeroprim._checks import check_array, check_positive
from aeroprim._errors import ShapeError

__all__ = ["control_costs", "cost_to_go", "gram", "pi2_update", "probabilities", "projections", "time_weights"]

FloatArray = NDArray[np.float64]


def cost_to_go(running: FloatArray, terminal: FloatArray, control: FloatArray | None = None) -> FloatArray:
    """Cost-to-go of every rollout from every step (eq. 19).

    Parameters
    ----------
    running : ndarray, shape (K, n)
        Immediate costs ``q_j``.
    terminal : ndarray, shape (K,)
    control : ndarray, shape (K, n), optional
        Control costs per step; step ``i`` itself is excluded from ``S_i`` (the sum in eq. 19 starts at ``i+1``).

    Returns
    -------
    ndarray, shape (K, n)
    """
    s = np.cumsum(running[:, ::-1], axis=1)[:, ::-1] + terminal[:, None]
    if control is not None:
        c = np.cumsum(control[:, ::-1], axis=1)[:, ::-1]
        s[:, :-1] += c[:, 1:]
    return np.asarray(s)


def probabilities(s: FloatArray, h: float = 10.0) -> FloatArray:
    """Probability of every rollout at every step from its cost-to-go (eq. 21, Schaal's scaling).

    Non-finite costs (a rollout that diverged) get probability 0. A step where all finite costs are equal gives
    them equal probability. Works for costs near the float limit (the range is taken in halves).

    Parameters
    ----------
    s : ndarray, shape (K, n)
    h : float
        Sharpness (10 in the reference code).

    Returns
    -------
    ndarray, shape (K, n)
        Each column sums to 1, or is all zero when no rollout has a finite cost at that step.
    """
    s = check_array(s, "s", ndim=2, finite=False)
    h = check_positive(h, "h")
    finite = np.isfinite(s)
    half = np.where(finite, 0.5 * s, 0.0)
    lo = np.where(finite, half, np.inf).min(axis=0)
    hi = np.where(finite, half, -np.inf).max(axis=0)
    span = hi - lo
    ok = np.isfinite(span) & (span > 0)
    with np.errstate(invalid="ignore", over="ignore"):
        z = np.where(ok[None, :], (half - lo[None, :]) / np.where(ok, span, 1.0)[None, :], 0.0)
    e = np.where(finite, np.exp(-h * z), 0.0)
    total = e.sum(axis=0)
    return np.asarray(e / np.where(total > 0, total, 1.0)[None, :])


def control_costs(theta: FloatArray, eps: FloatArray, g: FloatArray, weight: float,
                  step_weights: FloatArray) -> FloatArray:
    """``0.5 R ||theta + M_i eps_k||^2 dt_i`` summed over dimensions, shape (K, n).

    Parameters
    ----------
    theta : ndarray, shape (D, B)
    eps : ndarray, shape (K, D, B)
    g : ndarray, shape (n, B)
    weight : float
        ``R = weight * I``.
    step_weights : ndarray, shape (n,)
    """
    k = eps.shape[0]
    if weight == 0.0:
        return np.zeros((k, g.shape[0]))
    gg = gram(g)
    g_eps = projections(eps, g)  # (K, D, n)
    g_theta = theta @ g.T  # (D, n)
    quad = (theta * theta).sum() + (2.0 * g_theta[None] * g_eps + g_eps * g_eps).sum(axis=1) / gg[None, :]
    return np.asarray(0.5 * weight * quad * step_weights[None, :])


def time_weights(activations: FloatArray, weighting: bool = True) -> FloatArray:
    """Eq. 23's weights ``(N - i) psi_j(t_i)``, normalized over the steps ``i`` for each basis ``j``.

    Parameters
    ----------
    activations : ndarray, shape (n, B)
        ``psi_j(t_i)``.
    weighting : bool
        Include ``(N - i)``; False leaves ``psi_j(t_i)``.

    Returns
    -------
    ndarray, shape (n, B)
        Each column sums to 1.
    """
    n = activations.shape[0]
    w = activations * (np.arange(n, 0, -1, dtype=np.float64)[:, None] if weighting else 1.0)
    total = w.sum(axis=0)
    return np.asarray(w / np.where(total > 0, total, 1.0)[None, :])


def pi2_update(eps: FloatArray, p: FloatArray, g: FloatArray, weights: FloatArray) -> FloatArray:
    """The parameter update ``delta theta`` (eqs. 22-23).

    Parameters
    ----------
    eps : ndarray, shape (K, D, B)
        Exploration of each rollout relative to the current parameters.
    p : ndarray, shape (K, n)
        Probabilities (columns sum to 1).
    g : ndarray, shape (n, B)
        Basis vectors ``g_t``.
    weights : ndarray, shape (n, B)
        Time weights from :func:`time_weights`.

    Returns
    -------
    ndarray, shape (D, B)
    """
    k, _d, b = eps.shape
    if p.shape != (k, g.shape[0]) or g.shape[1] != b or weights.shape != g.shape:
        raise ShapeError(f"eps, p, g, weights: expected (K, D, B), (K, n), (n, B), (n, B), got {eps.shape}, "
                         f"{p.shape}, {g.shape}, {weights.shape}")
    g_eps = projections(eps, g)  # (K, D, n)
    a = np.einsum("kn,kdn->dn", p, g_eps) / gram(g)[None, :]  # (D, n): sum_k P g^T eps / g^T g
    return np.asarray(a @ (weights * g))


def gram(g: FloatArray) -> FloatArray:
    """``g_i^T g_i`` per step (n,) from the basis vectors (n, B), with a 1e-10 relative floor (no 0 / 0)."""
    gg = np.einsum("nb,nb->n", g, g)
    return np.asarray(gg + 1e-10 * max(float(gg.max(initial=0.0)), 1e-300))


def projections(eps: FloatArray, g: FloatArray) -> FloatArray:
    """``g_i^T eps_kd`` for every rollout, dimension and step: shape (K, D, n) from eps (K, D, B) and g (n, B)."""
    k, d, b = eps.shape
    return np.asarray((eps.reshape(k * d, b) @ g.T).reshape(k, d, g.shape[0]))
