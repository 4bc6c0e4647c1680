"""One PI^2 update fused into a few matrix products (the arithmetic of :mod:`aeroprim.learning._pi2`, its oracle).

Everything that depends only on the grid and the basis (``g``, ``g^T g``, the time weights, the step weights) is
computed once; an update then costs a projection ``eps g^T``, two reductions and a product with ``W * g``.
Costs that are not finite, or so large that sums could overflow, take the robust path of :func:`robust_cost_to_go`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from aeroprim.learning._pi2 import cost_to_go, gram, probabilities, projections, time_weights

__all__ = ["UpdateKernel", "robust_cost_to_go"]

FloatArray = NDArray[np.float64]


def robust_cost_to_go(running: FloatArray, terminal: FloatArray,
                      control: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Cost-to-go (K, n) with failed rollouts (any non-finite cost) at +inf, and the total per rollout (K,).

    The costs are divided by their largest magnitude first (probabilities do not change under scaling), so that
    costs near the float limit never overflow in the sums.
    """
    ok = np.isfinite(running).all(axis=1) & np.isfinite(terminal) & np.isfinite(control).all(axis=1)
    if not ok.any():
        s = np.full(running.shape, np.inf)
        return s, s[:, 0].copy()
    peak = max(float(np.abs(running[ok]).max(initial=0.0)), float(np.abs(terminal[ok]).max(initial=0.0)),
               float(np.abs(control[ok]).max(initial=0.0)))
    scale = peak if peak > 0 else 1.0
    with np.errstate(all="ignore"):
        s = cost_to_go(np.where(ok[:, None], running / scale, 0.0), np.where(ok, terminal / scale, 0.0),
                       np.where(ok[:, None], control / scale, 0.0))
        total = s[:, 0] * scale
    s[~ok] = np.inf
    total[~ok] = np.inf
    return s, total


@dataclass(frozen=True, eq=False)
class UpdateKernel:
    """Precomputed pieces of the PI^2 update on one grid.

    Attributes
    ----------
    g : ndarray, shape (n, B)
        Basis vectors ``g_t`` (eq. 20).
    gg : ndarray, shape (n,)
        ``g^T g`` (with a 1e-10 relative floor).
    wg : ndarray, shape (n, B)
        Time weights (eq. 23) times ``g``.
    step_weights : ndarray, shape (n,)
    control_weight : float
        ``R``.
    h : float
    """

    g: FloatArray
    gg: FloatArray
    wg: FloatArray
    step_weights: FloatArray
    control_weight: float
    h: float

    @classmethod
    def build(cls, g: FloatArray, activations: FloatArray, step_weights: FloatArray, control_weight: float,
              h: float, time_weighting: bool = True) -> UpdateKernel:
        """From the basis vectors (n, B), the raw activations (n, B) and the step weights (n,)."""
        gg = gram(g)
        wg = time_weights(activations, time_weighting) * g
        return cls(g=g, gg=gg, wg=wg, step_weights=step_weights, control_weight=float(control_weight), h=float(h))

    def project(self, eps: FloatArray) -> FloatArray:
        """``g_i^T eps_kd`` for every rollout, dimension and step: shape (K, D, n) from eps (K, D, B)."""
        return projections(eps, self.g)

    def cost_to_go(self, theta: FloatArray, g_eps: FloatArray, running: FloatArray,
                   terminal: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Cost-to-go (K, n) including eq. 19's control cost, and the total per rollout (K,).

        Failed rollouts (non-finite costs) are at +inf.
        """
        r = self.control_weight
        with np.errstate(all="ignore"):
            q = running.copy()
            if r != 0.0:
                # 0.5 R ||theta + M eps||^2 dt = 0.5 R dt (||theta||^2 + g^T eps (2 g^T theta + g^T eps) / g^T g)
                g_theta2 = 2.0 * (theta @ self.g.T)  # (D, n)
                c = 0.5 * r * self.step_weights
                quad = np.einsum("kdn,kdn->kn", g_eps, g_eps + g_theta2[None])
                control = quad * (c / self.gg) + c * float((theta * theta).sum())
                q[:, :-1] += control[:, 1:]
            else:
                control = np.zeros_like(running)
            s = np.cumsum(q[:, ::-1], axis=1)[:, ::-1]
            s += terminal[:, None]
        if np.isfinite(s[:, 0]).all():  # an inf or NaN anywhere reaches S_0 through the sums
            return s, np.array(s[:, 0])
        return robust_cost_to_go(running, terminal, control)

    def probabilities(self, s: FloatArray) -> FloatArray:
        """Eq. 21 with Schaal's scaling (K, n); the robust :func:`~aeroprim.learning._pi2.probabilities` if needed."""
        lo = s.min(axis=0)
        span = s.max(axis=0) - lo
        if not np.isfinite(span).all():
            return probabilities(s, self.h)
        span[span == 0.0] = 1.0
        e = np.exp((s - lo) * (-self.h / span))
        return np.asarray(e / e.sum(axis=0))

    def update(self, g_eps: FloatArray, p: FloatArray) -> FloatArray:
        """``delta theta`` (D, B) from the projections (K, D, n) and the probabilities (K, n) (eqs. 22-23)."""
        a = np.einsum("kn,kdn->dn", p, g_eps) / self.gg  # (D, n)
        return np.asarray(a @ self.wg)
