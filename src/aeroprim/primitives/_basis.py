"""Canonical system (phase) and Gaussian basis functions, both in closed form in time.

The phase of either formulation is an explicit function of ``t / tau``, so the forcing features at any time
(and at quadrature nodes inside a step) are evaluated without integrating anything.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from aeroprim._lru import ByteLRU
from aeroprim.primitives._params import DMPParams

__all__ = ["Features", "basis_centres", "features", "gaussian_activations", "normalized_basis", "phase"]

FloatArray = NDArray[np.float64]


def phase(t: FloatArray, tau: float, params: DMPParams) -> tuple[FloatArray, FloatArray]:
    """Phase ``x(t)`` and its gating signal at times ``t``.

    Parameters
    ----------
    t : ndarray, shape (...)
        Times from the start of the movement, s.
    tau : float
        Duration (temporal scale), s.

    Returns
    -------
    x : ndarray, shape (...)
        ``exp(-alpha_x t / tau)`` (ijspeert2013), or the critically damped phase rising from 0 to 1 (perk2022).
    gate : ndarray, shape (...)
        What multiplies the normalized basis combination: ``x`` (ijspeert2013) or the phase velocity
        ``v = tau x'`` (perk2022).
    """
    a = params.phase_gain
    s = np.asarray(t, dtype=np.float64) / tau
    if params.formulation == "ijspeert2013":
        x = np.exp(-a * s)
        return x, x
    lam = a / 2.0  # critically damped: tau^2 x'' = a (a/4 (1 - x)) - a tau x' has a double pole at -a/(2 tau)
    e = np.exp(-lam * s)
    x = 1.0 - (1.0 + lam * s) * e
    v = lam * lam * s * e  # v = tau dx/dt
    return x, v


def _phase_rate(t: FloatArray, tau: float, params: DMPParams) -> tuple[FloatArray, FloatArray]:
    """Time derivatives ``(dx/dt, dgate/dt)`` of :func:`phase`, for accelerations of the perk2022 form."""
    a = params.phase_gain
    s = np.asarray(t, dtype=np.float64) / tau
    if params.formulation == "ijspeert2013":
        dx = -a / tau * np.exp(-a * s)
        return dx, dx
    lam = a / 2.0
    e = np.exp(-lam * s)
    dx = lam * lam * s * e / tau
    dv = lam * lam * (1.0 - lam * s) * e / tau
    return dx, dv


_centres_cache: ByteLRU[tuple[FloatArray, FloatArray]] = ByteLRU(16 * 2**20, 256, lambda v: v[0].nbytes + v[1].nbytes)


def basis_centres(params: DMPParams) -> tuple[FloatArray, FloatArray]:
    """Centres ``c_i`` (in phase) spaced evenly in time over ``[0, tau]``, and widths ``h_i`` (cached, read-only).

    Returns
    -------
    centres, widths : ndarray, shape (n_basis,)
    """
    return _centres_cache.get(params, lambda: _centres(params))


def _centres(params: DMPParams) -> tuple[FloatArray, FloatArray]:
    n = params.n_basis
    times = np.linspace(0.0, 1.0, n) if n > 1 else np.array([0.5])
    c, _ = phase(times, 1.0, params)
    h = np.array([1.0]) if n == 1 else 1.0 / (params.overlap * np.abs(np.diff(c))) ** 2
    if n > 1:
        h = np.append(h, h[-1])
    c.setflags(write=False)
    h.setflags(write=False)
    return c, h


@dataclass(frozen=True)
class Features:
    """Forcing features at a set of times.

    Attributes
    ----------
    phase : ndarray, shape (n,)
    basis : ndarray, shape (n, n_basis)
        Normalized activations ``psi_i / sum_j psi_j``.
    values : ndarray, shape (n, n_basis)
        ``basis * gate``: the forcing term is ``values @ (s * w)``.
    rates : ndarray, shape (n, n_basis) or None
        Time derivative of ``values`` (only when asked for).
    """

    phase: FloatArray
    basis: FloatArray
    values: FloatArray
    rates: FloatArray | None


def gaussian_activations(x: FloatArray, params: DMPParams) -> FloatArray:
    """Raw activations ``psi_i(x) = exp(-h_i (x - c_i)^2)`` at phase values ``x``.

    Not normalized (PI^2's time weights, eq. 23, use these); :func:`normalized_basis` gives the partition of unity.

    Parameters
    ----------
    x : ndarray, shape (n,)
        Phase values.
    params : DMPParams

    Returns
    -------
    ndarray, shape (n, n_basis)
    """
    c, h = basis_centres(params)
    d = np.asarray(x, dtype=np.float64).reshape(-1)[:, None] - c[None, :]
    return np.asarray(np.exp(-h[None, :] * d * d))


def normalized_basis(x: FloatArray, params: DMPParams) -> FloatArray:
    """Normalized activations ``psi_i(x) / sum_j psi_j(x)`` at phase values ``x`` (shape (n,)) -> (n, n_basis).

    Exponents are floored at -200: that changes nothing (e^-100 below rounding relative to the largest
    activation), while exponentials that underflow gradually, and products of tiny activations that underflow
    to subnormals (in the fit's Gram matrix), are many times slower on x86. Rows whose largest exponent is
    below -100 (far from every centre) have it subtracted first, so they stay a partition of unity, not 0/0.

    Parameters
    ----------
    x : ndarray, shape (n,)
        Phase values.
    params : DMPParams
    """
    c, h = basis_centres(params)
    xs = np.asarray(x, dtype=np.float64).reshape(-1)
    e = xs[:, None] - c[None, :]  # in place from here on
    np.multiply(e, e, out=e)
    e *= -h[None, :]
    far = e.max(axis=1) < -100.0 if xs.size and (xs.min() < c.min() or xs.max() > c.max()) else None
    if far is not None and far.any():
        e[far] -= e[far].max(axis=1, keepdims=True)
    np.maximum(e, -200.0, out=e)
    np.exp(e, out=e)
    e /= e.sum(axis=1, keepdims=True)
    return e


def features(t: FloatArray, tau: float, params: DMPParams, *, rates: bool = False) -> Features:
    """Evaluate the forcing features at times ``t`` (shape (n,)) for duration ``tau``.

    Parameters
    ----------
    t : ndarray, shape (n,)
        Times from the start, s.
    tau : float
        Duration, s.
    params : DMPParams
    rates : bool
        Also compute the time derivative of the features (needed for perk2022 accelerations).
    """
    t = np.asarray(t, dtype=np.float64).reshape(-1)
    x, gate = phase(t, tau, params)
    basis = normalized_basis(x, params)
    values = basis * gate[:, None]
    drates: FloatArray | None = None
    if rates:
        c, h = basis_centres(params)
        d = x[:, None] - c[None, :]
        dx, dgate = _phase_rate(t, tau, params)
        dlog = (-2.0 * h[None, :] * d) * dx[:, None]  # d psi_i / dt / psi_i
        dbasis = basis * (dlog - (basis * dlog).sum(axis=1, keepdims=True))
        drates = dbasis * gate[:, None] + basis * dgate[:, None]
    return Features(phase=x, basis=basis, values=values, rates=drates)
