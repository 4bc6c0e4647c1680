"""The one batched trajectory type: positions, velocities and accelerations of named dimensions on a time grid.

Layer: :mod:`aeroprim.systems` -- the lowest layer, so primitives (a DMP :class:`~aeroprim.primitives.Rollout`,
a :class:`~aeroprim.primitives.SerialResult`), control (the tracked :class:`~aeroprim.control.Reference`),
learning (the batches its costs see, and :class:`~aeroprim.learning.ClosedLoopTrajectories`) and analysis all
share it: each of those is a :class:`Trajectories` with what is particular to it added, so one passes where
another is expected without converting.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["Trajectories"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class Trajectories:
    """A trajectory, or a batch of them on one time grid.

    Attributes
    ----------
    t : ndarray, shape (n,)
        Times, s (from the start of the movement unless a subtype says otherwise).
    y : ndarray, shape (n, D) or (*B, n, D)
        Positions of the D dimensions (one trajectory, or a batch with leading axes ``B``, e.g. (K, n, D)).
    yd, ydd : ndarray, same shape as ``y``, or None
        Velocities and accelerations (per s, per s^2), None when not computed (a positions-only rollout, a closed
        loop that does not give them).
    names : tuple of str
        Name of each dimension (e.g. ``("x", "y")``, ``("alpha", "gamma")``); empty when not known.
    units : tuple of str
        SI unit of each dimension's position (``"m"``, ``"rad"``); empty when not known.
    goal : ndarray, shape (D,) or (*B, D), or None
        Where the movement is meant to end (a primitive's goal); costs such as eq. 47 read it.
    step_weights : ndarray, shape (n,), optional
        Quadrature weights of the time grid (the trapezoid rule's when not given).
    yddd, ydddd : ndarray, same shape as ``y``, or None
        Jerk and snap (per s^3, s^4), where the producer has them exactly (e.g. a DMP rollout for a cost that
        asks, :class:`aeroprim.learning.LinearRoller`); None otherwise.
    """

    t: FloatArray
    y: FloatArray
    yd: FloatArray | None = None
    ydd: FloatArray | None = None
    names: tuple[str, ...] = ()
    units: tuple[str, ...] = ()
    goal: FloatArray | None = None
    step_weights: FloatArray | None = None
    yddd: FloatArray | None = None
    ydddd: FloatArray | None = None

    @property
    def n_steps(self) -> int:
        """Number of times n."""
        return int(self.t.size)

    @property
    def n_rollouts(self) -> int:
        """Number of trajectories along the first batch axis (1 for a single trajectory of shape (n, D))."""
        return int(self.y.shape[0]) if self.y.ndim >= 3 else 1

    @property
    def dt(self) -> FloatArray:
        """Weight of each step in time integrals, shape (n,): the trapezoid rule's (or ``step_weights``)."""
        if self.step_weights is not None:
            return self.step_weights
        if self.t.size < 2:
            return np.ones_like(self.t)
        h = np.diff(self.t)
        out = np.zeros_like(self.t)
        out[:-1] += 0.5 * h
        out[1:] += 0.5 * h
        return out

    def take(self, index: slice | NDArray[np.intp]) -> Trajectories:
        """The trajectories ``index`` of the batch's first axis (positions, derivatives; the rest shared)."""

        def sel(a: FloatArray | None) -> FloatArray | None:
            return None if a is None else a[index]

        return Trajectories(t=self.t, y=self.y[index], yd=sel(self.yd), ydd=sel(self.ydd), names=self.names,
                            units=self.units, goal=self.goal, step_weights=self.step_weights, yddd=sel(self.yddd),
                            ydddd=sel(self.ydddd))
