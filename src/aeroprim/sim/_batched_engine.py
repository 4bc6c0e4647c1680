"""RotorPy's ``Multirotor`` and ``SE3Control``, vectorized over a batch of drones in numpy.

The equations are RotorPy 3.0.0's, term by term (``rotorpy/vehicles/multirotor.py``: ``_s_dot_fn``,
``compute_body_wrench`` with aerodynamics on, no ground contact; ``rotorpy/controllers/quadrotor_control.py``:
``SE3Control.update``), over a batch of drones. The state vector is RotorPy's (position,
velocity, quaternion ``[i, j, k, w]``, body rates, wind, rotor speeds). One step integrates the ODE over ``dt``
with the commanded rotor speeds held (clipped to the rotors' range), by classical Runge-Kutta 4 in one step,
then renormalizes the quaternion and clips the rotor speeds, as RotorPy's ``step`` does. RotorPy integrates
one drone at a time with scipy's adaptive ``RK45`` (rtol 1e-3); the flown positions of the two agree to
well under a millimetre (``tests/sim/test_batched_flight.py``).

Inside, every term is a (B,) row of the transposed state (16 + n, B), written out component by component:
``np.cross``, ``einsum`` and (B, 3, 3) products over short trailing axes spent most of a batch's time in
per-call overhead and strided temporaries (RK4 step: 4.6 against 11.4 ms for 2,400 drones, 0.85 against
1.5 ms for 100; the same values to 1e-15).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["BatchedQuadrotor"]

FloatArray = NDArray[np.float64]
_G = 9.81


def _rotmat_t(q: FloatArray) -> FloatArray:
    """Rotation matrices (3, 3, B) of quaternions ``[i, j, k, w]`` (4, B), normalized first (as scipy does)."""
    q = q / np.sqrt(np.sum(q * q, axis=0))
    x, y, z, w = q[0], q[1], q[2], q[3]
    r = np.empty((3, 3, q.shape[1]))
    r[0, 0] = 1 - 2 * (y * y + z * z)
    r[0, 1] = 2 * (x * y - z * w)
    r[0, 2] = 2 * (x * z + y * w)
    r[1, 0] = 2 * (x * y + z * w)
    r[1, 1] = 1 - 2 * (x * x + z * z)
    r[1, 2] = 2 * (y * z - x * w)
    r[2, 0] = 2 * (x * z - y * w)
    r[2, 1] = 2 * (y * z + x * w)
    r[2, 2] = 1 - 2 * (x * x + y * y)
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
        """SE3Control's commanded rotor speeds (B, n) for states ``s`` (B, 16 + n) and flat outputs (B, ...).

        Component by component on (B,) rows (as :meth:`_s_dot_t`), the terms of RotorPy's ``SE3Control.update``.
        """
        st = np.ascontiguousarray(s[:, :13].T)
        x_ref, v_ref, a_ref = flat["x"].T, flat["x_dot"].T, flat["x_ddot"].T
        m = self.mass
        f = [m * (-self.kp_pos[i] * (st[i] - x_ref[i]) - self.kd_pos[i] * (st[3 + i] - v_ref[i]) + a_ref[i]
                  + (_G if i == 2 else 0.0)) for i in range(3)]
        r = _rotmat_t(st[6:10])
        u1 = f[0] * r[0, 2] + f[1] * r[1, 2] + f[2] * r[2, 2]  # f_des . b3
        norm = np.sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2])
        b3 = [f[0] / norm, f[1] / norm, f[2] / norm]
        yaw = flat["yaw"]
        c1 = [np.cos(yaw), np.sin(yaw), np.zeros_like(yaw)]
        b2 = [b3[1] * c1[2] - b3[2] * c1[1], b3[2] * c1[0] - b3[0] * c1[2], b3[0] * c1[1] - b3[1] * c1[0]]
        n2 = np.sqrt(b2[0] * b2[0] + b2[1] * b2[1] + b2[2] * b2[2])
        b2 = [b2[0] / n2, b2[1] / n2, b2[2] / n2]
        b1 = [b2[1] * b3[2] - b2[2] * b3[1], b2[2] * b3[0] - b2[0] * b3[2], b2[0] * b3[1] - b2[1] * b3[0]]
        rd = (b1, b2, b3)  # the columns of R_des

        def rtr(a: int, b: int) -> FloatArray:  # (R_des^T R - R^T R_des)[a, b]
            return (rd[a][0] * r[0, b] + rd[a][1] * r[1, b] + rd[a][2] * r[2, b]
                    - (r[0, a] * rd[b][0] + r[1, a] * rd[b][1] + r[2, a] * rd[b][2]))

        att = (-0.5 * rtr(1, 2), 0.5 * rtr(0, 2), -0.5 * rtr(0, 1))
        w = (st[10], st[11], st[12])
        w_err = (w[0], w[1], w[2] - flat["yaw_dot"])
        e = [-self.kp_att * att[i] - self.kd_att * w_err[i] for i in range(3)]
        i_ = self.inertia
        ie = [i_[k, 0] * e[0] + i_[k, 1] * e[1] + i_[k, 2] * e[2] for k in range(3)]
        iw = [i_[k, 0] * w[0] + i_[k, 1] * w[1] + i_[k, 2] * w[2] for k in range(3)]
        u2 = (ie[0] + (w[1] * iw[2] - w[2] * iw[1]), ie[1] + (w[2] * iw[0] - w[0] * iw[2]),
              ie[2] + (w[0] * iw[1] - w[1] * iw[0]))
        tm = (u1, *u2)
        t = self.tm_to_f
        speeds = np.stack([t[k, 0] * tm[0] + t[k, 1] * tm[1] + t[k, 2] * tm[2] + t[k, 3] * tm[3]
                           for k in range(t.shape[0])], axis=1) / self.k_eta
        return np.asarray(np.sign(speeds) * np.sqrt(np.abs(speeds)))

    def s_dot(self, s: FloatArray, cmd: FloatArray) -> FloatArray:
        """RotorPy's ``_s_dot_fn`` for every drone: ``s`` (B, 16 + n), ``cmd`` clipped rotor speeds (B, n)."""
        return np.ascontiguousarray(self._s_dot_t(np.ascontiguousarray(s.T), np.ascontiguousarray(cmd.T)).T)

    def _s_dot_t(self, st: FloatArray, ct: FloatArray) -> FloatArray:
        """:meth:`s_dot` on the transposed layout: ``st`` (16 + n, B), ``ct`` (n, B); every term a (B,) row.

        Component by component (no ``np.cross``/``einsum`` over short trailing axes, whose per-call overhead was
        most of a batch's time): the same terms as RotorPy's ``_s_dot_fn``.
        """
        vx, vy, vz = st[3], st[4], st[5]
        q0, q1, q2, q3 = st[6], st[7], st[8], st[9]
        wx, wy, wz = st[10], st[11], st[12]
        rot = st[16:]
        out = np.empty_like(st)
        out[0:3] = st[3:6]
        # 0.5 G^T w with G = [[q3, q2, -q1, -q0], [-q2, q3, q0, -q1], [q1, -q0, q3, -q2]]
        out[6] = 0.5 * (q3 * wx - q2 * wy + q1 * wz)
        out[7] = 0.5 * (q2 * wx + q3 * wy - q0 * wz)
        out[8] = 0.5 * (-q1 * wx + q0 * wy + q3 * wz)
        out[9] = 0.5 * (-q0 * wx - q1 * wy - q2 * wz)
        r = _rotmat_t(st[6:10])  # (3, 3, B)
        dvx, dvy, dvz = vx - st[13], vy - st[14], vz - st[15]
        ax = r[0, 0] * dvx + r[1, 0] * dvy + r[2, 0] * dvz  # body-frame airspeed, R^T (v - wind)
        ay = r[0, 1] * dvx + r[1, 1] * dvy + r[2, 1] * dvz
        az = r[0, 2] * dvx + r[1, 2] * dvy + r[2, 2] * dvz
        g = self.geometry
        # local airspeed at each rotor: air + w x r_k, each (n, B)
        lx = ax + (wy * g[:, 2:3] - wz * g[:, 1:2])
        ly = ay + (wz * g[:, 0:1] - wx * g[:, 2:3])
        lz = az + (wx * g[:, 1:2] - wy * g[:, 0:1])
        fx = -(rot * (self.rotor_drag[0] * lx))  # T + H per rotor: thrust, then rotor drag
        fy = -(rot * (self.rotor_drag[1] * ly))
        fz = (self.k_eta * rot * rot + self.k_h * (lx ** 2 + ly ** 2)) - rot * (self.rotor_drag[2] * lz)
        speed = np.sqrt(ax * ax + ay * ay + az * az)
        fbx = fx.sum(axis=0) - speed * (self.drag[0] * ax)
        fby = fy.sum(axis=0) - speed * (self.drag[1] * ay)
        fbz = fz.sum(axis=0) - speed * (self.drag[2] * az)
        gx, gy, gz = g[:, 0:1], g[:, 1:2], g[:, 2:3]
        mx = (gy * fz - gz * fy).sum(axis=0) + (-self.k_flap * rot * ly).sum(axis=0)
        my = (gz * fx - gx * fz).sum(axis=0) + (self.k_flap * rot * lx).sum(axis=0)
        mz = (gx * fy - gy * fx).sum(axis=0) + (self.rotor_dir[:, None] * self.k_m * rot * rot).sum(axis=0)
        out[3] = (self.weight[0] + (r[0, 0] * fbx + r[0, 1] * fby + r[0, 2] * fbz)) / self.mass
        out[4] = (self.weight[1] + (r[1, 0] * fbx + r[1, 1] * fby + r[1, 2] * fbz)) / self.mass
        out[5] = (self.weight[2] + (r[2, 0] * fbx + r[2, 1] * fby + r[2, 2] * fbz)) / self.mass
        i, ii = self.inertia, self.inv_inertia
        iwx = i[0, 0] * wx + i[0, 1] * wy + i[0, 2] * wz
        iwy = i[1, 0] * wx + i[1, 1] * wy + i[1, 2] * wz
        iwz = i[2, 0] * wx + i[2, 1] * wy + i[2, 2] * wz
        tx = mx - (wy * iwz - wz * iwy)
        ty = my - (wz * iwx - wx * iwz)
        tz = mz - (wx * iwy - wy * iwx)
        out[10] = ii[0, 0] * tx + ii[0, 1] * ty + ii[0, 2] * tz
        out[11] = ii[1, 0] * tx + ii[1, 1] * ty + ii[1, 2] * tz
        out[12] = ii[2, 0] * tx + ii[2, 1] * ty + ii[2, 2] * tz
        out[13:16] = 0.0
        out[16:] = (ct - rot) / self.tau_m
        return out

    def step(self, s: FloatArray, cmd: FloatArray, dt: float) -> FloatArray:
        """One step of ``dt`` with ``cmd`` held: RK4, then the quaternion renormalized and the rotors clipped."""
        st = np.ascontiguousarray(s.T)
        c = np.ascontiguousarray(np.clip(cmd, self.speed_min, self.speed_max).T)
        k1 = self._s_dot_t(st, c)
        k2 = self._s_dot_t(st + 0.5 * dt * k1, c)
        k3 = self._s_dot_t(st + 0.5 * dt * k2, c)
        k4 = self._s_dot_t(st + dt * k3, c)
        out = st + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        out[6:10] /= np.sqrt(np.sum(out[6:10] * out[6:10], axis=0))
        out[16:] = np.clip(out[16:], self.speed_min, self.speed_max)
        return np.ascontiguousarray(out.T)
