"""Jerk and snap of a DMP rollout in closed form, from its transformation system (no finite differences).

Differentiating the transformation system once and twice gives, for ``k >= 1``,

- ijspeert2013 (``tau z' = alpha_z (beta_z (g - y) - z) + f``, ``tau y' = z``):
  ``tau^2 y^(k+2) = -alpha_z beta_z y^(k) - alpha_z tau y^(k+1) + f^(k)``;
- perk2022 (``tau z' = alpha_z (beta_z (g - y) - z)``, ``tau y' = z + f``):
  ``tau^2 y^(k+2) = -alpha_z beta_z y^(k) - alpha_z tau y^(k+1) + alpha_z f^(k) + tau f^(k+1)``,

so jerk and snap follow from the exact ``y'``, ``y''`` and the time derivatives of the forcing term
``f = (sum_i psi_i w_i / sum_i psi_i) gate s``. Those are exact too: the phase and gate are closed-form
functions of time (their derivatives follow from the canonical system), ``psi_i = exp(q_i)`` with
``q_i = -h_i (x - c_i)^2``, whose derivatives relative to ``psi_i`` are the complete Bell polynomials of the
``q_i``'s derivatives, and the normalization by ``sum psi`` is differentiated by the quotient rule
(Leibniz's rule throughout).
"""

from __future__ import annotations

from dataclasses import dataclass
from math import comb

import numpy as np
from numpy.typing import ArrayLike, NDArray

from aeroprim.primitives._basis import basis_centres, normalized_basis, phase
from aeroprim.primitives._dmp import DMP
from aeroprim.primitives._params import DMPParams

__all__ = ["FlatRollout", "forcing_derivatives", "rollout_flat"]

FloatArray = NDArray[np.float64]
_ORDER = 3  # the highest derivative of the forcing term any formulation needs (perk2022's snap)


@dataclass(frozen=True, eq=False)
class FlatRollout:
    """A rollout with its derivatives up to the fourth.

    Attributes
    ----------
    t : ndarray, shape (n_steps,)
        s.
    y, yd, ydd, yddd, ydddd : ndarray, shape (n_steps, n_dims)
        Position, velocity, acceleration, jerk, snap (in the primitive's units per s^k).
    goal, start : ndarray, shape (n_dims,)
    state_names : tuple of str
    """

    t: FloatArray
    y: FloatArray
    yd: FloatArray
    ydd: FloatArray
    yddd: FloatArray
    ydddd: FloatArray
    goal: FloatArray
    start: FloatArray
    state_names: tuple[str, ...] = ()

    def derivative(self, k: int) -> FloatArray:
        """The ``k``-th time derivative, ``k`` in 0..4, shape (n_steps, n_dims)."""
        return (self.y, self.yd, self.ydd, self.yddd, self.ydddd)[k]


def _phase_jets(t: FloatArray, tau: float, params: DMPParams) -> tuple[list[FloatArray], list[FloatArray]]:
    """``[x, x', x'', x''']`` and the same of the gate, each shape (n,)."""
    a = params.phase_gain
    x, gate = phase(t, tau, params)
    if params.formulation == "ijspeert2013":
        xs = [x * (-a / tau) ** k for k in range(_ORDER + 1)]
        return xs, xs
    xs, vs = [x], [gate]
    vs.append(a * (a / 4.0 * (1.0 - x) - gate) / tau)
    xs.append(gate / tau)
    for k in range(1, _ORDER):
        xs.append(vs[k] / tau)
        vs.append(a * (-a / 4.0 * xs[k] - vs[k]) / tau)
    return xs, vs


def _basis_jets(xs: list[FloatArray], params: DMPParams) -> list[FloatArray]:
    """Normalized basis ``b_i = psi_i / sum psi`` and its time derivatives up to 3, each shape (n, n_basis)."""
    c, h = basis_centres(params)
    b = normalized_basis(xs[0], params)
    d = xs[0][:, None] - c[None, :]
    x1, x2, x3 = (xs[k][:, None] for k in (1, 2, 3))
    q1 = -2.0 * h * d * x1
    q2 = -2.0 * h * (x1 * x1 + d * x2)
    q3 = -2.0 * h * (3.0 * x1 * x2 + d * x3)
    # psi^(k) / psi: the complete Bell polynomials of q's derivatives; (sum psi)^(k) / sum psi (index 0 unused)
    r: list[FloatArray] = [np.ones_like(b), q1, q2 + q1 * q1, q3 + 3.0 * q1 * q2 + q1**3]
    m: list[FloatArray] = [np.ones((b.shape[0], 1))] + [np.sum(b * r[k], axis=1, keepdims=True) for k in (1, 2, 3)]
    jets = [b]
    for n in range(1, _ORDER + 1):
        bn = b * r[n]
        for k in range(1, n + 1):
            bn = bn - comb(n, k) * m[k] * jets[n - k]
        jets.append(bn)
    return jets


def forcing_derivatives(
    dmp: DMP, t: ArrayLike, *, goal: ArrayLike | None = None, start: ArrayLike | None = None,
    duration: float | None = None,
) -> list[FloatArray]:
    """The forcing term and its first three time derivatives, exactly.

    Parameters
    ----------
    dmp : DMP
    t : array_like, shape (n_steps,)
        Times from the start, s.
    goal, start : array_like, shape (n_dims,), optional
        For the spatial scale (default the primitive's own).
    duration : float, optional
        Temporal scaling (default the primitive's duration).

    Returns
    -------
    list of 4 ndarrays, shape (n_steps, n_dims)
        ``f, f', f'', f'''``.
    """
    tau = dmp.duration if duration is None else float(duration)
    tt = np.asarray(t, dtype=np.float64).reshape(-1)
    xs, gates = _phase_jets(tt, tau, dmp.params)
    bj = _basis_jets(xs, dmp.params)
    sw = dmp.weights * dmp.spatial_scale(start, goal)[:, None]  # (n_dims, n_basis)
    comb_ = [b @ sw.T for b in bj]  # (n, n_dims) each
    out: list[FloatArray] = []
    for n in range(_ORDER + 1):
        total = np.zeros_like(comb_[0])
        for k in range(n + 1):
            total += comb(n, k) * comb_[k] * gates[n - k][:, None]
        out.append(total)
    return out


def rollout_flat(
    dmp: DMP,
    dt: float = 0.01,
    *,
    t: ArrayLike | None = None,
    t_end: float | None = None,
    goal: ArrayLike | None = None,
    start: ArrayLike | None = None,
    start_velocity: ArrayLike | None = None,
    duration: float | None = None,
) -> FlatRollout:
    """Roll out exactly with jerk and snap.

    Parameters
    ----------
    dmp : DMP
    dt : float
        Step of the uniform grid, s (ignored when ``t`` is given).
    t : array_like, shape (n_steps,), optional
        Output times from 0, strictly increasing.
    t_end : float, optional
        End of the uniform grid, s (default the duration).
    goal, start, start_velocity : array_like, shape (n_dims,), optional
        Retarget the primitive, or start it moving.
    duration : float, optional
        Temporal scaling, s.

    Returns
    -------
    FlatRollout
        Arrays of shape (n_steps, n_dims).
    """
    ro = dmp.rollout(dt, t=t, t_end=t_end, goal=goal, start=start, start_velocity=start_velocity,
                     duration=duration)
    assert ro.yd is not None and ro.ydd is not None
    tau = dmp.duration if duration is None else float(duration)
    p = dmp.params
    az, bz = p.alpha_z, p.beta
    f = forcing_derivatives(dmp, ro.t, goal=ro.goal, start=ro.start, duration=tau)
    if p.formulation == "ijspeert2013":
        jerk = (-az * bz * ro.yd - az * tau * ro.ydd + f[1]) / tau**2
        snap = (-az * bz * ro.ydd - az * tau * jerk + f[2]) / tau**2
    else:
        jerk = (-az * bz * ro.yd - az * tau * ro.ydd + az * f[1] + tau * f[2]) / tau**2
        snap = (-az * bz * ro.ydd - az * tau * jerk + az * f[2] + tau * f[3]) / tau**2
    return FlatRollout(t=ro.t, y=np.asarray(ro.y), yd=np.asarray(ro.yd), ydd=np.asarray(ro.ydd), yddd=jerk,
                       ydddd=snap, goal=np.asarray(ro.goal), start=np.asarray(ro.start), state_names=dmp.state_names)
