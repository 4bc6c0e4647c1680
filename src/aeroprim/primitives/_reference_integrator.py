"""A high-accuracy reference integration of the full DMP (phase included), for checking the exact rollout."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.integrate import solve_ivp

from aeroprim._checks import check_array, check_increasing, check_positive
from aeroprim._errors import DivergenceError
from aeroprim.primitives._basis import normalized_basis
from aeroprim.primitives._dmp import DMP

__all__ = ["integrate_reference"]

FloatArray = NDArray[np.float64]


def integrate_reference(
    dmp: DMP,
    t: ArrayLike,
    *,
    goal: ArrayLike | None = None,
    start: ArrayLike | None = None,
    start_velocity: ArrayLike | None = None,
    duration: float | None = None,
    rtol: float = 1e-10,
    atol: float = 1e-12,
    method: str = "DOP853",
) -> tuple[FloatArray, FloatArray]:
    """Integrate the DMP's differential equations, canonical system included, with ``solve_ivp``.

    Parameters
    ----------
    t : array_like, shape (n,)
        Output times from 0, strictly increasing.

    Returns
    -------
    y, yd : ndarray, shape (n, n_dims)
    """
    tt = check_increasing(t, "t")
    tau = dmp.duration if duration is None else check_positive(duration, "duration")
    p = dmp.params
    d = dmp.n_dims
    g = dmp.goal if goal is None else check_array(goal, "goal", shape=(d,))
    y0 = dmp.start if start is None else check_array(start, "start", shape=(d,))
    v0 = np.zeros(d) if start_velocity is None else check_array(start_velocity, "start_velocity", shape=(d,))
    w = dmp.weights * dmp.spatial_scale(y0, g)[:, None]
    az, bz, ax = p.alpha_z, p.beta, p.phase_gain
    first_order = p.formulation == "ijspeert2013"

    def rhs(_t: float, s: FloatArray) -> FloatArray:
        y, z = s[:d], s[d:2 * d]
        if first_order:
            x = s[2 * d]
            f = normalized_basis(np.array([x]), p)[0] @ w.T * x
            return np.concatenate([z / tau, (az * (bz * (g - y) - z) + f) / tau, [-ax * x / tau]])
        x, v = s[2 * d], s[2 * d + 1]
        f = normalized_basis(np.array([x]), p)[0] @ w.T * v
        return np.concatenate([(z + f) / tau, az * (bz * (g - y) - z) / tau,
                               [v / tau, ax * (ax / 4.0 * (1.0 - x) - v) / tau]])

    phase0 = [1.0] if first_order else [0.0, 0.0]
    s0 = np.concatenate([y0, v0 * tau, phase0])
    sol = solve_ivp(rhs, (0.0, float(tt[-1])), s0, t_eval=tt, rtol=rtol, atol=atol, method=method)
    if not sol.success or not np.all(np.isfinite(sol.y)):
        raise DivergenceError(f"reference integration failed: {sol.message}")
    states = sol.y.T
    y, z = states[:, :d], states[:, d:2 * d]
    if first_order:
        yd = z / tau
    else:
        x, v = states[:, 2 * d], states[:, 2 * d + 1]
        yd = (z + (normalized_basis(x, p) @ w.T) * v[:, None]) / tau
    return y, yd
