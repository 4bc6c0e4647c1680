"""Quadrotor maneuvers for a library: RotorPy minimum-snap demonstrations to many goals, imitated by DMPs.

:func:`minsnap_primitives` flies nothing: it plans one minimum-snap trajectory per goal (RotorPy's
``MinSnap``, :func:`aeroprim.io.minsnap_demonstrations`) and fits a 4-D (x, y, z, yaw) primitive to each;
:func:`store_quadrotor_primitives` puts them in a maneuver library (system ``"quadrotor"``) so that
:func:`aeroprim.library.synthesize` combines them to goals in between (hull over x, y, z: :data:`HULL_DIMS`;
the yaw is reached by the combination's goal change).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from aeroprim.io import minsnap_demonstrations
from aeroprim.primitives import DMPParams, FitResult, fit_dmp

__all__ = ["HULL_DIMS", "minsnap_primitives", "store_quadrotor_primitives"]

#: Dimensions of a quadrotor primitive whose hull synthesis tests (x, y, z; not yaw).
HULL_DIMS: tuple[int, ...] = (0, 1, 2)


def minsnap_primitives(
    start: ArrayLike, goals: ArrayLike, *, v_avg: float = 1.0, n_basis: int = 30, dt: float = 0.01,
    duration: float | None = None,
) -> list[FitResult]:
    """One imitated minimum-snap maneuver per goal.

    Parameters
    ----------
    start : array_like, shape (4,)
        x, y, z (m), yaw (rad).
    goals : array_like, shape (n_goals, 4)
    v_avg : float
        Average speed of the planner, m/s.
    n_basis : int
        Basis functions per primitive.
    dt : float
        Sample step of the demonstrations, s.
    duration : float, optional
        Retime every primitive to this duration, s (so that they combine without temporal scaling).

    Returns
    -------
    list of FitResult
        Their ``dmp`` over (x, y, z, yaw) with units (m, m, m, rad).
    """
    params = DMPParams(n_basis=n_basis)
    fits = []
    for demo in minsnap_demonstrations(start, goals, v_avg=v_avg, dt=dt):
        fit = fit_dmp(demo.t, demo.y, demo.yd, demo.ydd, params=params, state_names=demo.state_names,
                      units=demo.units)
        if duration is not None:
            from dataclasses import replace

            fit = replace(fit, dmp=fit.dmp.with_(duration=float(duration)))
        fits.append(fit)
    return fits


def store_quadrotor_primitives(library: Any, fits: Sequence[FitResult], names: Sequence[str]) -> None:
    """Add fitted quadrotor primitives to a maneuver library (system ``"quadrotor"``).

    Parameters
    ----------
    library : aeroprim.library.Library
        Open for writing.
    fits : sequence of FitResult
        From :func:`minsnap_primitives`.
    names : sequence of str
        One per fit.
    """
    for name, fit in zip(names, fits, strict=True):
        provenance = {"source": "rotorpy.MinSnap", "frame": "ENU (RotorPy world)",
                      "imitation": {"rmse": np.asarray(fit.rmse).tolist() if fit.rmse is not None else None}}
        library.add(name, fit.dmp, system="quadrotor", provenance=provenance)
