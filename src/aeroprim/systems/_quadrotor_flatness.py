"""Differential flatness of the quadrotor: thrust, attitude, body rates and rotor speeds from (x, y, z, yaw).

Mellinger & Kumar 2011 (ICRA, "Minimum snap trajectory generation and control for quadrotors"), with RotorPy's
frame construction (as its ``SE3Control``): ``t = a + g e3``, ``T = m |t|``, ``z_B = t / |t|``,
``x_C = (cos yaw, sin yaw, 0)``, ``y_B = z_B x x_C / |z_B x x_C|``, ``x_B = y_B x z_B``. The body rates are exact,
``omega = vee(R^T R')``, with every frame derivative differentiated in closed form from jerk (rates) and snap
(angular accelerations): ``p = z_B . y_B'``, ``q = x_B . z_B'``, ``r = y_B . x_B'``. Torques follow from Euler's
equation and the rotor speeds from the allocation. Singular where the thrust vanishes (free fall) or the body
z axis is horizontal along the heading; both raise a :class:`ValidationError` naming the first sample.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from aeroprim._checks import check_array
from aeroprim._errors import ShapeError, ValidationError
from aeroprim.systems._quadrotor_params import QuadrotorParams

__all__ = ["FlatState", "flat_state"]

FloatArray = NDArray[np.float64]
_EPS = 1e-9


@dataclass(frozen=True, eq=False)
class FlatState:
    """What the vehicle must do to fly a flat-output trajectory (no drag, no wind).

    Attributes
    ----------
    thrust : ndarray, shape (n,)
        Collective thrust, N.
    rotation : ndarray, shape (n, 3, 3)
        Body -> world.
    quaternion : ndarray, shape (n, 4)
        The same attitude, ``[qx, qy, qz, qw]`` with ``qw >= 0``.
    body_rates, body_accelerations : ndarray, shape (n, 3)
        rad/s, rad/s^2, body axes.
    torques : ndarray, shape (n, 3)
        N m, body axes.
    rotor_thrusts : ndarray, shape (n, n_rotors)
        N; negative where the maneuver asks a rotor to pull.
    tilt : ndarray, shape (n,)
        Angle between body z and world z, rad.
    """

    thrust: FloatArray
    rotation: FloatArray
    quaternion: FloatArray
    body_rates: FloatArray
    body_accelerations: FloatArray
    torques: FloatArray
    rotor_thrusts: FloatArray
    tilt: FloatArray

    def rotor_speeds(self, params: QuadrotorParams) -> FloatArray:
        """Rotor speeds, rad/s, shape (n, n_rotors); ``-sqrt(-f / k_eta)`` where a rotor would have to pull."""
        f = self.rotor_thrusts / params.k_eta
        return np.asarray(np.sign(f) * np.sqrt(np.abs(f)))


def _unit_jets(v: FloatArray, dv: FloatArray, ddv: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``u = v / |v|`` and its first two time derivatives, from those of ``v`` (all shape (n, 3))."""
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    u = v / n
    un = np.sum(u * dv, axis=-1, keepdims=True)  # |v|'
    du = (dv - u * un) / n
    ddu = (-(du * un + u * np.sum(du * dv, axis=-1, keepdims=True)) + ddv
           - u * np.sum(u * ddv, axis=-1, keepdims=True)) / n - du * (un / n)
    return u, du, ddu


def _dot(a: FloatArray, b: FloatArray) -> FloatArray:
    return np.asarray(np.sum(a * b, axis=-1))


def _quaternion(r: FloatArray) -> FloatArray:
    from scipy.spatial.transform import Rotation

    q = np.asarray(Rotation.from_matrix(r).as_quat())
    return np.where(q[:, 3:] < 0, -q, q)


def flat_state(
    params: QuadrotorParams,
    acceleration: ArrayLike,
    jerk: ArrayLike,
    snap: ArrayLike,
    yaw: ArrayLike,
    yaw_rate: ArrayLike,
    yaw_acceleration: ArrayLike | None = None,
) -> FlatState:
    """Invert the flat outputs of a trajectory into the vehicle's thrust, attitude, rates, torques and rotors.

    Parameters
    ----------
    params : QuadrotorParams
    acceleration, jerk, snap : array_like, shape (n, 3)
        Derivatives of the position (world ENU), m/s^2, m/s^3, m/s^4.
    yaw, yaw_rate : array_like, shape (n,)
        rad, rad/s.
    yaw_acceleration : array_like, shape (n,), optional
        rad/s^2 (zero if not given).

    Returns
    -------
    FlatState

    Raises
    ------
    ValidationError
        The thrust vanishes or the body z axis lies along the heading (attitude undefined).
    """
    a = check_array(acceleration, "acceleration", ndim=2)
    if a.shape[1] != 3:
        raise ShapeError(f"acceleration: expected shape (n, 3), got {a.shape}")
    j = check_array(jerk, "jerk", shape=a.shape)
    s = check_array(snap, "snap", shape=a.shape)
    n = a.shape[0]
    psi = check_array(yaw, "yaw", shape=(n,))
    dpsi = check_array(yaw_rate, "yaw_rate", shape=(n,))
    ddpsi = np.zeros(n) if yaw_acceleration is None else check_array(yaw_acceleration, "yaw_acceleration",
                                                                      shape=(n,))
    t = a + np.array([0.0, 0.0, params.gravity])
    norm_t = np.linalg.norm(t, axis=1)
    if np.any(norm_t < _EPS * params.gravity):
        k = int(np.argmax(norm_t < _EPS * params.gravity))
        raise ValidationError(f"acceleration: sample {k} is free fall (a = -g e3); the attitude is undefined there")
    zb, dzb, ddzb = _unit_jets(t, j, s)
    c, si = np.cos(psi)[:, None], np.sin(psi)[:, None]
    zero = np.zeros((n, 1))
    xc = np.hstack([c, si, zero])
    dxc = dpsi[:, None] * np.hstack([-si, c, zero])
    ddxc = -(dpsi**2)[:, None] * xc + ddpsi[:, None] * np.hstack([-si, c, zero])
    w = np.cross(zb, xc)
    if np.any(np.linalg.norm(w, axis=1) < 1e-6):
        k = int(np.argmax(np.linalg.norm(w, axis=1) < 1e-6))
        raise ValidationError(f"yaw: at sample {k} the body z axis points along the heading; attitude undefined")
    dw = np.cross(dzb, xc) + np.cross(zb, dxc)
    ddw = np.cross(ddzb, xc) + 2.0 * np.cross(dzb, dxc) + np.cross(zb, ddxc)
    yb, dyb, ddyb = _unit_jets(w, dw, ddw)
    xb = np.cross(yb, zb)
    dxb = np.cross(dyb, zb) + np.cross(yb, dzb)
    ddxb = np.cross(ddyb, zb) + 2.0 * np.cross(dyb, dzb) + np.cross(yb, ddzb)
    rot = np.stack([xb, yb, zb], axis=-1)
    rates = np.stack([_dot(zb, dyb), _dot(xb, dzb), _dot(yb, dxb)], axis=-1)
    accels = np.stack([_dot(dzb, dyb) + _dot(zb, ddyb), _dot(dxb, dzb) + _dot(xb, ddzb),
                       _dot(dyb, dxb) + _dot(yb, ddxb)], axis=-1)
    thrust = params.mass * norm_t
    inertia = params.inertia
    torques = accels @ inertia.T + np.cross(rates, rates @ inertia.T)
    wrench = np.column_stack([thrust, torques])
    rotor = np.linalg.solve(params.allocation, wrench.T).T if params.n_rotors == 4 else \
        (np.linalg.pinv(params.allocation) @ wrench.T).T
    tilt = np.arccos(np.clip(zb[:, 2], -1.0, 1.0))
    return FlatState(thrust=thrust, rotation=rot, quaternion=_quaternion(rot), body_rates=rates,
                     body_accelerations=accels, torques=torques, rotor_thrusts=rotor, tilt=tilt)
