"""RotorPy's ``Multirotor`` and ``SE3Control``, vectorized over a batch of drones in numpy.

The equations are RotorPy 3.0.0's, term by term (``rotorpy/vehicles/multirotor.py``: ``_s_dot_fn``,
``compute_body_wrench`` with aerodynamics on, no ground contact; ``rotorpy/controllers/quadrotor_control.py``:
``SE3Control.update``), over arrays with a leading batch axis. The state vector is RotorPy's (position,
velocity, quaternion ``[i, j, k, w]``, body rates, wind, rotor speeds). One step integrates the ODE over ``dt``
with the commanded rotor speeds held (clipped to the rotors' range), by classical Runge-Kutta 4 in one step,
then renormalizes the quaternion and clips the rotor speeds, as RotorPy's ``step`` does. RotorPy integrates
one drone at a time with scipy's adaptive ``RK45`` (rtol 1e-3); the flown positions of the two agree to
well under a millimetre (``tests/sim/test_batched_flight.py``).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["BatchedQuadrotor"]

FloatArray = NDArray[np.float64]
_G = 9.81


def _rotmat(q: FloatArray) -> FloatArray:
    """Rotation matrices (B, 3, 3) of quaternions ``[i, j, k, w]`` (B, 4), normalized first (as scipy does)."""
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    x, y, z, w = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    r = np.empty((q.shape[0], 3, 3))
    r[:, 0, 0] = 1 - 2 * (y * y + z * z)
    r[:, 0, 1] = 2 * (x * y - z * w)
    r[:, 0, 2] = 2 * (x * z + y * w)
    r[:, 1, 0] = 2 * (x * y + z * w)
    r[:, 1, 1] = 1 - 2 * (x * x + z * z)
    r[:, 1, 2] = 2 * (y * z - x * w)
    r[:, 2, 0] = 2 * (x * z - y * w)
    r[:, 2, 1] = 2 * (y * z + x * w)
    r[:, 2, 2] = 1 - 2 * (x * x + y * y)
    return r


class BatchedQuadrotor:
    """RotorPy's Multirotor under its SE3Control for B drones of one vehicle (a RotorPy ``quad_params`` dict)."""

    def __init__(self, quad_params: dict[str, Any]) -> None:
        d = quad_params
        self.mass = float(d["mass"])
        self.inertia = np.array([[d["Ixx"], d["Ixy"], d["Ixz"]], [d["Ixy"], d["Iyy"], d["Iyz"]],
                                 [d["Ixz"], d["Iyz"], d["Izz"]]], dtype=np.float64)
        self.inv_inertia = np.linalg.inv(self.inertia)
        self.drag = np.array([d.get("c_Dx", 0.0), d.get("c_Dy", 0.0), d.get("c_Dz", 0.0)], dtype=np.float64)
        self.rotor_drag = np.array([d.get("k_d", 0.0), d.get("k_d", 0.0), d.get("k_z", 0.0)], dtype=np.float64)
        self.n_rotors = int(d["num_rotors"])
        self.geometry = np.array([d["rotor_pos"][k] for k in d["rotor_pos"]], dtype=np.float64)  # (n, 3)
        self.rotor_dir = np.asarray(d["rotor_directions"], dtype=np.float64)
        self.speed_min = float(d["rotor_speed_min"])
        self.speed_max = float(d["rotor_speed_max"])
        self.k_eta = float(d["k_eta"])
        self.k_m = float(d["k_m"])
        self.k_h = float(d.get("k_h", 0.0))
        self.k_flap = float(d.get("k_flap", 0.0))
        self.tau_m = float(d["tau_m"])
        self.weight = np.array([0.0, 0.0, -self.mass * _G])
        k = self.k_m / self.k_eta
        f_to_tm = np.vstack((np.ones((1, self.n_rotors)),
                             np.hstack([np.cross(r, np.array([0, 0, 1])).reshape(-1, 1)[0:2] for r in self.geometry]),
                             (k * self.rotor_dir).reshape(1, -1)))
        self.tm_to_f = np.linalg.inv(f_to_tm)
        self.kp_pos = np.array([6.5, 6.5, 15.0])
        self.kd_pos = np.array([4.0, 4.0, 9.0])
        self.kp_att = float(d.get("kp_att", 310))
        self.kd_att = float(d.get("kd_att", 57.0))

    def control(self, s: FloatArray, flat: dict[str, FloatArray]) -> FloatArray:
        """SE3Control's commanded rotor speeds (B, n) for states ``s`` (B, 16 + n) and flat outputs (B, ...)."""
        x, v, q, w = s[:, 0:3], s[:, 3:6], s[:, 6:10], s[:, 10:13]
        f_des = self.mass * (-self.kp_pos * (x - flat["x"]) - self.kd_pos * (v - flat["x_dot"]) + flat["x_ddot"]
                             + np.array([0.0, 0.0, _G]))
        r = _rotmat(q)
        b3 = r[:, :, 2]
        u1 = np.sum(f_des * b3, axis=1)
        b3_des = f_des / np.linalg.norm(f_des, axis=1, keepdims=True)
        yaw = flat["yaw"]
        c1_des = np.stack([np.cos(yaw), np.sin(yaw), np.zeros_like(yaw)], axis=1)
        b2_des = np.cross(b3_des, c1_des)
        b2_des /= np.linalg.norm(b2_des, axis=1, keepdims=True)
        b1_des = np.cross(b2_des, b3_des)
        r_des = np.stack([b1_des, b2_des, b3_des], axis=2)
        s_err = 0.5 * (np.transpose(r_des, (0, 2, 1)) @ r - np.transpose(r, (0, 2, 1)) @ r_des)
        att_err = np.stack([-s_err[:, 1, 2], s_err[:, 0, 2], -s_err[:, 0, 1]], axis=1)
        w_err = w - np.stack([np.zeros_like(yaw), np.zeros_like(yaw), flat["yaw_dot"]], axis=1)
        u2 = (-self.kp_att * att_err - self.kd_att * w_err) @ self.inertia.T + np.cross(w, w @ self.inertia.T)
        tm = np.concatenate([u1[:, None], u2], axis=1)
        thrusts = tm @ self.tm_to_f.T
        speeds = thrusts / self.k_eta
        return np.asarray(np.sign(speeds) * np.sqrt(np.abs(speeds)))

    def s_dot(self, s: FloatArray, cmd: FloatArray) -> FloatArray:
        """RotorPy's ``_s_dot_fn`` for every drone: ``s`` (B, 16 + n), ``cmd`` clipped rotor speeds (B, n)."""
        v, q, w, wind, rot = s[:, 3:6], s[:, 6:10], s[:, 10:13], s[:, 13:16], s[:, 16:]
        r = _rotmat(q)
        out = np.zeros_like(s)
        out[:, 0:3] = v
        q0, q1, q2, q3 = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
        wx, wy, wz = w[:, 0], w[:, 1], w[:, 2]
        # 0.5 G^T w with G = [[q3, q2, -q1, -q0], [-q2, q3, q0, -q1], [q1, -q0, q3, -q2]]
        out[:, 6] = 0.5 * (q3 * wx - q2 * wy + q1 * wz)
        out[:, 7] = 0.5 * (q2 * wx + q3 * wy - q0 * wz)
        out[:, 8] = 0.5 * (-q1 * wx + q0 * wy + q3 * wz)
        out[:, 9] = 0.5 * (-q0 * wx - q1 * wy - q2 * wz)
        air = np.einsum("bji,bj->bi", r, v - wind)  # body-frame airspeed, R^T (v - wind)
        # local airspeed at each rotor: air + w x r_k, shape (B, n, 3)
        local = air[:, None, :] + np.cross(w[:, None, :], self.geometry[None, :, :])
        f = np.zeros((s.shape[0], self.n_rotors, 3))  # T + H per rotor
        f[:, :, 2] = self.k_eta * rot * rot + self.k_h * (local[:, :, 0] ** 2 + local[:, :, 1] ** 2)
        f -= rot[:, :, None] * (self.rotor_drag * local)
        drag = -np.linalg.norm(air, axis=1, keepdims=True) * (self.drag * air)
        m_force = np.sum(np.cross(self.geometry[None, :, :], f), axis=1)
        m_flap = np.zeros((s.shape[0], 3))
        m_flap[:, 0] = np.sum(-self.k_flap * rot * local[:, :, 1], axis=1)
        m_flap[:, 1] = np.sum(self.k_flap * rot * local[:, :, 0], axis=1)
        m_yaw = np.sum(self.rotor_dir * self.k_m * rot * rot, axis=1)
        f_body = np.sum(f, axis=1) + drag
        m_body = m_force + m_flap
        m_body[:, 2] += m_yaw
        out[:, 3:6] = (self.weight + np.einsum("bij,bj->bi", r, f_body)) / self.mass
        iw = w @ self.inertia.T
        out[:, 10:13] = (m_body - np.cross(w, iw)) @ self.inv_inertia.T
        out[:, 16:] = (cmd - rot) / self.tau_m
        return out

    def step(self, s: FloatArray, cmd: FloatArray, dt: float) -> FloatArray:
        """One step of ``dt`` with ``cmd`` held: RK4, then the quaternion renormalized and the rotors clipped."""
        c = np.clip(cmd, self.speed_min, self.speed_max)
        k1 = self.s_dot(s, c)
        k2 = self.s_dot(s + 0.5 * dt * k1, c)
        k3 = self.s_dot(s + 0.5 * dt * k2, c)
        k4 = self.s_dot(s + dt * k3, c)
        out = s + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        out[:, 6:10] /= np.linalg.norm(out[:, 6:10], axis=1, keepdims=True)
        out[:, 16:] = np.clip(out[:, 16:], self.speed_min, self.speed_max)
        return out
