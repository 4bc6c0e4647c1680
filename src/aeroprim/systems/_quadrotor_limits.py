"""Is a flat-output trajectory flyable by a quadrotor? Its thrust, rotors, tilt and body rates against limits.

Checked, from :func:`flat_state` (no drag, no wind): the collective thrust within what the rotors give
(``n k_eta w_min^2 .. n k_eta w_max^2``), every rotor's thrust within ``k_eta w_min^2 .. k_eta w_max^2`` (the
torques of the maneuver included: a rotor can saturate before the collective does), the tilt below
``tilt_max`` and every body rate below ``body_rate_max`` (:class:`QuadrotorLimits`).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from aeroprim._checks import check_array
from aeroprim._errors import ShapeError
from aeroprim.systems._feasibility import Feasibility, LimitCheck
from aeroprim.systems._quadrotor_flatness import FlatState, flat_state
from aeroprim.systems._quadrotor_params import QuadrotorParams

__all__ = ["flat_feasibility", "quadrotor_feasibility"]

FloatArray = NDArray[np.float64]


def _two_sided(kind: str, values: FloatArray, lo: float, hi: float, t: FloatArray, unit: str) -> LimitCheck:
    """The sample farthest outside (or nearest to) either bound; ``values`` (n,) or (n, k)."""
    v = values.reshape(values.shape[0], -1)
    over, under = (v - hi).max(axis=1), (lo - v).max(axis=1)
    k_hi, k_lo = int(np.argmax(over)), int(np.argmax(under))
    if over[k_hi] >= under[k_lo]:
        return LimitCheck(kind, float(v[k_hi].max()), float(hi), float(t[k_hi]), unit, "upper")
    return LimitCheck(kind, float(v[k_lo].min()), float(lo), float(t[k_lo]), unit, "lower")


def flat_feasibility(params: QuadrotorParams, t: ArrayLike, flat: FlatState) -> Feasibility:
    """Check a trajectory's :class:`FlatState` against the vehicle's limits.

    Parameters
    ----------
    params : QuadrotorParams
    t : array_like, shape (n,)
        Times of the samples, s.
    flat : FlatState
        Of the same n samples.

    Returns
    -------
    Feasibility
        Checks ``collective_thrust``, ``rotor_thrust``, ``tilt`` and ``body_rate`` (system ``"quadrotor (NAME)"``).
    """
    tt = check_array(t, "t", ndim=1)
    if tt.size != flat.thrust.size:
        raise ShapeError(f"t: expected {flat.thrust.size} times (one per sample of flat), got {tt.size}")
    lim = params.limits
    k_lo, k_hi = params.k_eta * lim.rotor_speed_min**2, params.k_eta * lim.rotor_speed_max**2
    rates = np.abs(flat.body_rates).max(axis=1)
    kr, kt = int(np.argmax(rates)), int(np.argmax(flat.tilt))
    checks = (
        _two_sided("collective_thrust", flat.thrust, params.thrust_min, params.thrust_max, tt, "N"),
        _two_sided("rotor_thrust", flat.rotor_thrusts, k_lo, k_hi, tt, "N"),
        LimitCheck("tilt", float(flat.tilt[kt]), lim.tilt_max, float(tt[kt]), "rad"),
        LimitCheck("body_rate", float(rates[kr]), lim.body_rate_max, float(tt[kr]), "rad/s"),
    )
    return Feasibility(system=f"quadrotor ({params.name})", checks=checks)


def quadrotor_feasibility(
    params: QuadrotorParams,
    t: ArrayLike,
    acceleration: ArrayLike,
    jerk: ArrayLike,
    snap: ArrayLike,
    yaw: ArrayLike,
    yaw_rate: ArrayLike,
    yaw_acceleration: ArrayLike | None = None,
) -> Feasibility:
    """Check a flat-output trajectory against the vehicle's limits: :func:`flat_state`, then :func:`flat_feasibility`.

    Parameters
    ----------
    params : QuadrotorParams
    t : array_like, shape (n,)
        Times, s.
    acceleration, jerk, snap : array_like, shape (n, 3)
        World ENU, m/s^2, m/s^3, m/s^4.
    yaw, yaw_rate : array_like, shape (n,)
    yaw_acceleration : array_like, shape (n,), optional

    Returns
    -------
    Feasibility
    """
    flat = flat_state(params, acceleration, jerk, snap, yaw, yaw_rate, yaw_acceleration)
    return flat_feasibility(params, t, flat)
