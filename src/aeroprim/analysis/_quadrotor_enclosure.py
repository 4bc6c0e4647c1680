"""The quadrotor + SE3Control closed loop's Jacobian, enclosed over boxes of states and reference values.

The closed loop of :mod:`aeroprim.analysis._quadrotor_certificate` (12 states: position, velocity, attitude
MRP ``s``, body rates ``w``) depends on the state and the reference only through

* the tracking errors ``e_p = p - p_ref``, ``e_v = v - v_ref`` (through ``F_des``),
* the attitude ``s`` and the rates ``w``,
* the reference's acceleration ``a_ref``, yaw and yaw rate,

so a box of those (one per time interval and deviation cell) encloses every Jacobian the loop can have
there. The field is written once, on :class:`~aeroprim.analysis._interval.Dual` numbers (values and
gradients as outward-rounded intervals), so its Jacobian over a box is enclosed soundly, from the formulas
themselves::

    F_des = m (a_ref - kp e_p - kd e_v + g e3),   u1 = F_des . R(s) e3,   b3 = F_des / |F_des|
    b2 = b3 x c1 / |b3 x c1|,  c1 = (cos yaw, sin yaw, 0),   R_d = [b2 x b3, b2, b3]
    e_R = vee(R_d^T R - R^T R_d) / 2,   e_w = w - (0, 0, yaw')
    p' = v,   v' = (u1 / m) R e3 - g e3,   s' = ((1 - |s|^2) w + 2 s x w + 2 s (s . w)) / 4
    w' = J^-1 (u2 - w x J w) = -kR e_R - kw e_w      (u2 = J (-kR e_R - kw e_w) + w x J w)

``R(s) = I + (8 [s]x^2 + 4 (1 - |s|^2) [s]x) / (1 + |s|^2)^2``. The rotor thrusts the controller asks for,
``A^-1 (u1, u2)``, are enclosed from the same values (``u2`` is formed with ``w x J w``), so saturation is
checked over the box too.

With :attr:`SE3Gains.rotors` the loop is RotorPy's ``Multirotor`` (16 states for four rotors): the rotor speeds
``W`` (states ``W / unit``, :attr:`~aeroprim.analysis._rotor_model.RotorModel.unit`) follow the commanded ones
through the motors' lag, and the body feels the wrench of the actual speeds and the rotor drag
(:func:`aeroprim.analysis._rotor_model.body_wrench`, the velocity in body axes ``R^T v``)::

    W' = (sqrt(A^-1 (u1, u2) / k_eta) - W) / tau,   v' = R F_body(R^T v, w, W) / m - g e3,
    w' = J^-1 (M_body(R^T v, w, W) - w x J w)

(the square root needs every commanded thrust positive over the box: else refused, RotorPy would clip there).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from aeroprim._errors import ValidationError
from aeroprim.analysis._interval import Dual, Dual2, Interval
from aeroprim.analysis._rotor_model import RotorModel, body_wrench

__all__ = ["LoopEnclosure", "SE3Gains", "enclose_hessian", "enclose_loop"]

FloatArray = NDArray[np.float64]
Vec = list[Dual]


@dataclass(frozen=True)
class SE3Gains:
    """SE3Control's gains and the vehicle's constants the closed loop uses.

    Attributes
    ----------
    kp, kd : tuple of 3 floats
        Position and velocity gains, 1/s^2 and 1/s.
    kr, kw : float
        Attitude and rate gains, 1/s^2 and 1/s.
    mass : float
        kg.
    gravity : float
        m/s^2.
    inertia : tuple of 9 floats
        Row-major 3x3, kg m^2.
    to_thrusts : tuple of floats
        Row-major ``A^-1`` (n_rotors x 4): rotor thrusts from ``(u1, u2)``.
    rotors : RotorModel, optional
        With it, the loop is RotorPy's ``Multirotor`` (:mod:`aeroprim.analysis._rotor_model`): 12 + n_rotors
        states (the rotor speeds last), the commanded thrusts reach the body through the motors' lag and the
        rotor drag; without, the rigid body gets ``(u1, u2)`` as commanded (12 states).
    """

    kp: tuple[float, float, float]
    kd: tuple[float, float, float]
    kr: float
    kw: float
    mass: float
    gravity: float
    inertia: tuple[float, ...]
    to_thrusts: tuple[float, ...]
    rotors: RotorModel | None = None

    @property
    def n_states(self) -> int:
        """12, plus the rotor speeds with :attr:`rotors`."""
        return 12 + (self.rotors.n if self.rotors is not None else 0)

    @staticmethod
    def of(params: Any, gains: dict[str, Any], rotors: RotorModel | None = None) -> SE3Gains:
        """From :class:`~aeroprim.systems.QuadrotorParams` and RotorPy's gains (``kp_pos`` ...)."""
        inv = np.linalg.inv(np.asarray(params.allocation, dtype=np.float64))
        kp = tuple(float(v) for v in gains["kp_pos"])
        kd = tuple(float(v) for v in gains["kd_pos"])
        return SE3Gains(kp=(kp[0], kp[1], kp[2]), kd=(kd[0], kd[1], kd[2]), kr=float(gains["kp_att"]),
                        kw=float(gains["kd_att"]), mass=float(params.mass), gravity=float(params.gravity),
                        inertia=tuple(np.asarray(params.inertia, float).reshape(-1).tolist()),
                        to_thrusts=tuple(inv.reshape(-1).tolist()), rotors=rotors)


@dataclass(frozen=True, eq=False)
class LoopEnclosure:
    """Enclosures over boxes (leading shape ``B``).

    Attributes
    ----------
    jacobian : Interval
        ``dF/dx`` bounds, shape (B, 12, 12).
    field : Interval
        ``F`` bounds, shape (B, 12) (with ``p' = v``: needs ``v`` itself, so rows 0-2 hold ``v_ref + e_v``).
    rotor_thrusts : Interval
        Thrusts asked of the rotors, N, shape (B, n_rotors).
    """

    jacobian: Interval
    field: Interval
    rotor_thrusts: Interval


def _cross(a: Vec, b: Vec) -> Vec:
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def _dot(a: Vec, b: Vec) -> Dual:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _rotation(s: Vec) -> list[Vec]:
    """Columns of ``R(s)``: ``R[:, j]`` as 3 duals each."""
    n2 = s[0].sqr() + s[1].sqr() + s[2].sqr()
    den = (n2 + 1.0).sqr()
    a = den.recip() * 8.0
    b = (1.0 - n2) * 4.0 / den
    zero = s[0] * 0.0
    k = [[zero, -s[2], s[1]], [s[2], zero, -s[0]], [-s[1], s[0], zero]]
    cols: list[Vec] = []
    for j in range(3):
        col = []
        for i in range(3):
            entry = a * (s[i] * s[j]) + b * k[i][j]
            if i == j:
                entry = entry - a * n2 + 1.0
            col.append(entry)
        cols.append(col)
    return cols


def _stack_grads(rows: Vec) -> Interval:
    return Interval(np.stack([r.grad.lo for r in rows], axis=-2), np.stack([r.grad.hi for r in rows], axis=-2))


def _stack_vals(rows: Vec) -> Interval:
    return Interval(np.stack([r.val.lo for r in rows], axis=-1), np.stack([r.val.hi for r in rows], axis=-1))


def _terms(gains: SE3Gains, x: list[Any], a_ref: Any, v_ref: Any, yaw: Any,
           yaw_dot: Any) -> tuple[list[Any], list[Any]]:
    """The field's 12 rows and the rotor thrusts, on numbers ``x`` (12 :class:`Dual` or :class:`Dual2`); the
    reference as :class:`Interval` (``a_ref[..., i]``), or as numbers of the same kind (a derivative along a
    curve, :mod:`aeroprim.analysis._nominal_enclosure`)."""
    ep, ev, ss, ww = x[0:3], x[3:6], x[6:9], x[9:12]
    m, g = gains.mass, gains.gravity
    f_des = [(ep[i] * (-gains.kp[i]) - ev[i] * gains.kd[i] + a_ref[..., i] + (g if i == 2 else 0.0)) * m
             for i in range(3)]
    rot = _rotation(ss)
    u1 = _dot(f_des, rot[2])
    # b3 = F_des / |F_des| depends on F_des's direction only: written in the tilt ratios q = F_xy / F_z
    # (F_z > 0 in the tube), an enclosure does not see the (cancelling) dependence on |F_des|
    if np.any(np.asarray(f_des[2].val.lo) <= 0.0):  # b3 would point down (or be undefined): refuse, do not flip
        raise ValidationError(
            "the rotor thrust demand would have to be zero or negative somewhere in the tube (F_des_z <= 0: the "
            "maneuver plus the feedback over the deviation box asks for more downward acceleration than gravity "
            "gives); the SE3 law's attitude is undefined there")
    inv_z = f_des[2].recip()
    q = [f_des[0] * inv_z, f_des[1] * inv_z]
    inv_norm = (q[0].sqr() + q[1].sqr() + 1.0).sqrt().recip()
    b3 = [q[0] * inv_norm, q[1] * inv_norm, inv_norm]
    cy, sy = yaw.cos(), yaw.sin()
    b2r = [q[0] * 0.0 - sy, q[0] * 0.0 + cy, q[0] * sy - q[1] * cy]  # (q, 1) x c1, parallel to b3 x c1
    inv2 = _dot(b2r, b2r).sqrt().recip()
    b2 = [c * inv2 for c in b2r]
    b1 = _cross(b2, b3)
    bd = [b1, b2, b3]

    def e(i: int, j: int) -> Any:
        return (_dot(bd[i], rot[j]) - _dot(rot[i], bd[j])) * 0.5

    e_r = [-e(1, 2), e(0, 2), -e(0, 1)]
    e_w = [ww[0], ww[1], ww[2] - yaw_dot]
    wdot = [e_r[i] * (-gains.kr) - e_w[i] * gains.kw for i in range(3)]
    n2 = ss[0].sqr() + ss[1].sqr() + ss[2].sqr()
    sxw = _cross(ss, ww)
    sw = _dot(ss, ww)
    sdot = [((1.0 - n2) * ww[i] + sxw[i] * 2.0 + ss[i] * sw * 2.0) * 0.25 for i in range(3)]
    pdot = [ev[i] + v_ref[..., i] for i in range(3)]
    inertia = np.asarray(gains.inertia).reshape(3, 3)

    def times(mat: FloatArray, vec: list[Any], i: int) -> Any:
        return sum((vec[k] * float(mat[i, k]) for k in range(1, mat.shape[1])), vec[0] * float(mat[i, 0]))

    jw = [times(inertia, ww, i) for i in range(3)]
    wxjw = _cross(ww, jw)
    u2 = [times(inertia, wdot, i) + wxjw[i] for i in range(3)]
    a_inv = np.asarray(gains.to_thrusts).reshape(-1, 4)
    thrusts = [times(a_inv, [u1, *u2], r) for r in range(a_inv.shape[0])]
    rm = gains.rotors
    if rm is None:
        vdot = [rot[2][i] * u1 / m - (g if i == 2 else 0.0) for i in range(3)]
        return pdot + vdot + sdot + wdot, thrusts
    # RotorPy's Multirotor: the speeds commanded (sqrt of the commanded thrusts, unclipped inside the tube)
    # lag by tau; the body feels the rotors' actual speeds x[12:] and their drag (no wind)
    if any(np.any(np.asarray(f.val.lo) <= 0.0) for f in thrusts):
        raise ValidationError(
            "a rotor's commanded thrust may be zero or negative somewhere in the tube: RotorPy clips its speed "
            "command at the rotors' minimum there, which the certified (unclipped) loop does not have")
    speeds = [w_i * rm.unit for w_i in x[12:]]  # the states are W / unit
    cmd = [(f * (1.0 / rm.k_eta)).sqrt() for f in thrusts]
    wsp = [(cmd[i] - speeds[i]) * (1.0 / (rm.tau * rm.unit)) for i in range(rm.n)]
    v_abs = [ev[i] + v_ref[..., i] for i in range(3)]
    v_body = [_dot(rot[j], v_abs) for j in range(3)]
    force, moment = body_wrench(rm, v_body, list(ww), speeds)
    vdot = [(rot[0][i] * force[0] + rot[1][i] * force[1] + rot[2][i] * force[2]) * (1.0 / m)
            - (g if i == 2 else 0.0) for i in range(3)]
    inv_inertia = np.linalg.inv(inertia)
    torque = [moment[i] - wxjw[i] for i in range(3)]
    wdot_actual = [times(inv_inertia, torque, i) for i in range(3)]
    return pdot + vdot + sdot + wdot_actual + wsp, thrusts


def _state_box(e_p: Interval, e_v: Interval, s: Interval, w: Interval, speeds: Interval | None = None) -> Interval:
    parts = [e_p, e_v, s, w] if speeds is None else [e_p, e_v, s, w, speeds]
    return Interval(np.concatenate([b.lo for b in parts], axis=-1), np.concatenate([b.hi for b in parts], axis=-1))


def _exact_position_rows(jac: Interval) -> Interval:
    """``p' = v``: rows 0-2 of the Jacobian are exactly ``[0 I 0 0]``."""
    exact = np.zeros((*jac.lo.shape[:-2], 3, jac.lo.shape[-1]))
    exact[..., 3:6] = np.eye(3)
    return Interval(np.concatenate([exact, jac.lo[..., 3:, :]], -2), np.concatenate([exact, jac.hi[..., 3:, :]], -2))


def enclose_loop(
    gains: SE3Gains, e_p: Interval, e_v: Interval, s: Interval, w: Interval, a_ref: Interval, v_ref: Interval,
    yaw: Interval, yaw_dot: Interval, speeds: Interval | None = None,
) -> LoopEnclosure:
    """Enclose the closed loop's Jacobian, field and rotor thrusts over boxes.

    Parameters
    ----------
    gains : SE3Gains
    e_p, e_v, s, w, a_ref, v_ref : Interval
        Bounds of shape (B, 3): position and velocity errors (m, m/s), MRP, body rates (rad/s), the
        reference's acceleration and velocity (m/s^2, m/s).
    yaw, yaw_dot : Interval
        Bounds of shape (B,): the reference's yaw and yaw rate (rad, rad/s).
    speeds : Interval, optional
        Bounds of shape (B, n_rotors): the rotor speeds (rad/s), the states after the rates when ``gains.rotors``.

    Returns
    -------
    LoopEnclosure
    """
    x = Dual.seed(_state_box(e_p, e_v, s, w, speeds))
    rows, thrusts = _terms(gains, x, a_ref, v_ref, yaw, yaw_dot)
    return LoopEnclosure(jacobian=_exact_position_rows(_stack_grads(rows)), field=_stack_vals(rows),
                         rotor_thrusts=_stack_vals(thrusts))


def enclose_hessian(
    gains: SE3Gains, e_p: Interval, e_v: Interval, s: Interval, w: Interval, a_ref: Interval, v_ref: Interval,
    yaw: Interval, yaw_dot: Interval, speeds: Interval | None = None,
) -> Interval:
    """Enclose the second derivatives ``d^2 F_i / dx_j dx_k`` over boxes (arguments as :func:`enclose_loop`).

    Returns
    -------
    Interval
        Shape (B, n, n, n) (``n = gains.n_states``): ``[..., i, j, k]``; rows 0-2 (``p' = v``) are exactly 0.
    """
    x = Dual2.seed(_state_box(e_p, e_v, s, w, speeds))
    rows, _ = _terms(gains, x, a_ref, v_ref, yaw, yaw_dot)
    lo = np.stack([r.hess.lo for r in rows], axis=-3)
    hi = np.stack([r.hess.hi for r in rows], axis=-3)
    lo[..., :3, :, :] = 0.0
    hi[..., :3, :, :] = 0.0
    return Interval(lo, hi)
