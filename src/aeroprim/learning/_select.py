"""Which of a PI^2 run's parameter sets to keep: the cheapest noiseless one that the vehicle can fly.

PI^2 penalizes the vehicle's limits softly (:class:`~aeroprim.learning.ScaledEq47Cost`), so its last update may
lie slightly outside them although earlier ones did not. Every update's parameters and noiseless cost are in the
:class:`~aeroprim.learning.LearningResult`; :func:`best_feasible` checks them all against the vehicle (one batched
rollout) and returns the cheapest that is feasible.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from aeroprim._checks import check_positive
from aeroprim.learning._result import LearningResult
from aeroprim.learning._roller import LinearRoller
from aeroprim.primitives import DMP
from aeroprim.systems import limit_quantities

__all__ = ["Selection", "best_feasible"]


@dataclass(frozen=True, eq=False)
class Selection:
    """The parameter set chosen from a run.

    Attributes
    ----------
    dmp : DMP or None
        The primitive with those weights; None when no parameter set of the run is feasible.
    update : int or None
        Its index in ``LearningResult.weights`` (0: the starting weights; ``n_updates``: the final ones).
    cost : float
        Its noiseless cost (``LearningResult.curve[update]``; NaN when none is feasible).
    feasible : ndarray of bool, shape (n_updates + 1,)
        Which parameter sets are within the limits.
    """

    dmp: DMP | None
    update: int | None
    cost: float
    feasible: np.ndarray

    @property
    def is_final(self) -> bool:
        """The final parameters were chosen."""
        return self.update is not None and self.update == self.feasible.size - 1


def best_feasible(result: LearningResult, system: str, *, dt: float = 0.01) -> Selection:
    """The cheapest noiseless parameter set of ``result`` whose rollout is within ``system``'s limits.

    Parameters
    ----------
    result : LearningResult
    system : str
        ``"uav2d"`` or ``"helicopter"`` (:data:`aeroprim.systems.FEASIBILITY_SYSTEMS`).
    dt : float
        Step of the check, s (that of :func:`aeroprim.primitives.primitive_feasibility`).

    Returns
    -------
    Selection
        Ties in cost go to the later update.
    """
    dt = check_positive(dt, "dt")
    dmp = result.initial_dmp
    roller = LinearRoller.build(dmp, dt)
    traj = roller.roll(np.asarray(result.weights))  # (U + 1, n, D)
    assert traj.yd is not None
    ok = np.ones(result.weights.shape[0], dtype=bool)
    with np.errstate(all="ignore"):
        for _, values, lo, hi, _ in limit_quantities(system, traj.y, traj.yd, traj.ydd,
                                                     state_names=dmp.state_names):
            slack = 1e-9 * max(abs(lo), abs(hi), 1.0)  # as LimitCheck.violated
            ok &= np.all((values <= hi + slack) & (values >= lo - slack), axis=1)
    cost = np.where(ok & np.isfinite(result.curve), result.curve, np.inf)
    if not np.isfinite(cost).any():
        return Selection(dmp=None, update=None, cost=math.nan, feasible=ok)
    best = int(np.flatnonzero(cost == cost.min())[-1])
    return Selection(dmp=dmp.with_(weights=np.array(result.weights[best])), update=best, cost=float(cost[best]),
                     feasible=ok)
