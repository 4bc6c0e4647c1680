"""A primitive against its vehicle's limits: roll it out exactly and check what it implies for the vehicle."""

from __future__ import annotations

import math

from numpy.typing import ArrayLike

from aeroprim.primitives._dmp import DMP
from aeroprim.primitives._rollout import Rollout
from aeroprim.systems import Feasibility, System, check_feasibility

__all__ = ["primitive_feasibility", "rollout_feasibility"]


def rollout_feasibility(
    rollout: Rollout,
    system: str | System,
    *,
    state_names: tuple[str, ...] = (),
    lateral_tolerance: float | None = None,
    roll_max: float = math.pi / 4,
) -> Feasibility:
    """Check one rollout against ``system``'s limits (see :func:`aeroprim.systems.check_feasibility`).

    Parameters
    ----------
    rollout : Rollout
        With velocities (and accelerations for the helicopter), shape (n_steps, n_dims) or a batch (the first).
    system : str or System
    state_names : tuple of str
        The primitive's dimension names.
    lateral_tolerance, roll_max
        See :func:`aeroprim.systems.limit_quantities`.

    Returns
    -------
    Feasibility
    """
    ro = rollout.single()
    assert ro.yd is not None, "the rollout needs velocities"
    return check_feasibility(system, ro.t, ro.y, ro.yd, ro.ydd, state_names=state_names,
                             lateral_tolerance=lateral_tolerance, roll_max=roll_max)


def primitive_feasibility(
    dmp: DMP,
    system: str | System,
    *,
    dt: float = 0.01,
    goal: ArrayLike | None = None,
    start: ArrayLike | None = None,
    duration: float | None = None,
    t_end: float | None = None,
    lateral_tolerance: float | None = None,
    roll_max: float = math.pi / 4,
) -> Feasibility:
    """Roll ``dmp`` out exactly as consumers do (from rest; optionally retargeted or retimed) and check it.

    Parameters
    ----------
    dmp : DMP
    system : str or System
        ``"uav2d"`` or ``"helicopter"``, or a model instance.
    dt : float
        Step of the check, s.
    goal, start : array_like, shape (n_dims,), optional
    duration, t_end : float, optional
        As for :meth:`DMP.rollout`.
    lateral_tolerance, roll_max
        See :func:`aeroprim.systems.limit_quantities`.

    Returns
    -------
    Feasibility
    """
    ro = dmp.rollout(dt, goal=goal, start=start, duration=duration, t_end=t_end)
    return rollout_feasibility(ro, system, state_names=dmp.state_names, lateral_tolerance=lateral_tolerance,
                               roll_max=roll_max)
