"""A synthetic demonstration: a kinematically feasible 2D-UAV (unicycle, eq. 34) path between two poses.

Fast and exact (closed form), for tests, benchmarks and the synthetic source of the PI^2 and combination
scenarios when the MPC demonstrations (:func:`aeroprim.experiments.uav_demonstrations`) are not wanted.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["synthetic_unicycle_demo"]

FloatArray = NDArray[np.float64]


def synthetic_unicycle_demo(goal: tuple[float, float, float], duration: float = 6.0,
                            n: int = 121) -> tuple[FloatArray, FloatArray]:
    """A kinematically feasible unicycle path from the origin to ``(gx, gy, 0)``, heading 0 at both ends.

    ``x = gx m(t / T)`` with the minimum-jerk profile ``m``, ``y = gy (3 u^2 - 2 u^3)`` with ``u = x / gx``, and
    ``beta = atan2(y', x')`` (so ``v = |(x', y')|`` and ``w = beta'`` drive eq. 34 along it exactly).

    Parameters
    ----------
    goal : (float, float, float)
        ``(gx, gy, beta)``; the path ends there with heading 0.
    duration : float
        s.
    n : int
        Number of samples.

    Returns
    -------
    t : ndarray, shape (n,)
    states : ndarray, shape (n, 3)
    """
    gx, gy = float(goal[0]), float(goal[1])
    t = np.linspace(0.0, duration, n)
    s = t / duration
    m = 10 * s**3 - 15 * s**4 + 6 * s**5
    x, y = gx * m, gy * (3 * m**2 - 2 * m**3)
    # (x', y') = m' (gx, gy (6 m - 6 m^2)) with m' >= 0: the heading does not depend on m'
    beta = np.arctan2(gy * (6 * m - 6 * m**2), np.full_like(m, gx))
    return t, np.c_[x, y, beta]
