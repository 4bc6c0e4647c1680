"""A primitive over (x, y, z[, yaw]) as a RotorPy trajectory: ``update(t)`` returns its exact flat outputs.

RotorPy's simulator asks its trajectory for the flat outputs at every step (``x``, ``x_dot``, ``x_ddot``,
``x_dddot``, ``x_ddddot``, ``yaw``, ``yaw_dot``, ``yaw_ddot``; world ENU, m and rad). The adapter rolls the
primitive out once, exactly with closed-form jerk and snap (:func:`aeroprim.primitives.rollout_flat`), on
the simulator's step grid; ``update(t)`` at a grid time is a lookup, anywhere else in the maneuver an exact
rollout to that time. After ``t_end`` (and at ``t = inf``, where RotorPy looks for the end of the flight)
it returns the goal at rest; the jump this leaves at ``t_end`` is :attr:`PrimitiveTrajectory.end_jump`.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from aeroprim._checks import check_positive
from aeroprim._errors import ValidationError
from aeroprim.primitives import DMP, FlatRollout, rollout_flat

__all__ = ["QUADROTOR_STATE_NAMES", "PrimitiveTrajectory", "position_yaw_indices"]

FloatArray = NDArray[np.float64]

#: Names of the dimensions of a quadrotor primitive (world ENU, m; yaw about z from x, rad, unwrapped).
QUADROTOR_STATE_NAMES: tuple[str, ...] = ("x", "y", "z", "yaw")


def position_yaw_indices(state_names: tuple[str, ...]) -> tuple[list[int], int | None]:
    """Columns of x, y, z and yaw in a primitive's dimensions (its names, else the order x, y, z[, yaw])."""
    names = tuple(state_names)
    if all(n in names for n in ("x", "y", "z")):
        return [names.index(n) for n in ("x", "y", "z")], (names.index("yaw") if "yaw" in names else None)
    if len(names) in (3, 4) and not any(n in QUADROTOR_STATE_NAMES for n in names):
        return [0, 1, 2], (3 if len(names) == 4 else None)
    raise ValidationError(f"state_names: a quadrotor primitive needs x, y, z (and optionally yaw), got {list(names)}")


class PrimitiveTrajectory:
    """RotorPy trajectory of a primitive (duck-typed: ``update(t) -> dict``).

    Parameters
    ----------
    dmp : DMP
        Over x, y, z and optionally yaw (:data:`QUADROTOR_STATE_NAMES`); without yaw the heading is ``yaw``.
    dt : float
        The simulator's step, s (RotorPy's default 0.01 s).
    goal, start : array_like, shape (n_dims,), optional
        Retarget the primitive (default its own).
    duration : float, optional
        Temporal scaling, s.
    t_end : float, optional
        How long the primitive is followed, s; default 1.25 x the duration (the DMP has settled to within
        :attr:`end_jump` of its goal).
    yaw : float
        Heading when the primitive has no yaw dimension, rad.
    """

    def __init__(self, dmp: DMP, dt: float = 0.01, *, goal: ArrayLike | None = None,
                 start: ArrayLike | None = None, duration: float | None = None, t_end: float | None = None,
                 yaw: float = 0.0) -> None:
        if not isinstance(dmp, DMP):
            raise ValidationError(f"dmp: expected a DMP, got {type(dmp).__name__}")
        self.dt = check_positive(dt, "dt")
        self.pos_idx, self.yaw_idx = position_yaw_indices(dmp.state_names)
        tau = dmp.duration if duration is None else check_positive(duration, "duration")
        self.t_end = 1.25 * tau if t_end is None else check_positive(t_end, "t_end")
        self._dmp, self._goal, self._start, self._tau, self._yaw = dmp, goal, start, tau, float(yaw)
        self.rollout: FlatRollout = rollout_flat(dmp, self.dt, t_end=self.t_end, goal=goal, start=start,
                                                 duration=tau)
        self._n = self.rollout.t.size
        self._table = self._columns(self.rollout)
        g = np.asarray(self.rollout.goal, dtype=np.float64)
        self._rest = {"x": g[self.pos_idx].copy(), "x_dot": np.zeros(3), "x_ddot": np.zeros(3),
                      "x_dddot": np.zeros(3), "x_ddddot": np.zeros(3),
                      "yaw": float(g[self.yaw_idx]) if self.yaw_idx is not None else self._yaw,
                      "yaw_dot": 0.0, "yaw_ddot": 0.0}
        last = self.rollout.y[-1]
        self.end_jump = float(np.linalg.norm(last[self.pos_idx] - self._rest["x"]))
        """Distance between the primitive at ``t_end`` and its goal, m."""

    def _columns(self, fr: FlatRollout) -> dict[str, FloatArray]:
        p = self.pos_idx
        table = {"x": fr.y[:, p], "x_dot": fr.yd[:, p], "x_ddot": fr.ydd[:, p], "x_dddot": fr.yddd[:, p],
                 "x_ddddot": fr.ydddd[:, p]}
        n = fr.t.size
        if self.yaw_idx is None:
            table |= {"yaw": np.full(n, self._yaw), "yaw_dot": np.zeros(n), "yaw_ddot": np.zeros(n)}
        else:
            k = self.yaw_idx
            table |= {"yaw": fr.y[:, k], "yaw_dot": fr.yd[:, k], "yaw_ddot": fr.ydd[:, k]}
        for a in table.values():
            a.setflags(write=False)
        return table

    @property
    def goal(self) -> FloatArray:
        """Where the maneuver ends: x, y, z (m)."""
        return np.asarray(self._rest["x"]).copy()

    def _row(self, table: dict[str, FloatArray], i: int) -> dict[str, Any]:
        return {k: (v[i] if v.ndim > 1 else float(v[i])) for k, v in table.items()}

    def update(self, t: float) -> dict[str, Any]:
        """Flat outputs at time ``t`` (s from the start): RotorPy's dict of arrays (3,) and floats."""
        t = float(t)
        # beyond the end (inf included); the simulator's clock sums its steps, so its last sample of the
        # maneuver may pass t_end by rounding: that sample is still the table's last row, not the goal at rest
        if not t <= self.t_end + 1e-9 * max(1.0, self.t_end):
            if t != t:
                raise ValidationError("t: expected a time, got nan")
            return {k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in self._rest.items()}
        t = max(t, 0.0)
        i = round(t / self.dt)
        if i < self._n and abs(t - i * self.dt) <= 1e-9 * max(1.0, t):
            return self._row(self._table, i)
        exact = rollout_flat(self._dmp, t=np.array([0.0, t]), goal=self._goal, start=self._start,
                             duration=self._tau)
        return self._row(self._columns(exact), 1)
