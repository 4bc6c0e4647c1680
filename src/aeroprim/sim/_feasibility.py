"""Is a quadrotor primitive flyable? Its exact flat outputs through differential flatness, against limits."""

from __future__ import annotations

from numpy.typing import ArrayLike

from aeroprim.primitives import DMP
from aeroprim.sim._lazy import LazyManeuver
from aeroprim.sim._trajectory import PrimitiveTrajectory
from aeroprim.systems import Feasibility, FlatState, QuadrotorParams, flat_feasibility, flat_state, quadrotor_params

__all__ = ["maneuver_feasibility", "maneuver_flat_state"]


def maneuver_flat_state(
    dmp: DMP, params: QuadrotorParams | str = "crazyflie", *, dt: float = 0.01, goal: ArrayLike | None = None,
    start: ArrayLike | None = None, duration: float | None = None, t_end: float | None = None,
) -> tuple[PrimitiveTrajectory, FlatState]:
    """The primitive as it would be flown, and what it asks of the vehicle (differential flatness).

    Parameters
    ----------
    dmp : DMP
        Over (x, y, z[, yaw]).
    params : QuadrotorParams or str
    dt, goal, start, duration, t_end
        As for :class:`PrimitiveTrajectory`.

    Returns
    -------
    PrimitiveTrajectory, FlatState
        The trajectory RotorPy would fly, and thrust, attitude, rates and rotors on its grid.
    """
    p = quadrotor_params(params) if isinstance(params, str) else params
    traj = PrimitiveTrajectory(dmp, dt, goal=goal, start=start, duration=duration, t_end=t_end)
    tab = traj._table
    return traj, flat_state(p, tab["x_ddot"], tab["x_dddot"], tab["x_ddddot"], tab["yaw"], tab["yaw_dot"],
                            tab["yaw_ddot"])


def maneuver_feasibility(
    dmp: DMP | LazyManeuver, params: QuadrotorParams | str = "crazyflie", *, dt: float = 0.01,
    goal: ArrayLike | None = None,
    start: ArrayLike | None = None, duration: float | None = None, t_end: float | None = None,
) -> Feasibility:
    """Check a primitive over (x, y, z[, yaw]) against a quadrotor's thrust, rotor, tilt and rate limits.

    Parameters
    ----------
    dmp : DMP or LazyManeuver
        A primitive, or a synthesized maneuver as flown (then ``dt`` and the rest are its own).
    params : QuadrotorParams or str
        ``"crazyflie"`` or ``"px4-sih"``.
    dt, goal, start, duration, t_end
        As for :class:`PrimitiveTrajectory`: the check covers exactly what would be flown.

    Returns
    -------
    Feasibility
        See :func:`aeroprim.systems.flat_feasibility`.
    """
    p = quadrotor_params(params) if isinstance(params, str) else params
    if isinstance(dmp, LazyManeuver):
        t, tab = dmp.columns()
        fs = flat_state(p, tab["x_ddot"], tab["x_dddot"], tab["x_ddddot"], tab["yaw"], tab["yaw_dot"],
                        tab["yaw_ddot"])
        return flat_feasibility(p, t, fs)
    traj, fs = maneuver_flat_state(dmp, p, dt=dt, goal=goal, start=start, duration=duration, t_end=t_end)
    return flat_feasibility(p, traj.rollout.t, fs)
