"""The quadrotor under RotorPy's SE3Control as a vector field in reduced attitude coordinates (MRP), batched.

States ``x = (p, v, s, w[, W])``: position and velocity (world ENU), the attitude's modified Rodrigues parameters
``s = q_v / (1 + q_w)``, body rates, and, with the rotor model (:mod:`aeroprim.analysis._rotor_model`), the rotor
speeds ``W`` of RotorPy's ``Multirotor`` (motor lag, rotor drag). This is the field the certificate's nominal is
integrated on and the tests compare against RotorPy; its enclosures are :mod:`aeroprim.analysis._quadrotor_enclosure`.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from aeroprim.analysis._rotor_model import RotorModel, body_wrench

__all__ = ["SE3ClosedLoop", "mrp_to_matrix", "quaternion_to_mrp"]

FloatArray = NDArray[np.float64]


def _skew(v: FloatArray) -> FloatArray:
    out = np.zeros((*v.shape[:-1], 3, 3))
    out[..., 0, 1], out[..., 0, 2], out[..., 1, 2] = -v[..., 2], v[..., 1], -v[..., 0]
    out[..., 1, 0], out[..., 2, 0], out[..., 2, 1] = v[..., 2], -v[..., 1], v[..., 0]
    return out


def _cross(a: FloatArray, b: FloatArray) -> FloatArray:
    """``a x b`` over the last axis (broadcast), faster than ``np.cross`` for small batches."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def mrp_to_matrix(s: FloatArray) -> FloatArray:
    """Rotation matrices (body -> world) of MRPs ``s = q_v / (1 + q_w)``: (..., 3) -> (..., 3, 3)."""
    s = np.asarray(s, dtype=np.float64)
    n2 = np.sum(s * s, axis=-1)[..., None, None]
    k = _skew(s)
    return np.asarray(np.eye(3) + (8.0 * k @ k + 4.0 * (1.0 - n2) * k) / (1.0 + n2) ** 2)


def quaternion_to_mrp(q: FloatArray) -> FloatArray:
    """MRPs of unit quaternions ``[qx, qy, qz, qw]`` (the short way: ``q_w >= 0``): (..., 4) -> (..., 3)."""
    q = np.asarray(q, dtype=np.float64)
    q = np.where(q[..., 3:] < 0, -q, q)
    return np.asarray(q[..., :3] / (1.0 + q[..., 3:]))


class SE3ClosedLoop:
    """The closed loop's vector field ``F(x, t)`` on the ``n`` reduced states, batched over x (..., n).

    ``n = 12`` for the rigid body given the wrench as commanded; ``12 + n_rotors`` with ``rotors`` (RotorPy's
    ``Multirotor``: the commanded speeds ``clip(sign(f) sqrt(|f| / k_eta))`` reached through the lag ``tau``;
    the rotor-speed states are ``W / rotors.unit``, the speed relative to hover).
    """

    def __init__(self, params: Any, reference: Any, gains: dict[str, Any], rotors: RotorModel | None = None) -> None:
        self.p, self.ref, self.rotors = params, reference, rotors
        self.n = 12 + (rotors.n if rotors is not None else 0)
        self.kp, self.kd = np.asarray(gains["kp_pos"], float), np.asarray(gains["kd_pos"], float)
        self.kr, self.kw = float(gains["kp_att"]), float(gains["kd_att"])
        self.inertia = np.asarray(params.inertia, dtype=np.float64)
        self.inv_inertia = np.linalg.inv(self.inertia)
        self.to_thrusts = np.linalg.inv(np.asarray(params.allocation, dtype=np.float64))

    def reference(self, t: FloatArray | float) -> dict[str, FloatArray]:
        """The flat outputs at times ``t`` (shape (...)), each of shape (..., 3) or (...)."""
        tt = np.asarray(t, dtype=np.float64)
        rows = [self.ref.update(float(v)) for v in tt.reshape(-1)]
        return {k: np.asarray([r[k] for r in rows], dtype=np.float64).reshape(tt.shape + np.shape(rows[0][k]))
                for k in ("x", "x_dot", "x_ddot", "yaw", "yaw_dot")}

    def wrench(self, x: FloatArray, r: dict[str, FloatArray]) -> FloatArray:
        """SE3Control's (u1, u2) at states x (..., n) with flat outputs ``r`` (broadcast): (..., 4), N and N m."""
        p, v, s, w = x[..., 0:3], x[..., 3:6], x[..., 6:9], x[..., 9:12]
        m, g = self.p.mass, self.p.gravity
        f_des = m * (r["x_ddot"] - self.kp * (p - r["x"]) - self.kd * (v - r["x_dot"]) + np.array([0.0, 0.0, g]))
        rot = mrp_to_matrix(s)
        u1 = np.sum(f_des * rot[..., :, 2], axis=-1)
        b3 = f_des / np.linalg.norm(f_des, axis=-1, keepdims=True)
        yaw = np.asarray(r["yaw"])
        c1 = np.stack([np.cos(yaw), np.sin(yaw), np.zeros_like(yaw)], axis=-1)
        b2 = _cross(b3, c1)
        b2 = b2 / np.linalg.norm(b2, axis=-1, keepdims=True)
        rd = np.stack([_cross(b2, b3), b2, b3], axis=-1)
        e = 0.5 * (np.swapaxes(rd, -1, -2) @ rot - np.swapaxes(rot, -1, -2) @ rd)
        e_r = np.stack([-e[..., 1, 2], e[..., 0, 2], -e[..., 0, 1]], axis=-1)
        yaw_dot = np.asarray(r["yaw_dot"])
        e_w = w - np.stack([np.zeros_like(yaw_dot), np.zeros_like(yaw_dot), yaw_dot], axis=-1)
        jw = w @ self.inertia.T
        u2 = (-self.kr * e_r - self.kw * e_w) @ self.inertia.T + _cross(w, jw)
        return np.concatenate([u1[..., None], u2], axis=-1)

    def rotor_thrusts(self, x: FloatArray, r: dict[str, FloatArray]) -> FloatArray:
        """What the controller asks each rotor for, N: (..., n) -> (..., n_rotors)."""
        return np.asarray(self.wrench(x, r) @ self.to_thrusts.T)

    def commanded_speeds(self, x: FloatArray, r: dict[str, FloatArray]) -> FloatArray:
        """RotorPy's rotor speed command, rad/s: ``clip(sign(f) sqrt(|f| / k_eta), min, max)``, (..., n_rotors)."""
        rm = self.rotors
        assert rm is not None
        f = self.rotor_thrusts(x, r) / rm.k_eta
        return np.asarray(np.clip(np.sign(f) * np.sqrt(np.abs(f)), rm.speed_min, rm.speed_max))

    def field(self, x: FloatArray, r: dict[str, FloatArray]) -> FloatArray:
        """``F`` at states x (..., n) with flat outputs ``r``: (..., n)."""
        x = np.asarray(x, dtype=np.float64)
        v, s, w = x[..., 3:6], x[..., 6:9], x[..., 9:12]
        rot = mrp_to_matrix(s)
        n2 = np.sum(s * s, axis=-1, keepdims=True)
        sdot = 0.25 * ((1.0 - n2) * w + 2.0 * _cross(s, w) + 2.0 * s * np.sum(s * w, axis=-1, keepdims=True))
        wxjw = _cross(w, w @ self.inertia.T)
        if self.rotors is None:
            u = self.wrench(x, r)
            vdot = rot[..., :, 2] * (u[..., :1] / self.p.mass)
            vdot[..., 2] -= self.p.gravity
            wdot = (u[..., 1:] - wxjw) @ self.inv_inertia.T
            return np.concatenate([v, vdot, sdot, wdot], axis=-1)
        rm = self.rotors
        speeds = x[..., 12:] * rm.unit  # the states are W / unit
        wsp = (self.commanded_speeds(x, r) - speeds) / (rm.tau * rm.unit)
        v_body = np.einsum("...ji,...j->...i", rot, v)  # R^T v (no wind)
        force, moment = body_wrench(rm, [v_body[..., i] for i in range(3)], [w[..., i] for i in range(3)],
                                    [speeds[..., i] for i in range(rm.n)])
        f_body = np.stack(np.broadcast_arrays(*force), axis=-1)
        m_body = np.stack(np.broadcast_arrays(*moment), axis=-1)
        vdot = np.einsum("...ij,...j->...i", rot, f_body) / self.p.mass
        vdot[..., 2] -= self.p.gravity
        wdot = (m_body - wxjw) @ self.inv_inertia.T
        return np.concatenate([v, vdot, sdot, wdot, wsp], axis=-1)

    def f(self, x: FloatArray, t: float) -> FloatArray:
        """``F(x, t)``: (..., n) -> (..., n)."""
        return self.field(x, self.reference(float(t)))

    def jac(self, x: FloatArray, r: dict[str, FloatArray], step: float = 1e-6) -> FloatArray:
        """``dF/dx`` by central differences at x (..., n) with flat outputs ``r`` (leading shape ...):
        (..., n, n)."""
        x = np.asarray(x, dtype=np.float64)
        n = self.n
        h = step * (1.0 + np.abs(x))  # (..., n)
        pert = h[..., None, :] * np.eye(n)  # (..., n, n): row j perturbs component j
        xs = np.concatenate([x[..., None, :] + pert, x[..., None, :] - pert], axis=-2)  # (..., 2n, n)
        rr = {k: (v[..., None] if k in ("yaw", "yaw_dot") else v[..., None, :]) for k, v in r.items()}  # over the 2n
        fs = self.field(xs, rr)
        diff = (fs[..., :n, :] - fs[..., n:, :]) / (2.0 * h[..., :, None])  # (..., j, i) = dF_i / dx_j
        return np.asarray(np.swapaxes(diff, -1, -2))
