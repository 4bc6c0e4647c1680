"""Cost functions of batched rollouts: the paper's eq. 47, a via-point cost, and any user callable.

A cost maps a :class:`~aeroprim.systems.Trajectories` batch (``y``, ``yd``, ``ydd`` of shape (K, n, D)) to
:class:`CostTerms`: a running cost per rollout and time step (already multiplied by the step, so that sums
approximate integrals) and a terminal cost per rollout. The control cost of eq. 19 is added by the learner from
``control_weight``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from aeroprim._checks import check_array, check_positive, check_range
from aeroprim._errors import ShapeError, ValidationError
from aeroprim.systems import Trajectories

__all__ = ["CallableCost", "Cost", "CostTerms", "Eq47Cost", "ViaPointCost", "as_cost", "as_terms"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class CostTerms:
    """Costs of a batch: ``running`` (K, n) per step (step length included) and ``terminal`` (K,)."""

    running: FloatArray
    terminal: FloatArray

    def total(self) -> FloatArray:
        """Running plus terminal cost per rollout, shape (K,)."""
        return np.asarray(self.running.sum(axis=1) + self.terminal)


@runtime_checkable
class Cost(Protocol):
    """Anything that maps :class:`Trajectories` to :class:`CostTerms`; ``control_weight`` is eq. 19's ``R``.

    A cost with a true attribute ``higher_derivatives`` is given the rollouts' jerk and snap in closed form
    (``Trajectories.yddd``, ``ydddd``) by :func:`~aeroprim.learning.learn`.
    """

    @property
    def control_weight(self) -> float:
        """``R`` of eq. 19 (0 for no control cost)."""

    def __call__(self, traj: Trajectories) -> CostTerms:
        """Costs of the batch."""


def goal_of(traj: Trajectories, own: tuple[float, ...] | None, cost: str) -> FloatArray:
    """The goal a cost measures against, shape (D,): its own, else the trajectories' (the primitive's)."""
    goal = traj.goal if own is None else np.asarray(own)
    if goal is None:
        raise ValidationError(f"traj: {cost} needs a goal (give the cost one, or trajectories that carry it)")
    d = traj.y.shape[-1]
    if goal.shape != (d,):
        raise ShapeError(f"goal: expected {d} values (one per dimension), got {goal.shape}")
    return np.asarray(goal, dtype=np.float64)


def _need(a: FloatArray | None, what: str, cost: str) -> FloatArray:
    if a is None:
        raise ValidationError(f"traj: {cost} needs {what}, but the trajectories (closed loop?) do not carry it")
    return a


@dataclass(frozen=True)
class Eq47Cost:
    """The paper's eq. 47: ``J = sum_t 0.5 Q xdot^T xdot dt + 0.5 R w^T w + r_T``.

    Parameters
    ----------
    q : float
        ``Q``, the weight of the squared velocity (1000 in the paper), per second.
    r : float
        ``R``, the weight of the squared DMP weights (1 in the paper): the learner's control weight.
    terminal : float
        ``r_T = terminal * (||y(T) - goal||^2 + terminal_velocity * ||yd(T)||^2)``, the terminal cost.
    terminal_velocity : float
        Relative weight of the final velocity in ``r_T``.
    goal : tuple of float or None
        Where the movement should end; ``None``: the primitive's goal.
    """

    q: float = 1000.0
    r: float = 1.0
    terminal: float = 1.0e4
    terminal_velocity: float = 1.0
    goal: tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        for name in ("q", "r", "terminal", "terminal_velocity"):
            object.__setattr__(self, name, check_positive(getattr(self, name), name, allow_zero=True))
        if self.goal is not None:
            object.__setattr__(self, "goal", tuple(check_array(self.goal, "goal", ndim=1, min_size=1).tolist()))

    @property
    def control_weight(self) -> float:
        """``R``."""
        return float(self.r)

    def __call__(self, traj: Trajectories) -> CostTerms:
        """Costs of a batch; see the class docstring."""
        yd = _need(traj.yd, "velocities", "Eq47Cost")
        goal = goal_of(traj, self.goal, "Eq47Cost")
        running = (0.5 * self.q) * np.einsum("knd,knd->kn", yd, yd) * traj.dt[None, :]
        miss = traj.y[:, -1, :] - goal[None, :]
        vel = yd[:, -1, :]
        terminal = self.terminal * (np.einsum("kd,kd->k", miss, miss) + self.terminal_velocity * np.einsum(
            "kd,kd->k", vel, vel))
        return CostTerms(running=running, terminal=terminal)


@dataclass(frozen=True)
class ViaPointCost:
    """Pass through ``point`` at ``time`` (Schaal's PI^2 example), with a small acceleration penalty.

    ``running[k, i] = weight * ||y_k(t_i) - point||^2`` at the grid step nearest ``time``, plus
    ``0.5 acceleration * ||ydd||^2 dt`` at every step. Dimensions outside ``dims`` are not constrained.

    Parameters
    ----------
    point : tuple of float
        The via point, one value per constrained dimension.
    time : float
        When, s from the start.
    weight : float
        Weight of the squared via-point error (1e8 in Schaal's example).
    acceleration : float
        Weight of the squared acceleration per second.
    dims : tuple of int or None
        Which dimensions ``point`` constrains (all by default).
    control_weight : float
        ``R`` of eq. 19.
    """

    point: tuple[float, ...]
    time: float
    weight: float = 1.0e8
    acceleration: float = 0.0
    dims: tuple[int, ...] | None = None
    control_weight: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "point", tuple(check_array(self.point, "point", ndim=1, min_size=1).tolist()))
        object.__setattr__(self, "time", check_range(self.time, "time", 0.0))
        for name in ("weight", "acceleration", "control_weight"):
            object.__setattr__(self, name, check_positive(getattr(self, name), name, allow_zero=True))
        if self.dims is not None:
            dims = tuple(int(d) for d in self.dims)
            if len(dims) != len(self.point):
                raise ShapeError(f"dims: expected {len(self.point)} indices (one per point value), got {len(dims)}")
            object.__setattr__(self, "dims", dims)

    def step_index(self, t: FloatArray) -> int:
        """Index of the grid time nearest to ``time``."""
        return int(np.argmin(np.abs(np.asarray(t) - self.time)))

    def errors(self, traj: Trajectories) -> FloatArray:
        """Distance to the via point at its time per rollout, shape (K,)."""
        i = self.step_index(traj.t)
        dims = list(range(traj.y.shape[2])) if self.dims is None else list(self.dims)
        if len(dims) != len(self.point) or max(dims) >= traj.y.shape[2]:
            raise ShapeError(f"point: expected {traj.y.shape[2]} values (or matching dims), got {len(self.point)}")
        diff = traj.y[:, i, dims] - np.asarray(self.point)[None, :]
        return np.asarray(np.sqrt(np.einsum("kd,kd->k", diff, diff)))

    def __call__(self, traj: Trajectories) -> CostTerms:
        """Costs of a batch; see the class docstring."""
        k, n = traj.y.shape[:2]
        running = np.zeros((k, n))
        running[:, self.step_index(traj.t)] = self.weight * self.errors(traj) ** 2
        if self.acceleration > 0:
            ydd = _need(traj.ydd, "accelerations", "ViaPointCost")
            running += (0.5 * self.acceleration) * np.einsum("knd,knd->kn", ydd, ydd) * traj.dt[None, :]
        return CostTerms(running=running, terminal=np.zeros(k))


@dataclass(frozen=True)
class CallableCost:
    """Wrap ``fn(traj) -> CostTerms | (running (K, n), terminal (K,)) | running (K, n) | total (K,)``."""

    fn: Callable[[Trajectories], Any]
    control_weight: float = 0.0

    def __post_init__(self) -> None:
        if not callable(self.fn):
            raise ValidationError(f"fn: expected a callable, got {type(self.fn).__name__}")
        object.__setattr__(self, "control_weight",
                           check_positive(self.control_weight, "control_weight", allow_zero=True))

    def __call__(self, traj: Trajectories) -> CostTerms:
        """Evaluate ``fn`` and bring its answer to :class:`CostTerms` (shapes checked)."""
        return as_terms(self.fn(traj), traj.y.shape[0], traj.y.shape[1])


def as_terms(value: Any, k: int, n: int) -> CostTerms:
    """Normalize a cost function's answer to :class:`CostTerms` of shapes (k, n) and (k,).

    Parameters
    ----------
    value : CostTerms, tuple (running, terminal), array (k, n) of running costs or array (k,) of totals
        What a cost function returned.
    k, n : int
        Rollouts and time steps of the batch it was computed on.

    Returns
    -------
    CostTerms
    """
    if isinstance(value, CostTerms):
        running, terminal = value.running, value.terminal
    elif isinstance(value, tuple) and len(value) == 2:
        running, terminal = value
    else:
        arr = np.asarray(value, dtype=np.float64)
        if arr.ndim == 1:
            running, terminal = np.zeros((k, n)), arr
        else:
            running, terminal = arr, np.zeros(k)
    running = check_array(running, "cost running term", shape=(k, n), finite=False)
    terminal = check_array(terminal, "cost terminal term", shape=(k,), finite=False)
    return CostTerms(running=running, terminal=terminal)


def as_cost(cost: Cost | Callable[[Trajectories], Any], control_weight: float | None = None) -> Cost:
    """A :class:`Cost` from a cost object or a plain callable (wrapped in :class:`CallableCost`).

    Parameters
    ----------
    cost : Cost or callable
        A cost object, or a callable on :class:`Trajectories` returning cost terms.
    control_weight : float, optional
        ``R`` of the control cost, for callables that do not say.
    """
    if isinstance(cost, (Eq47Cost, ViaPointCost, CallableCost)):
        return cost
    if not callable(cost):
        raise ValidationError(f"cost: expected a cost object or a callable, got {type(cost).__name__}")
    weight = getattr(cost, "control_weight", None) if control_weight is None else control_weight
    return CallableCost(fn=cost, control_weight=0.0 if weight is None else float(weight))
