"""The 2D-UAV MPC scenarios of the paper: demonstrations by point stabilization (Figure 6) and
tracking of a (combined) primitive (Figure 9).

Figure 6: MPC (ref. [43], CasADi) flies from (0, 0, 0) to (1.5, 1.5, 0); the predicted horizons are drawn.
Figure 8 combines primitives imitated from demonstrations to (1, 1, 0) and (1.5, 1.5, 0);
:func:`uav_demonstrations` makes them. Figure 9: MPC follows the combined primitive's rollout;
:func:`figure9_tracking` takes any reference ``(t, states, derivatives)`` so that a DMP rollout can be passed.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike

from aeroprim._checks import check_array
from aeroprim._errors import ShapeError, ValidationError
from aeroprim.control.mpc import (
    MPCSettings,
    StabilizationResult,
    TrackingResult,
    TrackingSettings,
    stabilize,
    stabilize_preset,
    track_reference,
)

__all__ = [
    "DEMONSTRATION_SETTINGS",
    "Figure6Result",
    "Figure9Result",
    "figure6_point_stabilization",
    "figure9_from_rollout",
    "figure9_tracking",
    "uav_demonstrations",
]

logger = logging.getLogger(__name__)

#: The demonstrations of Figures 7, 8 and 10-12: the default preset of ``aeroprim mpc stabilize``
#: (:func:`aeroprim.control.mpc.stabilize_preset`), which reaches its goals and ramps its inputs from rest within
#: 95 % of the limits, so that a primitive imitated from rest can follow it within the vehicle's limits (ref. [43]'s
#: setup starts at full speed and stalls 2.5 cm short of (1, 1, 0)).
DEMONSTRATION_SETTINGS = stabilize_preset()


@dataclass(frozen=True, eq=False)
class Figure6Result:
    """Figure 6: the MPC demonstration with its predicted horizons.

    Attributes
    ----------
    run : StabilizationResult
        ``run.states`` (n + 1, 3) is the flown path, ``run.predicted_states`` (n, N + 1, 3) the horizons,
        ``run.start`` and ``run.goal`` the red and green postures.
    """

    run: StabilizationResult

    @property
    def reached(self) -> bool:
        """Whether the goal was reached within the tolerance."""
        return self.run.reached

    @property
    def duration(self) -> float:
        """Flight time in s."""
        return float(self.run.t[-1])


@dataclass(frozen=True, eq=False)
class Figure9Result:
    """Figure 9: MPC following a reference trajectory.

    Attributes
    ----------
    reference_t : ndarray, shape (n,)
    reference_states : ndarray, shape (n, 3)
    reference_derivatives : ndarray, shape (n, 3)
        The reference as given (e.g. a combined DMP rollout).
    tracking : TrackingResult
        The flown trajectory, errors at the MPC samples, predicted horizons.
    """

    reference_t: np.ndarray
    reference_states: np.ndarray
    reference_derivatives: np.ndarray
    tracking: TrackingResult

    @property
    def rmse(self) -> np.ndarray:
        """Tracking RMSE per state, shape (3,)."""
        return self.tracking.rmse

    @property
    def max_error(self) -> np.ndarray:
        """Largest absolute tracking error per state, shape (3,)."""
        return self.tracking.max_error


def figure6_point_stabilization(
    *,
    start: ArrayLike = (0.0, 0.0, 0.0),
    goal: ArrayLike = (1.5, 1.5, 0.0),
    settings: MPCSettings | None = None,
) -> Figure6Result:
    """Fly the Figure 6 maneuver with the reference MPC setup (``MPCSettings()`` by default).

    Parameters
    ----------
    start, goal : array_like, shape (3,)
        ``(x, y, beta)`` in m, m, rad; the paper's (0, 0, 0) and (1.5, 1.5, 0) by default.
    settings : MPCSettings, optional

    Returns
    -------
    Figure6Result
        ``run.states`` (n + 1, 3), ``run.predicted_states`` (n, N + 1, 3).
    """
    return Figure6Result(run=stabilize(start, goal, settings))


def uav_demonstrations(
    goals: Sequence[ArrayLike] = ((1.0, 1.0, 0.0), (1.5, 1.5, 0.0)),
    *,
    start: ArrayLike = (0.0, 0.0, 0.0),
    settings: MPCSettings | None = None,
) -> tuple[StabilizationResult, ...]:
    """MPC demonstrations from ``start`` to each goal (Figure 8 combines primitives imitated from them).

    Parameters
    ----------
    goals : sequence of array_like, each shape (3,)
    start : array_like, shape (3,)
    settings : MPCSettings, optional
        :data:`DEMONSTRATION_SETTINGS` by default.

    Returns
    -------
    tuple of StabilizationResult
        One per goal, in order; save each with :func:`aeroprim.control.mpc.save_demonstration`.
    """
    cfg = DEMONSTRATION_SETTINGS if settings is None else settings
    goal_arr = [check_array(g, f"goals[{i}]", shape=(3,)) for i, g in enumerate(goals)]
    runs = tuple(stabilize(start, g, cfg) for g in goal_arr)
    for g, r in zip(goal_arr, runs, strict=True):
        if not r.reached:
            logger.warning("demonstration to %s stopped %.3g short of the goal", g.tolist(), r.final_error)
    return runs


def figure9_tracking(
    t: ArrayLike,
    states: ArrayLike,
    derivatives: ArrayLike | None = None,
    *,
    settings: TrackingSettings | None = None,
    start: ArrayLike | None = None,
) -> Figure9Result:
    """Follow a reference (Figure 9: the combined primitive's rollout) with tracking MPC.

    Parameters
    ----------
    t : array_like, shape (n,)
    states : array_like, shape (n, 3)
        ``(x, y, beta)`` of the reference.
    derivatives : array_like, shape (n, 3), optional
        Finite differences when omitted.
    settings : TrackingSettings, optional
    start : array_like, shape (3,), optional
        The reference's first state by default.
    """
    tt = check_array(t, "t", ndim=1)
    y = check_array(states, "states", shape=(tt.size, 3))
    yd = np.gradient(y, tt, axis=0) if derivatives is None else check_array(derivatives, "derivatives", shape=y.shape)
    result = track_reference(tt, y, yd, settings, start=start)
    return Figure9Result(reference_t=tt, reference_states=y, reference_derivatives=yd, tracking=result)


class _RolloutLike(Protocol):
    """What :func:`figure9_from_rollout` reads; :class:`aeroprim.primitives.Rollout` is one."""

    @property
    def t(self) -> np.ndarray: ...
    @property
    def y(self) -> np.ndarray: ...
    @property
    def yd(self) -> np.ndarray | None: ...


def figure9_from_rollout(
    rollout: _RolloutLike, *, settings: TrackingSettings | None = None, start: ArrayLike | None = None
) -> Figure9Result:
    """:func:`figure9_tracking` on a single DMP rollout, with the rollout's own velocities.

    Parameters
    ----------
    rollout : aeroprim.primitives.Rollout
        A single rollout (``t`` shape (n,), ``y`` and ``yd`` shape (n, 3)); a batch must be reduced with
        ``rollout.single()`` first, and a rollout made without derivatives (``yd`` None) is refused rather
        than differentiated numerically.
    settings : TrackingSettings, optional
    start : array_like, shape (3,), optional
        The rollout's first state by default.

    Returns
    -------
    Figure9Result

    Raises
    ------
    ShapeError
        A batch of rollouts.
    ValidationError
        A rollout without velocities.
    """
    y = np.asarray(rollout.y)
    if y.ndim != 2:
        raise ShapeError(f"rollout: expected a single rollout with y of shape (n_steps, 3), got {y.shape}")
    if rollout.yd is None:
        raise ValidationError(
            "rollout: expected a rollout with velocities (yd), got yd=None (a batch rolled out without "
            "derivatives); roll it out with derivatives or pass t, y and derivatives to figure9_tracking"
        )
    return figure9_tracking(rollout.t, y, rollout.yd, settings=settings, start=start)
