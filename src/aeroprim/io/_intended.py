"""The goal a demonstration was meant to reach, as its file records it (MPC runs write it in their metadata)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from aeroprim.io._demonstration import Demonstration

__all__ = ["IntendedGoal", "intended_goal"]

#: Tolerance when the file records a goal but not its own tolerance, m (or rad).
DEFAULT_TOLERANCE = 1e-2


@dataclass(frozen=True, eq=False)
class IntendedGoal:
    """What a demonstration says about its goal.

    Attributes
    ----------
    goal : ndarray, shape (d,)
        The intended goal in the demonstration's units.
    miss : float
        ``||y[-1] - goal||``, how far the demonstration ended from it.
    tolerance : float
        The tolerance it was flown to (the MPC's ``goal_tolerance``).
    reached : bool
        The file says it reached the goal and ``miss <= tolerance``: the primitive should be aimed at ``goal``.
    """

    goal: np.ndarray
    miss: float
    tolerance: float
    reached: bool


def _float(value: Any) -> float | None:
    try:
        f = float(value)
    except (TypeError, ValueError):
        return None
    return f if math.isfinite(f) and f > 0 else None


def intended_goal(demo: Demonstration) -> IntendedGoal | None:
    """The intended goal recorded in ``demo``'s file metadata (``goal``, ``reached``, ``mpc.goal_tolerance``).

    Returns
    -------
    IntendedGoal or None
        None when the file records no goal of the demonstration's dimension (or not a numeric one).
    """
    meta = demo.metadata.get("file_metadata")
    if not isinstance(meta, dict) or "goal" not in meta:
        return None
    try:
        goal = np.asarray(meta["goal"], dtype=np.float64)
    except (TypeError, ValueError):
        return None
    if goal.shape != (demo.y.shape[1],) or not np.all(np.isfinite(goal)):
        return None
    mpc = meta.get("mpc")
    tol = _float(mpc.get("goal_tolerance")) if isinstance(mpc, dict) else None
    tol = tol or _float(meta.get("goal_tolerance")) or DEFAULT_TOLERANCE
    miss = float(np.linalg.norm(demo.y[-1] - goal))
    reached = meta.get("reached", True) is True and miss <= tol
    return IntendedGoal(goal=goal, miss=miss, tolerance=tol, reached=reached)
