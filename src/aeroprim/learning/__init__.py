"""PI^2 reinforcement learning of DMP weights (the paper's eqs. 19-24) and cost functions of batched rollouts.

- :func:`learn`, :class:`PI2Settings`, :class:`LearningResult`: the learner and its protocol and outcome.
- :class:`Eq47Cost` (the paper's eq. 47), :class:`ViaPointCost`, :class:`CallableCost`: costs of
  :class:`Trajectories` batches, returning :class:`CostTerms`.
- the arithmetic of one update is fused in :mod:`aeroprim.learning._kernel`; the equation-by-equation
  reference functions (:mod:`aeroprim.learning._pi2`) are its test oracle.
- :class:`LinearRoller`: fused batched rollouts (y, yd, ydd of K weight sets in one product).
- :class:`ClosedLoopRollouts`: a ready-made batched ``closed_loop=`` hook (a vehicle model under a controller
  of :mod:`aeroprim.control`), returning :class:`ClosedLoopTrajectories`.
- :func:`best_feasible`: the cheapest parameter set of a run that a vehicle can fly.
"""

from __future__ import annotations

from aeroprim.learning._closed_loop_rollouts import ClosedLoopRollouts, ClosedLoopTrajectories
from aeroprim.learning._costs import CallableCost, Cost, CostTerms, Eq47Cost, ViaPointCost, as_cost, as_terms
from aeroprim.learning._learn import ClosedLoop, learn
from aeroprim.learning._quadrotor_cost import QuadrotorCost
from aeroprim.learning._result import LearningResult
from aeroprim.learning._roller import LinearRoller
from aeroprim.learning._scaled import ScaledEq47Cost, WithLimits
from aeroprim.learning._select import Selection, best_feasible
from aeroprim.learning._settings import ANNEALING, NOISE_REFERENCES, PI2Settings, noise_schedule
from aeroprim.systems import Trajectories  # the shared batched trajectory type, re-exported for costs

__all__ = [
    "ANNEALING",
    "NOISE_REFERENCES",
    "CallableCost",
    "ClosedLoop",
    "ClosedLoopRollouts",
    "ClosedLoopTrajectories",
    "Cost",
    "CostTerms",
    "Eq47Cost",
    "LearningResult",
    "LinearRoller",
    "PI2Settings",
    "QuadrotorCost",
    "ScaledEq47Cost",
    "Selection",
    "Trajectories",
    "ViaPointCost",
    "WithLimits",
    "as_cost",
    "as_terms",
    "best_feasible",
    "learn",
    "noise_schedule",
]
