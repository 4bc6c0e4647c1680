"""The quadrotor under its SE(3) controller along a primitive, certified in reduced attitude coordinates.

The closed loop certified is the rigid body of :class:`aeroprim.systems.Quadrotor` with RotorPy's
``SE3Control`` (Lee, Leok & McClamroch 2010; RotorPy's gains, read from the installed package) tracking the
primitive's exact flat outputs (:class:`aeroprim.sim.PrimitiveTrajectory`)::

    p' = v,   v' = -g e3 + (u1 / m) R e3,   R' = R [w]x,   w' = J^-1 (u2 - w x J w)
    u1 = F_des . R e3,   F_des = m (a_ref - kp (p - p_ref) - kd (v - v_ref) + g e3)
    u2 = J (-kR e_R - kw (w - w_des)) + w x J w,   e_R = vee(R_des^T R - R^T R_des) / 2,   w_des = (0, 0, yaw')

The attitude is in modified Rodrigues parameters (MRP) ``s = q_v / (1 + q_w)``, a minimal parametrization
(12 states: p, v, s, w) whose kinematics ``s' = ((1 - |s|^2) I + 2 [s]x + 2 s s^T) w / 4`` are smooth for
rotations below 360 deg; the quaternion's norm direction, along which no metric contracts, is gone.

**Region.** The Jacobian of the closed loop is taken (central differences) at the nominal closed-loop
trajectory and at states displaced from it by the corners and the axis points of the deviation box
:class:`DeviationBox` (position, velocity, attitude and rate deviations) at every sample time; one constant
metric ``M`` is searched over all of them (SDP), and the rate is the worst over every displaced copy of the
trajectory, with the bound between sample times. The region certified is the tube of deviations whose
``M``-norm is below ``rho`` = the largest ``M``-ellipsoid inside the box (``region_low``/``region_high``
give the box): an initial state within it stays within it (the loop contracts towards the nominal). Motor lag
and RotorPy's aerodynamic drag are not in the model; rotors must not saturate (checked at every sample).

**Rigour.** As for the other closed loops: the metric and the sampled rate are re-verified from ``M`` alone
(:func:`~aeroprim.analysis.verify_metric`); the box is sampled (corners and axes), not enclosed by interval
arithmetic, and the bound between sample times rests on an estimated Lipschitz constant, so the certificate is
not rigorous (``rigorous=False``, said in ``notes``).
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, replace
from itertools import product
from typing import Any

import numpy as np
from numpy.typing import NDArray

from aeroprim._checks import check_positive
from aeroprim._errors import ValidationError
from aeroprim.analysis._certify_jacobians import _issue, finalize
from aeroprim.analysis._contraction_certificate import ContractionCertificate
from aeroprim.analysis._integrate import simulate_batch
from aeroprim.analysis._metric_search import find_metric
from aeroprim.analysis._rates import measure_along

__all__ = ["QUADROTOR_CL_STATE_NAMES", "DeviationBox", "QuadrotorCertificate", "certify_quadrotor",
           "mrp_to_matrix", "quaternion_to_mrp"]

FloatArray = NDArray[np.float64]
log = logging.getLogger(__name__)

#: States of the certified closed loop: position, velocity (world ENU), attitude MRP, body rates.
QUADROTOR_CL_STATE_NAMES = ("x", "y", "z", "vx", "vy", "vz", "s1", "s2", "s3", "wx", "wy", "wz")


def _skew(v: FloatArray) -> FloatArray:
    out = np.zeros((*v.shape[:-1], 3, 3))
    out[..., 0, 1], out[..., 0, 2], out[..., 1, 2] = -v[..., 2], v[..., 1], -v[..., 0]
    out[..., 1, 0], out[..., 2, 0], out[..., 2, 1] = v[..., 2], -v[..., 1], v[..., 0]
    return out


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


@dataclass(frozen=True)
class DeviationBox:
    """Half-widths of the deviations from the nominal closed loop that the certificate covers.

    Attributes
    ----------
    position : float
        m, per axis.
    velocity : float
        m/s, per axis.
    attitude : float
        rad, per axis of the attitude error (as an MRP component ``~ angle / 4``).
    rate : float
        rad/s, per body axis.
    """

    position: float = 0.02
    velocity: float = 0.05
    attitude: float = 0.02
    rate: float = 0.1

    def __post_init__(self) -> None:
        for name in ("position", "velocity", "attitude", "rate"):
            object.__setattr__(self, name, check_positive(getattr(self, name), name, allow_zero=True))

    @property
    def half_widths(self) -> FloatArray:
        """Per state, shape (12,) (the attitude as MRP components: ``tan(angle / 4)``)."""
        s = float(np.tan(self.attitude / 4.0))
        return np.repeat([self.position, self.velocity, s, self.rate], 3).astype(np.float64)

    def offsets(self) -> FloatArray:
        """Displacements sampled: 0, every axis point +-, and the 16 corners whose signs are the same within
        each of the four blocks (position, velocity, attitude, rate), shape (41, 12)."""
        h = self.half_widths
        out = [np.zeros(12)]
        for i in range(12):
            for sign in (1.0, -1.0):
                e = np.zeros(12)
                e[i] = sign * h[i]
                out.append(e)
        for signs in product((1.0, -1.0), repeat=4):
            out.append(np.repeat(signs, 3) * h)
        return np.asarray(out)


class _SE3ClosedLoop:
    """The closed loop's vector field ``F(x, t)`` on the 12 reduced states, batched over x (..., 12)."""

    def __init__(self, params: Any, reference: Any, gains: dict[str, Any]) -> None:
        self.p, self.ref = params, reference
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
        """SE3Control's (u1, u2) at states x (..., 12) with flat outputs ``r`` (broadcast): (..., 4), N and N m."""
        p, v, s, w = x[..., 0:3], x[..., 3:6], x[..., 6:9], x[..., 9:12]
        m, g = self.p.mass, self.p.gravity
        f_des = m * (r["x_ddot"] - self.kp * (p - r["x"]) - self.kd * (v - r["x_dot"]) + np.array([0.0, 0.0, g]))
        rot = mrp_to_matrix(s)
        u1 = np.sum(f_des * rot[..., :, 2], axis=-1)
        b3 = f_des / np.linalg.norm(f_des, axis=-1, keepdims=True)
        yaw = np.asarray(r["yaw"])
        c1 = np.stack([np.cos(yaw), np.sin(yaw), np.zeros_like(yaw)], axis=-1)
        b2 = np.cross(b3, c1)
        b2 = b2 / np.linalg.norm(b2, axis=-1, keepdims=True)
        rd = np.stack([np.cross(b2, b3), b2, b3], axis=-1)
        e = 0.5 * (np.swapaxes(rd, -1, -2) @ rot - np.swapaxes(rot, -1, -2) @ rd)
        e_r = np.stack([-e[..., 1, 2], e[..., 0, 2], -e[..., 0, 1]], axis=-1)
        yaw_dot = np.asarray(r["yaw_dot"])
        e_w = w - np.stack([np.zeros_like(yaw_dot), np.zeros_like(yaw_dot), yaw_dot], axis=-1)
        jw = w @ self.inertia.T
        u2 = (-self.kr * e_r - self.kw * e_w) @ self.inertia.T + np.cross(w, jw)
        return np.concatenate([u1[..., None], u2], axis=-1)

    def rotor_thrusts(self, x: FloatArray, r: dict[str, FloatArray]) -> FloatArray:
        """What the controller asks each rotor for, N: (..., 12) -> (..., n_rotors)."""
        return np.asarray(self.wrench(x, r) @ self.to_thrusts.T)

    def field(self, x: FloatArray, r: dict[str, FloatArray]) -> FloatArray:
        """``F`` at states x (..., 12) with flat outputs ``r``: (..., 12)."""
        x = np.asarray(x, dtype=np.float64)
        u = self.wrench(x, r)
        v, s, w = x[..., 3:6], x[..., 6:9], x[..., 9:12]
        rot = mrp_to_matrix(s)
        vdot = rot[..., :, 2] * (u[..., :1] / self.p.mass)
        vdot[..., 2] -= self.p.gravity
        n2 = np.sum(s * s, axis=-1, keepdims=True)
        sdot = 0.25 * ((1.0 - n2) * w + 2.0 * np.cross(s, w) + 2.0 * s * np.sum(s * w, axis=-1, keepdims=True))
        wdot = (u[..., 1:] - np.cross(w, w @ self.inertia.T)) @ self.inv_inertia.T
        return np.concatenate([v, vdot, sdot, wdot], axis=-1)

    def f(self, x: FloatArray, t: float) -> FloatArray:
        """``F(x, t)``: (..., 12) -> (..., 12)."""
        return self.field(x, self.reference(float(t)))

    def jac(self, x: FloatArray, r: dict[str, FloatArray], step: float = 1e-6) -> FloatArray:
        """``dF/dx`` by central differences at x (..., 12) with flat outputs ``r`` (leading shape ...):
        (..., 12, 12)."""
        x = np.asarray(x, dtype=np.float64)
        h = step * (1.0 + np.abs(x))  # (..., 12)
        pert = h[..., None, :] * np.eye(12)  # (..., 12, 12): row j perturbs component j
        xs = np.concatenate([x[..., None, :] + pert, x[..., None, :] - pert], axis=-2)  # (..., 24, 12)
        rr = {k: (v[..., None] if k in ("yaw", "yaw_dot") else v[..., None, :]) for k, v in r.items()}  # over the 24
        fs = self.field(xs, rr)
        diff = (fs[..., :12, :] - fs[..., 12:, :]) / (2.0 * h[..., :, None])  # (..., j, i) = dF_i / dx_j
        return np.asarray(np.swapaxes(diff, -1, -2))


@dataclass(frozen=True, eq=False)
class QuadrotorCertificate:
    """The quadrotor closed loop's certificate with what it was computed along.

    Attributes
    ----------
    certificate : ContractionCertificate
        ``subject == "closed_loop"``, ``region == "tube"``, ``region_low``/``region_high``: the deviation box.
    t : ndarray, shape (N,)
    x : ndarray, shape (N, 12)
        Nominal closed loop (p, v, MRP, w).
    box : DeviationBox
    rho : float
        Radius of the certified tube in the metric: deviations ``d`` with ``sqrt(d^T M d) <= rho`` (inside the box).
    initial_scale : float
        The box scaled by this (``initial_box``) lies inside the tube: initial deviations within it are covered.
    max_rotor_thrust, min_rotor_thrust : float
        Largest and smallest rotor thrust the controller asks for over the samples, N.
    rotor_thrust_range : tuple of float
        What the rotors can give, N.
    gains : dict
        RotorPy SE3Control's gains used.
    why_not : str
        Empty when contracting and unsaturated, else why not.
    """

    certificate: ContractionCertificate
    t: FloatArray
    x: FloatArray
    box: DeviationBox
    rho: float
    initial_scale: float
    max_rotor_thrust: float
    min_rotor_thrust: float
    rotor_thrust_range: tuple[float, float]
    gains: dict[str, Any]
    why_not: str

    @property
    def initial_box(self) -> FloatArray:
        """Half-widths of the initial deviations covered, per state (p m, v m/s, MRP, w rad/s), shape (12,)."""
        return np.asarray(self.initial_scale * self.box.half_widths)

    @property
    def metric_distance(self) -> Any:
        """``d -> sqrt(d^T M d)`` for deviations d (..., 12)."""
        m = self.certificate.metric
        return lambda d: np.sqrt(np.einsum("...i,ij,...j->...", d, m, d))


def _search_metric(jacs: FloatArray, kappa: float) -> tuple[FloatArray, FloatArray, str]:
    """A constant metric over all Jacobians (K, N, 12, 12): (M, Theta, what was done).

    The attitude loop is ~25x faster than the position loop (entries up to ~1e3): the SDP is posed in the
    coordinates of the hover Lyapunov metric P (J0^T P + P J0 = -I), where the loop is well scaled, and the
    metric found there is mapped back, M = T^T M' T with P = T^T T.
    """
    import scipy.linalg

    j0 = jacs[0, 0]
    pre = scipy.linalg.solve_continuous_lyapunov(j0.T, -np.eye(12))
    tpre = scipy.linalg.cholesky(0.5 * (pre + pre.T) / np.max(np.abs(pre)), lower=False)
    scaled = tpre @ jacs.reshape(-1, 12, 12) @ np.linalg.inv(tpre)
    found = find_metric(scaled, kappa=kappa, tol=1e-2, max_rounds=4)
    metric = tpre.T @ found.metric @ tpre
    what = (f"identity rate {found.identity_rate:.6g} in the hover Lyapunov coordinates, kappa {found.kappa:g} "
            f"there, {found.n_solves} SDPs")
    return 0.5 * (metric + metric.T), found.transform @ tpre, what


def _constant(jacs: FloatArray) -> Any:
    """A Jacobian function that returns the Jacobians already evaluated at the samples."""
    def jac(_x: FloatArray, _t: FloatArray) -> FloatArray:
        return jacs
    return jac


def _rotorpy_gains(params: Any) -> dict[str, Any]:
    from rotorpy.controllers.quadrotor_control import SE3Control

    c = SE3Control(params.rotorpy)
    return {"kp_pos": np.asarray(c.kp_pos, float).tolist(), "kd_pos": np.asarray(c.kd_pos, float).tolist(),
            "kp_att": float(c.kp_att), "kd_att": float(c.kd_att)}


def certify_quadrotor(
    dmp: Any,
    params: Any = "crazyflie",
    *,
    dt: float = 0.05,
    box: DeviationBox | None = None,
    kappa: float = 1e3,
    require: bool = False,
) -> QuadrotorCertificate:
    """Certify the quadrotor under RotorPy's SE3Control along the primitive ``dmp`` over (x, y, z[, yaw]).

    Parameters
    ----------
    dmp : DMP
        Over x, y, z and optionally yaw; followed until 1.25 x its duration (as it is flown).
    params : str or QuadrotorParams
        ``"crazyflie"`` or ``"px4-sih"``.
    dt : float
        Sample times of the certificate, s.
    box : DeviationBox, optional
        Deviations from the nominal covered (default :class:`DeviationBox`).
    kappa : float
        Bound on cond(M) of the metric search.
    require : bool
        Raise :class:`~aeroprim.NotCertifiedError` when not contracting.

    Returns
    -------
    QuadrotorCertificate
    """
    from aeroprim.sim import PrimitiveTrajectory
    from aeroprim.systems import QuadrotorParams, quadrotor_params

    p = quadrotor_params(params) if isinstance(params, str) else params
    if not isinstance(p, QuadrotorParams):
        raise ValidationError(f"params: expected QuadrotorParams or a name, got {type(params).__name__}")
    h = check_positive(dt, "dt")
    substeps = 2
    ref = PrimitiveTrajectory(dmp, h / (2 * substeps))  # RK4's stage times fall on the reference's grid
    n = round(ref.t_end / h)
    tt: FloatArray = np.arange(n + 1, dtype=np.float64) * h
    gains = _rotorpy_gains(p)
    loop = _SE3ClosedLoop(p, ref, gains)
    first = ref.update(0.0)
    yaw0 = float(first["yaw"])
    x0 = np.concatenate([first["x"], first["x_dot"], [0.0, 0.0, np.tan(yaw0 / 4.0)], [0.0, 0.0, 0.0]])
    t0 = time.perf_counter()
    xs = simulate_batch(loop.f, tt, x0, substeps=substeps)
    dbox = DeviationBox() if box is None else box
    offsets = dbox.offsets()
    lanes = xs[None, :, :] + offsets[:, None, :]  # (K, N, 12)
    refs = loop.reference(tt)  # each (N, ...), broadcast over the K lanes
    jacs = loop.jac(lanes, refs)  # (K, N, 12, 12)
    log.info("quadrotor certificate: %d Jacobians in %.2f s", jacs.shape[0] * jacs.shape[1],
             time.perf_counter() - t0)
    thrusts = loop.rotor_thrusts(lanes, refs)
    lo, hi = p.k_eta * p.limits.rotor_speed_min ** 2, p.k_eta * p.limits.rotor_speed_max ** 2
    saturated = float(thrusts.max()) > hi or float(thrusts.min()) < lo
    if saturated:  # the loop without saturation is not what flies: no metric search, the identity's numbers
        metric, theta, search = np.eye(12), np.eye(12), "identity metric (no search: the rotors saturate)"
    else:
        metric, theta, search = _search_metric(jacs, kappa)
    log.info("quadrotor certificate: metric after %.2f s", time.perf_counter() - t0)
    profiles = [measure_along(_constant(j), tt, lane, transform=theta) for j, lane in zip(jacs, lanes, strict=True)]
    rate = min(pr.rate for pr in profiles)
    sampled = min(pr.sampled_rate for pr in profiles)
    half = dbox.half_widths
    m_inv = np.linalg.inv(metric)
    rho = float(np.min(half / np.sqrt(np.diag(m_inv))))
    corners = np.asarray(list(product((1.0, -1.0), repeat=12))) * half  # (4096, 12)
    worst_corner = float(np.sqrt(np.max(np.einsum("ki,ij,kj->k", corners, metric, corners))))
    initial = rho / worst_corner if worst_corner > 0 else 0.0  # the box scaled by this is inside the tube
    why = []
    if rate <= 0:
        worst = int(np.argmin([pr.rate for pr in profiles]))
        why.append(f"not contracting in the searched metric (worst rate {rate:.4g} 1/s, at deviation "
                   f"{np.round(offsets[worst], 4).tolist()})")
    if saturated:
        why.append(f"rotors saturate: the controller asks for {float(thrusts.min()):.4g} to "
                   f"{float(thrusts.max()):.4g} N per rotor, the rotors give {lo:.4g} to {hi:.4g} N")
    b, k = dbox, initial
    notes = (f"tube: deviations d from the nominal with sqrt(d^T M d) <= {rho:.4g}, inside the box "
             f"+-({b.position:g} m, {b.velocity:g} m/s, {b.attitude:g} rad, {b.rate:g} rad/s); it holds the "
             f"initial deviations within +-({k * b.position:.3g} m, {k * b.velocity:.3g} m/s, "
             f"{k * b.attitude:.3g} rad, {k * b.rate:.3g} rad/s); SDP metric over {jacs.shape[0]} displaced "
             f"copies x {tt.size} times ({search}); the box is sampled at its axes and 16 corners (not "
             "an interval enclosure); bound between samples from an estimated Lipschitz constant; model: rigid "
             "body without motor lag or drag")
    cert = _issue((metric, theta, "identity" if saturated else "sdp", notes), jacobians=jacs.reshape(-1, 12, 12),
                  rate=rate, sampled_rate=sampled, rigorous=False, region="tube",
                  n_samples=int(jacs.shape[0] * tt.size),
                  norm="2", required=0.0, require=False, state_names=QUADROTOR_CL_STATE_NAMES,
                  system=f"quadrotor ({p.name}) + SE3Control", region_low=-half, region_high=half,
                  t_span=(float(tt[0]), float(tt[-1])), subject="closed_loop")
    if why:
        cert = replace(cert, contracting=False, notes=cert.notes + "; " + "; ".join(why))
    finalize(cert, require=require)
    return QuadrotorCertificate(certificate=cert, t=tt, x=xs, box=dbox, rho=rho, initial_scale=initial,
                                max_rotor_thrust=float(thrusts.max()), min_rotor_thrust=float(thrusts.min()),
                                rotor_thrust_range=(lo, hi), gains=gains, why_not="; ".join(why))
