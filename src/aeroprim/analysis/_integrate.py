"""A vectorized fixed-step RK4 for ``x' = f(x, t) + w`` on a time grid, for tubes and Monte-Carlo checks.

The steps are :func:`aeroprim.systems.rk4_step` (the package's one RK4); this module adds the grid, the
substeps, the held disturbance and the divergence check.

``f(x, t)`` takes states of shape (..., n) and a float time; ``w`` is a disturbance held constant on every
interval of the grid (zero-order hold), shape (..., n) or (..., N-1, n).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from aeroprim._checks import check_array, check_increasing, check_int
from aeroprim._errors import DivergenceError, ShapeError
from aeroprim.systems import rk4_step

__all__ = ["VectorField", "simulate_batch"]

FloatArray = NDArray[np.float64]
#: ``f(x, t)``: states (..., n) and a time (s) -> derivatives (..., n).
VectorField = Callable[[FloatArray, float], ArrayLike]


def simulate_batch(
    f: VectorField,
    t: ArrayLike,
    x0: ArrayLike,
    *,
    w: ArrayLike | None = None,
    substeps: int = 4,
) -> FloatArray:
    """Integrate ``x' = f(x, t) + w`` from ``x0`` over the grid ``t`` with RK4.

    Parameters
    ----------
    f : callable
        Vectorized vector field ``f(x, t)``, ``x`` (..., n) -> (..., n).
    t : array_like, shape (N,)
    x0 : array_like, shape (..., n)
    w : array_like, shape (..., n) or (..., N-1, n), optional
        Disturbance, constant on each interval.
    substeps : int
        RK4 steps per grid interval.

    Returns
    -------
    ndarray, shape (..., N, n)

    Raises
    ------
    DivergenceError
        When a state leaves the finite numbers.
    """
    tt = check_increasing(t, "t", min_size=2)
    x = check_array(x0, "x0", ndim=None).copy()
    if x.ndim == 0:
        raise ShapeError(f"x0: expected shape (..., n), got {x.shape}")
    substeps = check_int(substeps, "substeps", minimum=1)
    n_int = tt.size - 1
    w_arr: FloatArray | None = None
    if w is not None:
        w_arr = check_array(w, "w", ndim=None)
        if w_arr.shape[-1] != x.shape[-1]:
            raise ShapeError(f"w: expected last axis {x.shape[-1]}, got shape {w_arr.shape}")
        per_step = w_arr.ndim == x.ndim + 1
        if per_step and w_arr.shape[-2] != n_int:
            raise ShapeError(f"w: expected {n_int} rows (one per interval), got shape {w_arr.shape}")
        if not per_step:
            w_arr = np.broadcast_to(w_arr[..., None, :], (*w_arr.shape[:-1], n_int, w_arr.shape[-1]))
    out = np.empty((*x.shape[:-1], tt.size, x.shape[-1]))
    out[..., 0, :] = x
    for k in range(n_int):
        # stage times from the grid itself, never accumulated: the last stage is exactly t[k + 1] (a
        # reference evaluated past its end, at t[-1] + 2e-15, returns zero velocity and acceleration)
        sub = np.linspace(tt[k], tt[k + 1], substeps + 1)
        wk = 0.0 if w_arr is None else w_arr[..., k, :]

        def field(s: float, xs: FloatArray, wk: FloatArray | float = wk) -> FloatArray:
            return np.asarray(f(xs, s)) + wk

        for j in range(substeps):
            x = rk4_step(field, float(sub[j]), float(sub[j + 1]), x)
        if not np.all(np.isfinite(x)):
            raise DivergenceError("simulate_batch: state left the finite numbers", time=float(tt[k + 1]))
        out[..., k + 1, :] = x
    return out
