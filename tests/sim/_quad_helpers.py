"""A smooth 4-D (x, y, z, yaw) demonstration and its primitive, shared by the sim tests."""

from __future__ import annotations

import numpy as np

from aeroprim.primitives import DMP, DMPParams, fit_dmp


def quad_dmp(dist=(1.0, 0.5, 0.5), yaw=0.5, duration=4.0, n_basis=20) -> DMP:
    """A minimum-jerk move by ``dist`` (m) from (0, 0, 1) and ``yaw`` (rad) in ``duration`` s, imitated."""
    t = np.linspace(0.0, duration, 401)
    s = (t / duration) ** 3 * (10 - 15 * (t / duration) + 6 * (t / duration) ** 2)
    y = np.stack([dist[0] * s, dist[1] * s, 1.0 + dist[2] * s, yaw * s], axis=1)
    return fit_dmp(t, y, params=DMPParams(n_basis=n_basis), state_names=("x", "y", "z", "yaw"),
                   units=("m", "m", "m", "rad")).dmp
