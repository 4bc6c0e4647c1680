"""The one classical Runge-Kutta step of the package: batched over leading axes, stage times exact.

Layer: :mod:`aeroprim.systems` -- the lowest layer (with ``io`` and ``control``), so every integrator above it
(:func:`aeroprim.systems.simulate`, the batched closed loop of :mod:`aeroprim.learning`, the tube and Monte-Carlo
integrator of :mod:`aeroprim.analysis`) takes its steps from here.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

__all__ = ["TimeVectorField", "rk4_step"]

FloatArray = NDArray[np.float64]
#: ``f(t, x)``: a time (s) and states (..., n) -> derivatives (..., n).
TimeVectorField = Callable[[float, FloatArray], FloatArray]


def rk4_step(f: TimeVectorField, t0: float, t1: float, x: FloatArray) -> FloatArray:
    """One RK4 step of ``x' = f(t, x)`` from ``t0`` to ``t1``.

    The stage times are ``t0``, the midpoint ``(t0 + t1) / 2`` (twice) and ``t1`` itself, never ``t0 + h``
    accumulated: a vector field that ends at ``t1`` (a reference evaluated past its last sample returns zero
    velocity) is evaluated inside its domain.

    Parameters
    ----------
    f : callable
        ``f(t, x)``, vectorized: ``x`` of shape (..., n) -> (..., n).
    t0, t1 : float
        Start and end of the step, s (``t1 > t0`` is the caller's business).
    x : ndarray, shape (..., n)
        States at ``t0``; any leading (batch) axes.

    Returns
    -------
    ndarray, shape (..., n)
        States at ``t1`` (local error ``O(h^5)``, ``h = t1 - t0``).
    """
    h = t1 - t0
    t_mid = 0.5 * (t0 + t1)
    k1 = f(t0, x)
    k2 = f(t_mid, x + 0.5 * h * k1)
    k3 = f(t_mid, x + 0.5 * h * k2)
    k4 = f(t1, x + h * k3)
    return x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
