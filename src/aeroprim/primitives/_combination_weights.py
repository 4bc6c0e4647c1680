"""Offline optimization of the combination weights (the paper's section 2.3.2).

Choose ``alpha`` on the simplex (``alpha_i >= min_alpha``, ``sum alpha_i = 1``) to minimize a given cost of
the rollout of the parallel combination (eq. 25). No system model is needed: the cost sees only the
combined trajectory. SciPy's SLSQP handles the simplex constraint; the combination and its exact rollout
are recomputed for every evaluation (tens of microseconds).
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import minimize

from aeroprim._checks import check_array, check_int, check_positive, check_probability_simplex, check_scalar
from aeroprim._errors import ShapeError, SolverError, ValidationError
from aeroprim.primitives._combine import check_compatible, combine_parallel
from aeroprim.primitives._dmp import DMP
from aeroprim.primitives._rollout import Rollout

__all__ = ["AlphaResult", "optimize_alpha", "terminal_cost", "waypoint_cost"]

logger = logging.getLogger(__name__)

FloatArray = NDArray[np.float64]
Cost = Callable[[Rollout], float]


@dataclass(frozen=True, eq=False)
class AlphaResult:
    """Optimized combination weights.

    Attributes
    ----------
    alpha : ndarray, shape (n_primitives,)
        On the simplex, every entry >= ``min_alpha``.
    cost : float
        Cost of the combined rollout at ``alpha``.
    initial_cost : float
        Cost at the starting weights.
    dmp : DMP
        The combination at ``alpha``.
    rollout : Rollout
    history : ndarray, shape (n_iterations + 1,)
        Cost after each SLSQP iteration (the first entry: at the start).
    n_evaluations : int
        Cost evaluations (including finite-difference gradients).
    success : bool
    message : str
    """

    alpha: FloatArray
    cost: float
    initial_cost: float
    dmp: DMP
    rollout: Rollout
    history: FloatArray
    n_evaluations: int
    success: bool
    message: str


def terminal_cost(target: ArrayLike, weights: ArrayLike | None = None) -> Cost:
    """Cost ``sum_j w_j (y_j(t_end) - target_j)^2``: reach ``target`` (shape (n_dims,)) at the end.

    Parameters
    ----------
    target : array_like, shape (n_dims,)
    weights : array_like, shape (n_dims,), optional
        Per-dimension weights ``w_j`` (default 1).
    """
    tgt = check_array(target, "target", ndim=1, min_size=1)
    w = np.ones_like(tgt) if weights is None else check_array(weights, "weights", shape=tgt.shape)

    def cost(ro: Rollout) -> float:
        return float(np.sum(w * (ro.y[-1] - tgt) ** 2))

    return cost


def waypoint_cost(time: float, point: ArrayLike, weights: ArrayLike | None = None) -> Cost:
    """Cost ``sum_j w_j (y_j(time) - point_j)^2`` (linear interpolation in time): pass through ``point``.

    Parameters
    ----------
    time : float
        When to pass through ``point``, s from the start.
    point : array_like, shape (n_dims,)
    weights : array_like, shape (n_dims,), optional
        Per-dimension weights ``w_j`` (default 1).
    """
    t_w = check_positive(time, "time", allow_zero=True)
    p = check_array(point, "point", ndim=1, min_size=1)
    w = np.ones_like(p) if weights is None else check_array(weights, "weights", shape=p.shape)

    def cost(ro: Rollout) -> float:
        if t_w > ro.t[-1]:
            raise ValidationError(f"time: {t_w:g} s is after the end of the rollout ({ro.t[-1]:g} s)")
        y = np.array([np.interp(t_w, ro.t, ro.y[:, j]) for j in range(ro.y.shape[1])])
        return float(np.sum(w * (y - p) ** 2))

    return cost


def optimize_alpha(
    dmps: Sequence[DMP],
    cost: Cost,
    *,
    alpha0: ArrayLike | None = None,
    min_alpha: float = 1e-6,
    dt: float = 0.01,
    t_end: float | None = None,
    start: ArrayLike | None = None,
    start_velocity: ArrayLike | None = None,
    max_iter: int = 200,
    tol: float = 1e-12,
    duration: float | Literal["max", "min", "weighted"] | None = None,
) -> AlphaResult:
    """Minimize ``cost(rollout of combine_parallel(dmps, alpha))`` over the simplex.

    Parameters
    ----------
    dmps : sequence of DMP
        Two or more primitives that can be combined (see :func:`check_compatible`).
    cost : callable
        ``cost(rollout) -> float`` of the combined rollout (``rollout.y`` of shape (n_steps, n_dims)).
    alpha0 : array_like, shape (n_primitives,), optional
        Starting weights on the simplex (default uniform).
    min_alpha : float
        Lower bound of every weight (> 0: the combination needs alpha_i > 0).
    dt, t_end, start, start_velocity
        Passed to :meth:`DMP.rollout`.
    max_iter, tol
        SLSQP's iteration limit and tolerance.
    duration : float or {"max", "min", "weighted"}, optional
        Common duration for primitives of different durations (see :func:`combine_parallel`).

    Returns
    -------
    AlphaResult

    Raises
    ------
    SolverError
        The cost is not finite at the start, or SLSQP stopped with an error.
    """
    check_compatible(dmps, durations=duration is None)
    n = len(dmps)
    if n < 2:
        raise ShapeError(f"dmps: expected at least two primitives to weigh, got {n}")
    if not callable(cost):
        raise ValidationError(f"cost: expected a callable cost(rollout) -> float, got {type(cost).__name__}")
    lo = check_positive(min_alpha, "min_alpha")
    if lo * n >= 1.0:
        raise ValidationError(f"min_alpha: expected < 1 / n_primitives = {1.0 / n:g}, got {lo:g}")
    a0 = np.full(n, 1.0 / n) if alpha0 is None else check_probability_simplex(alpha0, "alpha0")
    if a0.size != n:
        raise ShapeError(f"alpha0: expected {n} weights (one per primitive), got {a0.size}")
    a0 = np.clip(a0, lo, 1.0)
    a0 = a0 / a0.sum()
    max_iter = check_int(max_iter, "max_iter", minimum=1)
    evaluations = 0

    def combined(alpha: FloatArray) -> tuple[DMP, Rollout]:
        a = np.clip(np.asarray(alpha, dtype=np.float64), lo, None)
        dmp = combine_parallel(dmps, a / a.sum(), duration=duration)
        return dmp, dmp.rollout(dt, t_end=t_end, start=start, start_velocity=start_velocity)

    def objective(alpha: FloatArray) -> float:
        nonlocal evaluations
        evaluations += 1
        value = check_scalar(cost(combined(alpha)[1]), "cost(rollout)", finite=False)
        return value if np.isfinite(value) else 1e300

    initial = objective(a0)
    if initial >= 1e300:
        raise SolverError("optimize_alpha: the cost is not finite at the starting weights", status="nonfinite_cost")
    history = [initial]
    res = minimize(
        objective, a0, method="SLSQP", bounds=[(lo, 1.0)] * n,
        constraints=[{"type": "eq", "fun": lambda a: np.sum(a) - 1.0, "jac": lambda a: np.ones_like(a)}],
        options={"maxiter": max_iter, "ftol": check_positive(tol, "tol")},
        callback=lambda xk: history.append(float(cost(combined(xk)[1]))),
    )
    if not np.all(np.isfinite(res.x)):
        raise SolverError(f"optimize_alpha: SLSQP returned non-finite weights ({res.message})", status=str(res.status))
    alpha = np.clip(np.asarray(res.x, dtype=np.float64), lo, None)
    alpha = alpha / alpha.sum()
    dmp, ro = combined(alpha)
    final = float(cost(ro))
    if final > initial:  # never hand back worse weights than the start
        alpha, final = a0, initial
        dmp, ro = combined(alpha)
    logger.info("optimize_alpha: cost %.6g -> %.6g in %d iterations (%s)", initial, final, res.nit, res.message)
    return AlphaResult(alpha=alpha, cost=final, initial_cost=initial, dmp=dmp, rollout=ro,
                       history=np.asarray(history, dtype=np.float64), n_evaluations=evaluations,
                       success=bool(res.success), message=str(res.message))
