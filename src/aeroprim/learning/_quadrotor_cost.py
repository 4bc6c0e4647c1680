"""A PI^2 cost for quadrotor primitives over (x, y, z[, yaw]): jerk effort, the vehicle's limits, the goal.

Per rollout, with the primitive's duration ``tau`` and per-axis scales ``L`` (its start-to-goal distance, at
least 0.1 m), all terms dimensionless::

    running = ( sum_axes (jerk tau^3 / L)^2  +  W (e + e^2)  +  W_f (|x_flown - x| / s_f)^2 ) dt / tau
    terminal = 1e4 sum ((y(T) - g) / L)^2 + sum (y'(T) tau / L)^2

The jerk (what the collective thrust's rate and the body rates follow, by differential flatness) is the
rollout's own, in closed form: :func:`~aeroprim.learning.learn` gives this cost (``higher_derivatives``) the
transformation system's exact third derivative with the rollouts (``Trajectories.yddd``); trajectories without
it (a closed loop's, a user's) fall back to central differences of the acceleration. ``e`` is the relative
excess of the collective
thrust ``m |a + g e3|`` over ``(1 - margin)`` of the vehicle's maximum and of the tilt ``angle(a + g e3, e3)``
over ``(1 - margin)`` of its tilt limit (:class:`aeroprim.systems.QuadrotorLimits`).

The flown-error term (``flown_weight`` ``W_f``, 0 by default: off, nothing is flown) flies every rollout in
RotorPy under its SE3Control (:func:`aeroprim.sim.flown_errors`, over the rollout's grid ``[0, tau]``, on
``flown_params`` in ``flown_wind``) and adds its squared tracking error in units of ``s_f`` (``flown_scale``,
1 cm): a maneuver flown at RMSE r adds ``W_f (r / s_f)^2``. A flight that fails makes the rollout's cost inf
(probability 0). Flights take about 0.2 s per second of maneuver each; spread them over processes with
``learn(..., executor=ProcessPoolExecutor(n), chunks=n)``.

Why not an acceleration effort with the default exploration: with the noise relative to the weights (a
fraction of each dimension's largest weight), a quadrotor primitive's large forcing weights make the exploration
far too large, and the learning curve goes up (measured on the PX4 hop: 9020 -> 462108 in 40 updates, and
infeasible); with the noise relative to the velocity (what ``aeroprim learn`` uses) it goes down.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from aeroprim._checks import check_positive
from aeroprim._errors import ValidationError
from aeroprim.learning._costs import CostTerms
from aeroprim.systems import Trajectories

__all__ = ["QuadrotorCost"]


@dataclass(frozen=True)
class QuadrotorCost:
    """Jerk effort, thrust and tilt limits as penalties, and the goal (see the module docstring).

    Attributes
    ----------
    goal : tuple of float
        Where the movement should end (the primitive's goal), per dimension.
    scale : tuple of float
        ``L`` per dimension (> 0).
    duration : float
        ``tau``, s.
    mass, gravity, thrust_max, tilt_max : float
        The vehicle's (kg, m/s^2, N, rad).
    limit_weight : float
        ``W``.
    limit_margin : float
        The penalty starts this fraction inside each limit.
    terminal : float
        Weight of the squared final miss distance (dimensionless).
    flown_weight : float
        ``W_f`` of the flown tracking error (0: not flown).
    flown_scale : float
        ``s_f``, m.
    flown_params : str
        The vehicle flown (``"crazyflie"`` or ``"px4-sih"``).
    flown_wind : str or None
        Wind of the flights (:func:`aeroprim.sim.parse_wind`; Dryden gusts seeded 0, the same for all).
    """

    #: :func:`~aeroprim.learning.learn` passes jerk and snap in closed form.
    higher_derivatives: ClassVar[bool] = True

    goal: tuple[float, ...]
    scale: tuple[float, ...]
    duration: float
    mass: float
    gravity: float
    thrust_max: float
    tilt_max: float
    limit_weight: float = 1.0e3
    limit_margin: float = 0.1
    terminal: float = 1.0e4
    flown_weight: float = 0.0
    flown_scale: float = 0.01
    flown_params: str = "crazyflie"
    flown_wind: str | None = None

    def __post_init__(self) -> None:
        check_positive(self.duration, "duration")
        check_positive(self.flown_weight, "flown_weight", allow_zero=True)
        check_positive(self.flown_scale, "flown_scale")
        if len(self.goal) != len(self.scale) or len(self.goal) < 3:
            raise ValidationError("goal, scale: expected one value per dimension (x, y, z[, yaw])")

    @property
    def control_weight(self) -> float:
        """No cost on the raw weights (the effort is measured on the motion)."""
        return 0.0

    @classmethod
    def for_primitive(cls, dmp: Any, params: Any = "crazyflie", **kw: Any) -> QuadrotorCost:
        """The cost of ``dmp`` (over x, y, z[, yaw]) on the vehicle ``params`` (name or QuadrotorParams); it is
        also the vehicle flown by the flown-error term, when ``params`` is a name."""
        from aeroprim.systems import quadrotor_params

        p = quadrotor_params(params) if isinstance(params, str) else params
        g, y0 = np.asarray(dmp.goal, dtype=np.float64), np.asarray(dmp.start, dtype=np.float64)
        scale = np.maximum(np.abs(g - y0), 0.1)
        extra: dict[str, Any] = {"flown_params": params} if isinstance(params, str) else {}
        return cls(goal=tuple(g.tolist()), scale=tuple(scale.tolist()), duration=float(dmp.duration),
                   mass=float(p.mass), gravity=float(p.gravity),
                   thrust_max=float(p.n_rotors * p.k_eta * p.limits.rotor_speed_max ** 2),
                   tilt_max=float(p.limits.tilt_max), **{**extra, **kw})

    def __call__(self, traj: Trajectories) -> CostTerms:
        """Costs of the batch: running (K, n), terminal (K,)."""
        y, yd, ydd = np.asarray(traj.y), np.asarray(traj.yd), np.asarray(traj.ydd)
        t = np.asarray(traj.t, dtype=np.float64)
        dt = float(t[1] - t[0])
        tau, length = self.duration, np.asarray(self.scale)
        acc = ydd[..., :3] + np.array([0.0, 0.0, self.gravity])
        norm = np.linalg.norm(acc, axis=-1)
        thrust = self.mass * norm
        tilt = np.arccos(np.clip(acc[..., 2] / np.maximum(norm, 1e-12), -1.0, 1.0))
        jerk = np.gradient(ydd[..., :3], dt, axis=-2) if traj.yddd is None else np.asarray(traj.yddd)[..., :3]
        effort = np.sum((jerk * tau ** 3 / length[:3]) ** 2, axis=-1)
        keep = 1.0 - self.limit_margin
        excess = (np.maximum(thrust / (keep * self.thrust_max) - 1.0, 0.0)
                  + np.maximum(tilt / (keep * self.tilt_max) - 1.0, 0.0))
        running = (effort + self.limit_weight * (excess + excess * excess)) * dt / tau
        if self.flown_weight > 0:
            from aeroprim.sim import flown_errors

            err = flown_errors(traj, self.flown_params, wind=self.flown_wind).reshape(running.shape)
            running = running + self.flown_weight * (err / self.flown_scale) ** 2 * dt / tau
        g = np.asarray(self.goal)
        terminal = (self.terminal * np.sum(((y[..., -1, :] - g) / length) ** 2, axis=-1)
                    + np.sum((yd[..., -1, :] * tau / length) ** 2, axis=-1))
        return CostTerms(running=np.asarray(running), terminal=np.asarray(terminal))
