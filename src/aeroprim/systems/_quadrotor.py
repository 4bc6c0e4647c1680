"""A rigid-body quadrotor: position, velocity, attitude quaternion and body rates, driven by its rotor speeds.

``p' = v``, ``m v' = R e3 T - m g e3``, ``q' = 1/2 q (x) (omega, 0)``, ``J omega' = M - omega x J omega`` with
``(T, M) = A k_eta w^2`` (``A`` the allocation of :attr:`QuadrotorParams.allocation`), in RotorPy's frames and
conventions: world ENU (z up), body x forward / z up, quaternions scalar-last ``[qx, qy, qz, qw]``, body
rates in body axes. This is RotorPy's ``Multirotor`` without the motors' first-order lag, aerodynamic drag,
wind and ground contact (the model that differential flatness inverts; RotorPy flies the full one).
"""

from __future__ import annotations

import numpy as np

from aeroprim._errors import ValidationError
from aeroprim.systems._base import FloatArray, System
from aeroprim.systems._quadrotor_params import QuadrotorParams, quadrotor_params

__all__ = ["Quadrotor", "quaternion_to_matrix", "skew"]


def skew(v: FloatArray) -> FloatArray:
    """``[v]x`` with ``[v]x u = v x u``: shape (..., 3) -> (..., 3, 3)."""
    out = np.zeros((*v.shape[:-1], 3, 3))
    out[..., 0, 1], out[..., 0, 2] = -v[..., 2], v[..., 1]
    out[..., 1, 0], out[..., 1, 2] = v[..., 2], -v[..., 0]
    out[..., 2, 0], out[..., 2, 1] = -v[..., 1], v[..., 0]
    return out


def quaternion_to_matrix(q: FloatArray) -> FloatArray:
    """Rotation matrices (body -> world) of unit quaternions ``[qx, qy, qz, qw]``: (..., 4) -> (..., 3, 3)."""
    x, y, z, w = (q[..., i] for i in range(4))
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], axis=-1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], axis=-1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], axis=-1),
    ], axis=-2)


class Quadrotor(System):
    """Quadrotor rigid body, 13 states, one input per rotor (its speed, rad/s).

    Parameters
    ----------
    params : QuadrotorParams or str, optional
        A parameter set or its name (``"crazyflie"``, the default, or ``"px4-sih"``).
    """

    name = "quadrotor"
    state_names = ("x", "y", "z", "vx", "vy", "vz", "qx", "qy", "qz", "qw", "wx", "wy", "wz")
    state_units = ("m", "m", "m", "m/s", "m/s", "m/s", "", "", "", "", "rad/s", "rad/s", "rad/s")

    def __init__(self, params: QuadrotorParams | str | None = None) -> None:
        if params is None or isinstance(params, str):
            params = quadrotor_params(params or "crazyflie")
        if not isinstance(params, QuadrotorParams):
            raise ValidationError(f"params: expected QuadrotorParams or a name, got {type(params).__name__}")
        self.params = params
        n = params.n_rotors
        self.input_names = tuple(f"w{i + 1}" for i in range(n))
        self.input_units = tuple("rad/s" for _ in range(n))
        self._inv_inertia = np.linalg.inv(params.inertia)

    @property
    def input_lower(self) -> FloatArray:
        return np.full(self.params.n_rotors, self.params.limits.rotor_speed_min)

    @property
    def input_upper(self) -> FloatArray:
        return np.full(self.params.n_rotors, self.params.limits.rotor_speed_max)

    def hover_state(self, position: tuple[float, float, float] = (0.0, 0.0, 0.0), yaw: float = 0.0) -> FloatArray:
        """At rest at ``position`` (m) with heading ``yaw`` (rad): shape (13,)."""
        x = np.zeros(13)
        x[:3] = position
        x[6:10] = [0.0, 0.0, np.sin(yaw / 2), np.cos(yaw / 2)]
        return x

    def hover_input(self) -> FloatArray:
        """Rotor speeds that hold the weight with no torque, shape (n_rotors,), rad/s."""
        p = self.params
        wrench = np.array([p.weight, 0.0, 0.0, 0.0])
        thrusts = np.linalg.lstsq(p.allocation, wrench, rcond=None)[0]
        return np.asarray(np.sqrt(thrusts / p.k_eta))

    def wrench(self, u: FloatArray) -> FloatArray:
        """Collective thrust (N) and body torques (N m) of rotor speeds: (..., n_rotors) -> (..., 4)."""
        u = self.check_input(u)
        return np.asarray((self.params.k_eta * u * u) @ self.params.allocation.T)

    def _f(self, x: FloatArray, u: FloatArray) -> FloatArray:
        p = self.params
        q, w = x[..., 6:10], x[..., 10:13]
        tm = (p.k_eta * u * u) @ p.allocation.T
        zb = quaternion_to_matrix(q)[..., :, 2]
        vdot = zb * (tm[..., :1] / p.mass)
        vdot[..., 2] -= p.gravity
        qv, qw = q[..., :3], q[..., 3:]
        qdot = np.concatenate([0.5 * (qw * w + np.cross(qv, w)), -0.5 * np.sum(qv * w, axis=-1, keepdims=True)],
                              axis=-1)
        jw = w @ p.inertia.T
        wdot = (tm[..., 1:] - np.cross(w, jw)) @ self._inv_inertia.T
        return np.concatenate([x[..., 3:6], vdot, qdot, wdot], axis=-1)

    def _dfdx(self, x: FloatArray, u: FloatArray) -> FloatArray:
        p = self.params
        q, w = x[..., 6:10], x[..., 10:13]
        qx, qy, qz, qw = (q[..., i] for i in range(4))
        thrust = (p.k_eta * u * u).sum(axis=-1)
        out = np.zeros((*x.shape[:-1], 13, 13))
        out[..., 0:3, 3:6] = np.eye(3)
        dzb = np.stack([  # d(R e3)/d(qx, qy, qz, qw)
            np.stack([2 * qz, 2 * qw, 2 * qx, 2 * qy], axis=-1),
            np.stack([-2 * qw, 2 * qz, 2 * qy, -2 * qx], axis=-1),
            np.stack([-4 * qx, -4 * qy, 0 * qx, 0 * qx], axis=-1),
        ], axis=-2)
        out[..., 3:6, 6:10] = dzb * (thrust / p.mass)[..., None, None]
        out[..., 6:9, 6:9] = -0.5 * skew(w)
        out[..., 6:9, 9] = 0.5 * w
        out[..., 9, 6:9] = -0.5 * w
        out[..., 6:9, 10:13] = 0.5 * (qw[..., None, None] * np.eye(3) + skew(q[..., :3]))
        out[..., 9, 10:13] = -0.5 * q[..., :3]
        jw = w @ p.inertia.T
        out[..., 10:13, 10:13] = -self._inv_inertia @ (skew(w) @ p.inertia - skew(jw))
        return out

    def _dfdu(self, x: FloatArray, u: FloatArray) -> FloatArray:
        p = self.params
        zb = quaternion_to_matrix(x[..., 6:10])[..., :, 2]
        dthrust = 2.0 * p.k_eta * u  # d(rotor thrust_i)/du_i
        out = np.zeros((*x.shape[:-1], 13, p.n_rotors))
        out[..., 3:6, :] = zb[..., :, None] * (dthrust / p.mass)[..., None, :]
        out[..., 10:13, :] = (self._inv_inertia @ p.allocation[1:]) * dthrust[..., None, :]
        return out

    def __repr__(self) -> str:
        return f"Quadrotor({self.params!r})"
