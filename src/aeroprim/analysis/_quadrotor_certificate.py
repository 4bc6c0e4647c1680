"""The quadrotor under its SE(3) controller along a primitive, certified in reduced attitude coordinates.

The closed loop certified (``model="rigid"``) is the rigid body of :class:`aeroprim.systems.Quadrotor` with
RotorPy's ``SE3Control`` (Lee, Leok & McClamroch 2010; RotorPy's gains, read from the installed package)
tracking the primitive's exact flat outputs (:class:`aeroprim.sim.PrimitiveTrajectory`)::

    p' = v,   v' = -g e3 + (u1 / m) R e3,   R' = R [w]x,   w' = J^-1 (u2 - w x J w)
    u1 = F_des . R e3,   F_des = m (a_ref - kp (p - p_ref) - kd (v - v_ref) + g e3)
    u2 = J (-kR e_R - kw (w - w_des)) + w x J w,   e_R = vee(R_des^T R - R^T R_des) / 2,   w_des = (0, 0, yaw')

The attitude is in modified Rodrigues parameters (MRP) ``s = q_v / (1 + q_w)``, a minimal parametrization
(12 states: p, v, s, w) whose kinematics ``s' = ((1 - |s|^2) I + 2 [s]x + 2 s s^T) w / 4`` are smooth for
rotations below 360 deg; the quaternion's norm direction, along which no metric contracts, is gone.

**RotorPy's multirotor** (``model="rotorpy"``, the default). The rigid body does not get ``(u1, u2)``: as in
RotorPy's ``Multirotor`` (what :func:`aeroprim.sim.fly` flies), SE3Control's rotor thrusts become speed commands
``sqrt(A^-1 (u1, u2) / k_eta)``, each rotor's speed ``W_i`` follows its command with the motor time constant
``tau_m`` (Crazyflie: 72 ms), and the body feels the thrust ``k_eta W^2``, the yaw moment ``k_m W^2`` of the actual
speeds and the rotor drag RotorPy's ``aero=True`` adds (:mod:`aeroprim.analysis._rotor_model`): 12 + 4 states.
The certificate is about this loop in continuous time. RotorPy samples SE3Control every ``flight_dt`` (``fly``:
0.01 s) and holds the command in between: that hold is bounded as a disturbance (:mod:`aeroprim.analysis._hold_bound`:
a sawtooth times the command's rate over the tube) and a flight is covered (``region()["rotorpy_flight_covered"]``)
only when the bound, integrated with each interval's certified rate, keeps it inside; the longest control period
covered is reported (``longest_covered_flight_dt_s``). At 100 Hz none is, and none can be: such a flight from the
nominal's start leaves the certified ball (tests/analysis/test_quadrotor_rotor_certificate.py).

**Region.** The tube is ``x*(t) + D``: the computed nominal ``x*`` (RK4 every ``dt / 8``, its cubic Hermite
interpolant between steps: :mod:`aeroprim.analysis._nominal_enclosure`) and the deviation
box :class:`DeviationBox` ``D`` (position, velocity, attitude MRP and rate half-widths). Over every time interval
of length ``dt`` the closed loop's Jacobian is enclosed over the whole tube by interval arithmetic on its
formulas (:mod:`aeroprim.analysis._quadrotor_enclosure`: values, gradients and Hessians as outward-rounded
intervals), and the measure is bounded soundly from that enclosure (:mod:`aeroprim.analysis._quadrotor_bound`:
mean-value form, the measure at the corners of the linear part, a remainder); the rotor thrusts the
controller asks for are enclosed over the tube too (no saturation). One constant metric ``M`` is searched by
SDP in box-scaled states (``x / r``, where the tube is the unit cube, ``cond <= kappa`` there). With ``rate``
the negated worst bound over the intervals, deviations with ``sqrt(d^T M d) <= rho`` (``rho``: the largest
``M``-ball inside ``D``) shrink like ``exp(-rate t)`` and stay in ``D``; :meth:`QuadrotorCertificate.region`
gives that ball's extent and the box of initial deviations inside it, in SI units. In the rigid model motor
lag and RotorPy's aerodynamic drag are not in the model.

**Rigour.** Given the hull of the nominal over each interval, every step is sound (interval arithmetic with
outward rounding, the convexity of the measure, a rounding margin; the metric re-verified from ``M`` alone by
:func:`~aeroprim.analysis.verify_metric`). The reference's hulls (acceleration, velocity, yaw, yaw rate) are
enclosed from the primitive's closed form over every ``dt / 8`` (:mod:`aeroprim.analysis._flat_enclosure`:
the transformation system's a-priori enclosure about the exact rollout's table). The tube is centred on the
RK4 nominal's Hermite interpolant, a known curve (its hulls are exact polynomial ranges); it is not a solution,
and its defect, bounded by Taylor's theorem with interval derivatives, gives how far the true nominal can drift
from it at the certified rate (``drift``), which must stay below ``rho``. Then ``rigorous=True``.

**Time span.** The intervals are whole ``dt`` steps: ``t_span = [0, n dt]`` with ``n = round(t_end / dt)``
(e.g. 3.12 s of a 3.125 s maneuver); nothing after ``t_span`` (the rest of the maneuver, the hold at the goal)
is certified, and ``notes`` say so.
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
from aeroprim.analysis._interval import Interval
from aeroprim.analysis._metric_search import find_metric
from aeroprim.analysis._rotor_model import RotorModel
from aeroprim.analysis._se3_loop import SE3ClosedLoop, mrp_to_matrix, quaternion_to_mrp

_SE3ClosedLoop = SE3ClosedLoop  # the tests' name for it

__all__ = ["QUADROTOR_CERTIFIED_MODEL", "QUADROTOR_CL_STATE_NAMES", "QUADROTOR_ROTORPY_MODEL", "ROTORPY_TUBE",
           "DeviationBox", "QuadrotorCertificate", "certify_quadrotor", "mrp_to_matrix", "quaternion_to_mrp"]

FloatArray = NDArray[np.float64]
log = logging.getLogger(__name__)
_PER_INTERVAL = 8  # RK4 steps per interval: the nominal's interpolant and the reference are enclosed per step
_DEFECT_PIECES = 2  # pieces of each step for the defect's Taylor bound
_REFINE_BELOW = 0.1  # 1/s: intervals whose bound is above -this are bounded again on their 4 sub-intervals

#: What the ``model="rigid"`` certificate is about, and what it is not: RotorPy flies more than this.
QUADROTOR_CERTIFIED_MODEL = ("rigid body under continuous-time SE3Control, rotor thrusts as commanded: no motor "
                             "lag (RotorPy's Crazyflie has a 0.072 s motor time constant), no drag, no "
                             "sample-and-hold; a RotorPy flight is not covered")

#: What the ``model="rotorpy"`` certificate (the default) is about.
QUADROTOR_ROTORPY_MODEL = ("RotorPy's Multirotor as aeroprim.sim.fly builds it (aero on: rotor drag and induced "
                           "inflow; each rotor's first-order motor lag tau_m on its speed, thrust k_eta w^2 and "
                           "yaw moment k_m w^2 from its actual speed; speed limits; no wind, no motor noise) under "
                           "SE3Control in continuous time")

#: States of the certified closed loop: position, velocity (world ENU), attitude MRP, body rates.
QUADROTOR_CL_STATE_NAMES = ("x", "y", "z", "vx", "vy", "vz", "s1", "s2", "s3", "wx", "wy", "wz")


def _state_names(n: int) -> tuple[str, ...]:
    """The 12 rigid-body states, then the rotor speeds relative to hover ``W1/W_hover ..`` of a loop with ``n``
    states."""
    return QUADROTOR_CL_STATE_NAMES + tuple(f"W{i + 1}/W_hover" for i in range(n - 12))


@dataclass(frozen=True)
class DeviationBox:
    """Half-widths of the deviations from the nominal closed loop that the certificate covers.

    The default is a tube the rigid-body SE3 loop of the Crazyflie is certified over along a 3 s minimum-snap
    maneuver (the bound's remainder grows like the square of the tube's size); with RotorPy's rotors the
    default tube is :data:`ROTORPY_TUBE`, 0.2-0.3 times as wide.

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
    rotor_speed : float
        rad/s, per rotor (the loop with RotorPy's rotors, ``model="rotorpy"``).
    """

    position: float = 0.005
    velocity: float = 0.015
    attitude: float = 0.006
    rate: float = 0.3
    rotor_speed: float = 6.0

    def __post_init__(self) -> None:
        for name in ("position", "velocity", "attitude", "rate", "rotor_speed"):
            object.__setattr__(self, name, check_positive(getattr(self, name), name, allow_zero=True))

    @property
    def half_widths(self) -> FloatArray:
        """Per rigid-body state, shape (12,) (the attitude as MRP components: ``tan(angle / 4)``)."""
        return self.widths(0)

    def widths(self, n_rotors: int) -> FloatArray:
        """Per state of a loop with ``n_rotors`` rotor speeds after the 12 rigid-body states: (12 + n_rotors,)."""
        s = float(np.tan(self.attitude / 4.0))
        rigid = np.repeat([self.position, self.velocity, s, self.rate], 3)
        return np.concatenate([rigid, np.full(n_rotors, self.rotor_speed)]).astype(np.float64)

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


#: The default tube with RotorPy's rotors (``model="rotorpy"``): the Crazyflie's loop with its 72 ms motor lag is
#: certified over it along 3 s minimum-snap maneuvers (0.3 x the rigid model's tube, 0.2 x its rates; the default's
#: box is not: the remainder, 7 1/s, outweighs the corners' -1 1/s). The rates' and rotor speeds' half-widths are
#: what RotorPy's sample-and-hold is bounded over: +-0.06 rad/s and +-3 rad/s cover flights at control periods up
#: to 6e-05 s on both test maneuvers (+-0.09 and +-6: 3e-05 and 4e-05 s) and a larger initial box (measured).
ROTORPY_TUBE = DeviationBox(position=0.0015, velocity=0.0045, attitude=0.0018, rate=0.06, rotor_speed=3.0)


@dataclass(frozen=True, eq=False)
class QuadrotorCertificate:
    """The quadrotor closed loop's certificate with what it was computed along.

    Attributes
    ----------
    certificate : ContractionCertificate
        ``subject == "closed_loop"``, ``region == "tube"``, ``region_low``/``region_high``: the deviation box.
    t : ndarray, shape (N,)
    x : ndarray, shape (N, n)
        Nominal closed loop (p, v, MRP, w[, rotor speeds / speed_unit]): ``n = 12 + n_rotors`` for
        ``model="rotorpy"``.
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
    drift : float
        ``delta``: the true nominal stays within this metric distance of the computed one (``x``'s interpolant,
        the tube's centre); initial deviations within ``rho - delta`` are covered. ``inf`` when not bounded.
    maneuver_end : float
        The reference's end, s; the certificate covers ``certificate.t_span`` (whole ``dt`` intervals), nothing
        after it.
    model : str
        What the certificate is about (:data:`QUADROTOR_ROTORPY_MODEL` or :data:`QUADROTOR_CERTIFIED_MODEL`).
    flight_covered : bool
        Whether a flight of :func:`aeroprim.sim.fly` (RotorPy, its controller sampled every ``flight_dt``) from
        the initial region is covered: the model is RotorPy's and the sample-and-hold's effect, bounded as a
        disturbance, keeps it inside the tube (:attr:`hold_drift`).
    hold_drift : float
        How far (metric distance) the sample-and-hold can take a RotorPy flight from the certified loop's
        solution, on top of :attr:`drift`; ``inf`` when not bounded.
    flight_dt : float
        RotorPy's control period the hold is bounded for, s.
    speed_unit : float
        rad/s per unit of the rotor-speed states (the hover speed): they are ``W / speed_unit``.
    longest_flight_dt : float
        The longest control period (a round number) at which a RotorPy flight from the initial region is covered
        (``certify_quadrotor(..., flight_dt=longest_flight_dt).flight_covered``); 0 when none is.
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
    drift: float = 0.0
    maneuver_end: float = float("nan")
    model: str = QUADROTOR_CERTIFIED_MODEL
    flight_covered: bool = False
    hold_drift: float = float("inf")
    flight_dt: float = 0.01
    speed_unit: float = 1.0
    longest_flight_dt: float = 0.0

    @property
    def half_widths(self) -> FloatArray:
        """The tube's half-widths per state (p m, v m/s, MRP, w rad/s[, rotor speeds / speed_unit]), shape (n,)."""
        return np.asarray(self.certificate.region_high, dtype=np.float64)

    @property
    def initial_box(self) -> FloatArray:
        """Half-widths of the initial deviations covered, per state (p m, v m/s, MRP, w rad/s[, rotor speeds /
        speed_unit]), shape (n,)."""
        return np.asarray(self.initial_scale * self.half_widths)

    def region(self) -> dict[str, Any]:
        """What the certificate covers, SI (attitude as the rotation angle of an MRP deviation, ``4 atan |ds|``).

        ``tube``: the box about the computed nominal the deviations stay in (the metric ball of radius
        :attr:`rho` lies inside it); ``initial_all_axes``: a box of initial deviations from the nominal, all axes
        at once, inside the ball of radius ``rho - drift``; ``initial_one_axis``: the largest initial deviation
        along one state alone (that ball's extent), the worst of the 3 axes of each; ``t_span_s``: the time span
        certified (nothing after it, e.g. the last ``maneuver_end_s - t_span_s[1]`` of the maneuver and the hold).
        """
        def block(v: FloatArray) -> dict[str, float]:
            out = {"position_m": float(np.min(v[0:3])), "velocity_m_s": float(np.min(v[3:6])),
                   "attitude_rad": float(4.0 * np.arctan(np.min(v[6:9]))), "rate_rad_s": float(np.min(v[9:12]))}
            return out | ({"rotor_speed_rad_s": float(np.min(v[12:])) * self.speed_unit} if v.size > 12 else {})

        half = self.half_widths
        extent = max(self.rho - self.drift, 0.0) / np.sqrt(np.diag(self.certificate.metric))
        return {"tube": block(half), "initial_all_axes": block(self.initial_box),
                "initial_one_axis": block(np.minimum(extent, half)), "metric_radius": float(self.rho),
                "nominal_drift": float(self.drift) if np.isfinite(self.drift) else None,
                "model": self.model,
                "rotorpy_flight_covered": bool(self.flight_covered),
                "hold_drift": float(self.hold_drift) if np.isfinite(self.hold_drift) else None,
                "flight_dt_s": float(self.flight_dt),
                "flight_initial_radius": float(self.rho - self.hold_drift) if self.flight_covered else None,
                "longest_covered_flight_dt_s": (float(self.longest_flight_dt) if self.longest_flight_dt > 0
                                                else None),
                "t_span_s": list(self.certificate.t_span or (0.0, 0.0)),
                "maneuver_end_s": float(self.maneuver_end) if np.isfinite(self.maneuver_end) else None}

    @property
    def metric_distance(self) -> Any:
        """``d -> sqrt(d^T M d)`` for deviations d (..., n)."""
        m = self.certificate.metric
        return lambda d: np.sqrt(np.einsum("...i,ij,...j->...", d, m, d))


def _drift(defect: FloatArray, rate: float | FloatArray, h: float, extra: FloatArray | None = None) -> float:
    """``max_t int_0^t exp(-int_s^t rate) |d(s)|_M ds`` from the defect's bound on each step (N,): how far the
    true nominal (and the bound on any trajectory's distance, on top of its decaying start) can move from the
    computed one. ``rate``: the certified rate, one for all steps or one per step (the interval's own bound: the
    comparison lemma with a time-varying rate, the metric being constant); ``extra``: a further disturbance,
    already integrated over each step (N,). Within a step the distance stays below its start plus the step's
    integral. ``inf`` when not contracting."""
    lam = np.broadcast_to(np.asarray(rate, dtype=np.float64), defect.shape)
    if not np.all(lam > 0):
        return float("inf")
    decay = np.minimum(1.0, np.exp(-lam * h) * (1.0 + 1e-15))
    push = defect * h * (1.0 + 1e-12) + (0.0 if extra is None else extra)
    value, worst = 0.0, 0.0
    for d, w in zip(decay.tolist(), push.tolist(), strict=True):
        worst = max(worst, value + w)
        value = value * d + w
    return max(worst, value) * (1.0 + 1e-12)


@dataclass(frozen=True, eq=False)
class _Hold:
    """The sample-and-hold's bound per step of the certificate: the metric norm of its disturbance per unit of
    the sawtooth's integral, with the defect and the rate, for any control period."""

    coef: FloatArray  # (N,): || |Theta_W| sup|dC/dt| / (tau unit) || over the step's interval and the one before
    defect: FloatArray  # (N,): the interpolant's defect in M
    lam: FloatArray  # (N,): the certified rate over each step's interval
    h: float  # the step, s
    peak: float  # the largest sup|dC/dt|, rad/s^2

    def total(self, period: float) -> float:
        """How far a flight sampled every ``period`` (at most the interval) can get from the computed nominal,
        in M: the defect's drift and the hold's, integrated at each interval's rate."""
        from aeroprim.analysis._hold_bound import sawtooth_integrals

        saw = sawtooth_integrals(self.coef.size, self.h, period)
        return _drift(self.defect, self.lam, self.h, self.coef * saw * (1.0 + 1e-9))

    def longest(self, rho: float, longest: float) -> float:
        """The longest control period, a round number (1, 1.2, 1.5, 2, 2.5, 3, 4, 5, 6 or 8 x 10^k s, at most
        ``longest``), whose flights stay within ``rho`` of the computed nominal; 0 when none above 1 ns does."""
        if not self.total(1e-9) < rho:
            return 0.0
        lo, hi = 1e-9, float(longest)
        if self.total(hi) < rho:
            return hi
        while hi / lo > 1.001:  # on a log scale: the total grows about linearly with the period
            mid = float(np.sqrt(lo * hi))
            lo, hi = (mid, hi) if self.total(mid) < rho else (lo, mid)
        for exp in (np.floor(np.log10(lo)), np.floor(np.log10(lo)) - 1):
            for mant in (8.0, 6.0, 5.0, 4.0, 3.0, 2.5, 2.0, 1.5, 1.2, 1.0):  # checked, not assumed monotone
                period = float(f"{mant:g}e{int(exp)}")  # the decimal number itself
                if period <= lo and self.total(period) < rho:
                    return period
        return lo


def _hold(se3: Any, boxes: Any, enc: Any, ref: Any, half: FloatArray, theta: FloatArray, per_step: FloatArray,
          bounds: FloatArray, h: float, per: int, rotors: RotorModel) -> tuple[_Hold | None, str]:
    """The sample-and-hold's disturbance over every step (``bounds``: the measure's bound per interval), or None
    and why it is not bounded; and what was done."""
    from aeroprim.analysis._hold_bound import command_rates
    from aeroprim.analysis._quadrotor_bound import _union

    speeds = boxes.widened(half)[:, 12:]  # W / unit
    if (float(speeds.lo.min()) * rotors.unit < rotors.speed_min
            or float(speeds.hi.max()) * rotors.unit > rotors.speed_max):
        return None, ("the tube's rotor speeds reach RotorPy's limits, where it clips the rotor states: a flight "
                      "is not covered")
    if not np.all(bounds < 0):
        return None, "the loop is not contracting over the tube: a RotorPy flight is not covered"
    k = boxes.mid.shape[0]
    jerk = _union(enc.hull(3)[:, ref.pos_idx], per)
    yaw_dd = (_union(enc.hull(2)[:, ref.yaw_idx], per) if ref.yaw_idx is not None
              else Interval(np.zeros(k), np.zeros(k)))
    g = command_rates(se3, boxes, half, jerk, yaw_dd)  # (K, n_rotors), rad/s^2
    # a command held from the interval before (periods up to an interval): |c_k - C(t)| <= (t - t_k) max(g, g_prev)
    g_eff = np.maximum(g, np.concatenate([g[:1], g[:-1]]))
    coef = np.linalg.norm(np.abs(theta[:, 12:]) @ (g_eff / (rotors.tau * rotors.unit)).T, axis=0) * (1.0 + 1e-9)
    n = per_step.size
    hold = _Hold(coef=np.repeat(coef, per)[:n], defect=per_step, lam=np.repeat(-bounds, per)[:n], h=h / per,
                 peak=float(np.max(g)))
    text = (f"RotorPy's sample-and-hold of the speed command bounded as a disturbance on the rotor rows "
            f"(|delta| <= (t - t_k) sup|dC/dt| / tau_m, a sawtooth integrated over each {h / per:g} s step; "
            f"sup|dC/dt| over each interval's tube up to {hold.peak:.3g} rad/s^2, the smaller of a direct and a "
            f"mean-value enclosure), integrated with the defect at each interval's certified rate")
    return hold, text


def _search_metric(samples: FloatArray, half: FloatArray, kappa: float,
                   lenient: bool = False) -> tuple[FloatArray, str]:
    """A constant metric over Jacobian samples (K, n, n), searched in box-scaled states: ``Theta``, what was done.

    In the coordinates ``x / r`` (``r`` the tube's half-widths) the tube is the unit cube; ``kappa`` bounds
    the metric's condition number there, which is what the region costs (the largest ellipsoid in the cube
    and the largest cube in that ellipsoid differ by ``sqrt(n cond)`` at most). ``lenient``: a Clarabel failure
    at some rate counts as infeasible there from the first search on (the 16-state loop's SDPs fail near the
    optimum; the rate is the one the metric achieves either way).
    """
    from aeroprim._errors import SolverError

    s, s_inv = np.diag(half), np.diag(1.0 / half)
    scaled = s_inv @ samples @ s
    found = None
    for tol in (3e-2, 4.1e-2, 1e-1):  # Clarabel may fail numerically at one lambda: bisect on other points
        try:
            found = find_metric(scaled, kappa=kappa, tol=tol, max_constraints=16, max_rounds=2,
                                failed_is_infeasible=lenient or tol == 1e-1)
            break
        except SolverError as exc:
            log.info("quadrotor certificate: metric search failed at tol %g (%s)", tol, exc)
    if found is None:
        return s_inv, "box-scaled identity metric (the SDP failed three times)"
    what = (f"SDP in box-scaled states: sampled rate {found.rate:.4g} 1/s, cond "
            f"{found.condition_number:.3g} there, {found.n_solves} SDPs")
    return found.transform @ s_inv, what


def _rotorpy_gains(params: Any) -> dict[str, Any]:
    from rotorpy.controllers.quadrotor_control import SE3Control

    c = SE3Control(params.rotorpy)
    return {"kp_pos": np.asarray(c.kp_pos, float).tolist(), "kd_pos": np.asarray(c.kd_pos, float).tolist(),
            "kp_att": float(c.kp_att), "kd_att": float(c.kd_att)}


def _reference_table(ref: Any) -> dict[str, FloatArray]:
    """The reference's flat outputs on its own grid (the exact rollout ``ref.rollout``), each (N, 3) or (N,)."""
    ro = ref.rollout
    p, k = ref.pos_idx, ref.yaw_idx
    out = {"x": ro.y[:, p], "x_dot": ro.yd[:, p], "x_ddot": ro.ydd[:, p]}
    if k is None:
        heading = float(ref.update(0.0)["yaw"])
        return out | {"yaw": np.full(ro.t.size, heading), "yaw_dot": np.zeros(ro.t.size)}
    return out | {"yaw": ro.y[:, k], "yaw_dot": ro.yd[:, k]}


def _reference_hulls(dmp: Any, ref: Any, h: float, n: int, every: int) -> tuple[dict[str, Interval], Any]:
    """The reference's acceleration, velocity, yaw and yaw rate over the ``n`` intervals ``[i h, (i + 1) h]``
    (each (n, 3) or (n,)), enclosed from the primitive's closed form (:func:`enclose_flat`) about its table
    ``ref.rollout``, whose rows ``0, every, 2 every, ...`` are the intervals' starts; and the enclosure."""
    from aeroprim.analysis._flat_enclosure import enclose_flat

    ro = ref.rollout
    rows = np.arange(n) * every
    enc = enclose_flat(dmp, ro.t[rows], h, [ro.derivative(m)[rows] for m in range(5)], goal=ro.goal,
                       start=ro.start, duration=dmp.duration)
    p, k = ref.pos_idx, ref.yaw_idx
    acc, vel = enc.hull(2), enc.hull(1)
    out = {"a_ref": acc[:, p], "v_ref": vel[:, p]}
    if k is None:
        heading = np.full(n, float(ref.update(0.0)["yaw"]))
        return out | {"yaw": Interval(heading, heading), "yaw_dot": Interval(np.zeros(n), np.zeros(n))}, enc
    yaw = enc.hull(0)
    return out | {"yaw": yaw[:, k], "yaw_dot": vel[:, k]}, enc


def _nominal(loop: _SE3ClosedLoop, table: dict[str, FloatArray], x0: FloatArray, steps: int,
             h: float) -> FloatArray:
    """RK4 of the closed loop from ``x0`` (..., n), ``steps`` steps of ``h``, on a reference tabulated every
    ``h / 2``: (steps + 1, ..., n)."""
    def at(j: int) -> dict[str, FloatArray]:
        return {key: v[j] for key, v in table.items()}

    x = np.asarray(x0, dtype=np.float64)
    out = np.empty((steps + 1, *x.shape))
    out[0] = x
    for i in range(steps):
        r0, r1, r2 = at(2 * i), at(2 * i + 1), at(2 * i + 2)
        k1 = loop.field(x, r0)
        k2 = loop.field(x + 0.5 * h * k1, r1)
        k3 = loop.field(x + 0.5 * h * k2, r1)
        k4 = loop.field(x + h * k3, r2)
        x = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        out[i + 1] = x
    return out


def _samples(lin: Any, half: FloatArray, extra: FloatArray | None) -> FloatArray:
    """What the metric is searched on: each interval's centre and axis points of the tube (plus ``extra``)."""
    from aeroprim.analysis._quadrotor_bound import corner_jacobians

    n = half.size
    signs = np.concatenate([np.zeros((1, n)), np.eye(n), -np.eye(n)])
    out = corner_jacobians(lin, half, signs).reshape(-1, n, n)
    return out if extra is None else np.concatenate([out, extra])


def _undefined(loop: _SE3ClosedLoop, x: FloatArray, t: FloatArray, r: dict[str, FloatArray], per: int,
               box: DeviationBox, p: Any, gains: dict[str, Any], thrust_range: tuple[float, float], reason: str,
               require: bool, maneuver_end: float, model: str) -> QuadrotorCertificate:
    """Not certified: the desired thrust may point down (or vanish) in the tube, where SE3Control's attitude is
    undefined, or (RotorPy's rotors) a rotor's commanded thrust may reach zero, where RotorPy clips its speed
    command; the rate reported is the identity metric's at the nominal samples (central differences)."""
    rs = {k: v[::per] for k, v in r.items()}
    jacs = loop.jac(x, rs)
    mu = np.linalg.eigvalsh(0.5 * (jacs + np.swapaxes(jacs, -1, -2)))[..., -1]
    rate = min(float(-np.max(mu)), 0.0)
    thrusts = loop.rotor_thrusts(x, rs)
    what = reason if ("thrust demand" in reason or "commanded thrust" in reason) else (
        f"the SE3 law's formulas could not be enclosed over the tube ({reason}): the desired thrust F_des may "
        f"point down or vanish there")
    head = ("a rotor's speed command is clipped in the tube" if "commanded thrust" in reason
            else "the controller's thrust direction is undefined in the tube")
    why = (f"{head}: {what}; the rate shown is the identity "
           f"metric's at the nominal samples, not a certified rate; the nominal asks for "
           f"{float(thrusts.min()):.4g} to {float(thrusts.max()):.4g} N per rotor, "
           f"the rotors give {thrust_range[0]:.4g} to {thrust_range[1]:.4g} N")
    if float(thrusts.min()) < thrust_range[0] or float(thrusts.max()) > thrust_range[1]:
        why = "rotors saturate: " + why
    unit = loop.rotors.unit if loop.rotors is not None else 1.0
    half = box.widths(loop.n - 12)
    half[12:] /= unit
    eye = np.eye(loop.n)
    cert = _issue((eye, eye, "identity", f"no tube bound; rate: identity metric at the nominal; {why}"),
                  jacobians=jacs, rate=rate, sampled_rate=rate, rigorous=False, region="tube", n_samples=int(t.size),
                  norm="2", required=0.0, require=False, state_names=_state_names(loop.n),
                  system=f"quadrotor ({p.name}) + SE3Control", region_low=-half, region_high=half,
                  t_span=(0.0, float(t[-1])), subject="closed_loop")
    finalize(cert, require=require)
    return QuadrotorCertificate(certificate=cert, t=t, x=x, box=box, rho=0.0, initial_scale=0.0,
                                max_rotor_thrust=float(thrusts.max()), min_rotor_thrust=float(thrusts.min()),
                                rotor_thrust_range=thrust_range, gains=gains, why_not=why,
                                maneuver_end=maneuver_end, model=model, speed_unit=unit)


def certify_quadrotor(
    dmp: Any,
    params: Any = "crazyflie",
    *,
    dt: float = 0.02,
    box: DeviationBox | None = None,
    kappa: float = 100.0,
    rounds: int = 1,
    gains: dict[str, Any] | None = None,
    require: bool = False,
    model: str = "rotorpy",
    flight_dt: float = 0.01,
) -> QuadrotorCertificate:
    """Certify the quadrotor under RotorPy's SE3Control along the primitive ``dmp`` over (x, y, z[, yaw]).

    Parameters
    ----------
    dmp : DMP
        Over x, y, z and optionally yaw; followed until 1.25 x its duration (as it is flown).
    params : str or QuadrotorParams
        ``"crazyflie"`` or ``"px4-sih"``.
    dt : float
        Length of the certificate's time intervals, s.
    box : DeviationBox, optional
        The tube: deviations from the nominal covered (default :data:`ROTORPY_TUBE` for ``model="rotorpy"``,
        ``DeviationBox()`` for ``"rigid"``).
    kappa : float
        Bound on cond(M) in box-scaled states (the metric search).
    rounds : int
        Metric searches: each after the first adds every interval's worst corner to the samples.
    gains : dict, optional
        SE3Control's gains (``kp_pos``, ``kd_pos``, ``kp_att``, ``kd_att``); default RotorPy's for ``params``.
    require : bool
        Raise :class:`~aeroprim.NotCertifiedError` when not contracting.
    model : {"rotorpy", "rigid"}
        ``"rotorpy"``: RotorPy's ``Multirotor`` as :func:`aeroprim.sim.fly` flies it (motor lag, rotor drag,
        :data:`QUADROTOR_ROTORPY_MODEL`; 12 + n_rotors states); ``"rigid"``: the rigid body given the wrench as
        commanded (:data:`QUADROTOR_CERTIFIED_MODEL`; 12 states).
    flight_dt : float
        RotorPy's control period (:func:`aeroprim.sim.fly`'s ``dt``), s, at most ``dt``: its sample-and-hold is
        bounded as a disturbance (:mod:`aeroprim.analysis._hold_bound`) to decide whether a flight is covered
        (:attr:`QuadrotorCertificate.flight_covered`); the longest period covered is reported either way
        (:attr:`QuadrotorCertificate.longest_flight_dt`).

    Returns
    -------
    QuadrotorCertificate
    """
    from aeroprim.analysis._nominal_enclosure import defect_bounds, nominal_curve
    from aeroprim.analysis._quadrotor_bound import bound_tube, hull_boxes, linear_parts, reach_corners, refine
    from aeroprim.analysis._quadrotor_enclosure import SE3Gains
    from aeroprim.sim import PrimitiveTrajectory
    from aeroprim.systems import QuadrotorParams, quadrotor_params

    p = quadrotor_params(params) if isinstance(params, str) else params
    if not isinstance(p, QuadrotorParams):
        raise ValidationError(f"params: expected QuadrotorParams or a name, got {type(params).__name__}")
    h = check_positive(dt, "dt")
    flight_dt = check_positive(flight_dt, "flight_dt")
    if model not in ("rotorpy", "rigid"):
        raise ValidationError(f"model: expected 'rotorpy' or 'rigid', got {model!r}")
    rotors = RotorModel.of(p.rotorpy) if model == "rotorpy" else None
    what = QUADROTOR_ROTORPY_MODEL if rotors is not None else QUADROTOR_CERTIFIED_MODEL
    per = _PER_INTERVAL
    ref = PrimitiveTrajectory(dmp, h / per / 2)  # RK4's stage times fall on the reference's grid
    n = max(1, round(ref.t_end / h))
    fine: FloatArray = np.arange(n * per + 1, dtype=np.float64) * (h / per)
    gains = _rotorpy_gains(p) if gains is None else dict(gains)
    loop = _SE3ClosedLoop(p, ref, gains, rotors)
    first = ref.update(0.0)
    yaw0 = float(first["yaw"])
    hover = float(np.sqrt(p.weight / (p.n_rotors * p.k_eta)))  # as aeroprim.sim.fly starts RotorPy's rotors
    unit = rotors.unit if rotors is not None else 1.0
    x0 = np.concatenate([first["x"], first["x_dot"], [0.0, 0.0, np.tan(yaw0 / 4.0)], [0.0, 0.0, 0.0],
                         np.full(loop.n - 12, hover / unit)])
    t0 = time.perf_counter()
    table = _reference_table(ref)
    n = max(1, min(n, (table["x"].shape[0] - 1) // (2 * per)))
    fine = fine[: n * per + 1]
    xs = _nominal(loop, table, x0, n * per, h / per)
    r = {k: v[: 2 * n * per + 1 : 2] for k, v in table.items()}
    errors = np.concatenate([xs[:, :3] - r["x"], xs[:, 3:6] - r["x_dot"], xs[:, 6:]], axis=1)
    dbox = (DeviationBox() if rotors is None else ROTORPY_TUBE) if box is None else box
    half = dbox.widths(loop.n - 12)
    half[12:] /= unit
    lo, hi = p.k_eta * p.limits.rotor_speed_min ** 2, p.k_eta * p.limits.rotor_speed_max ** 2
    se3 = SE3Gains.of(p, gains, rotors)
    try:
        ref_hulls, enc = _reference_hulls(dmp, ref, h / per, n * per, 2)
        curve = nominal_curve(xs, loop.field(xs, r), h / per)  # the tube's centre: a known C^1 curve
        centre, defect = defect_bounds(se3, curve, enc, ref.pos_idx, ref.yaw_idx, yaw0)
        boxes = hull_boxes(centre, errors, ref_hulls, per)
        lin = linear_parts(se3, boxes, half)
    except ValidationError as exc:  # F_des_z may vanish in the tube: the SE3 law's attitude is undefined there
        return _undefined(loop, xs[::per], fine[::per], r, per, dbox, p, gains, (lo, hi), str(exc), require,
                          float(ref.t_end), what)
    log.info("quadrotor certificate: enclosures over %d intervals in %.2f s", n, time.perf_counter() - t0)
    t_low, t_high = float(lin.thrust.lo.min()), float(lin.thrust.hi.max())
    saturated = t_high > hi or t_low < lo
    theta, search, best, extra = np.eye(loop.n), "identity metric (no search: the rotors saturate)", None, None
    for _ in range(1 if saturated else max(1, rounds)):
        if not saturated:
            theta_r, search_r = _search_metric(_samples(lin, half, extra), half, kappa, lenient=rotors is not None)
        else:
            theta_r, search_r = theta, search
        bound = bound_tube(lin, half, theta_r)
        if best is None or bound.bound.max() < best[0].bound.max():
            best = (bound, theta_r, search_r)
        worst = reach_corners(lin, bound.worst_corner)
        extra = worst if extra is None else np.concatenate([extra, worst])
    assert best is not None
    bound, theta, search = best
    worst_j = reach_corners(lin, bound.worst_corner)
    close = np.nonzero(bound.bound > -_REFINE_BELOW)[0]
    n_refined = 0
    if close.size and not saturated:  # the intervals that (nearly) fail: their 4 sub-intervals, thinner hulls
        sub_boxes = hull_boxes(centre, errors, ref_hulls, 1)
        idx = (close[:, None] * per + np.arange(per)[None, :]).ravel()
        sub_lin = linear_parts(se3, sub_boxes.take(idx), half)
        bound, worst_j = refine(lin, bound, sub_lin, bound_tube(sub_lin, half, theta), close, per)
        n_refined = int(close.size)
    log.info("quadrotor certificate: bound after %.2f s (%d intervals refined)", time.perf_counter() - t0,
             n_refined)
    metric = theta.T @ theta
    metric = 0.5 * (metric + metric.T)
    rate = float(-np.max(bound.bound))
    sampled = float(-np.max(bound.corner_max))
    m_inv = np.linalg.inv(metric)
    rho = float(np.min(half / np.sqrt(np.diag(m_inv))))
    corners = np.asarray(list(product((1.0, -1.0), repeat=loop.n))) * half  # (2^n, n)
    worst_corner = float(np.sqrt(np.max(np.einsum("ki,ij,kj->k", corners, metric, corners))))
    rho = rho * (1.0 - 1e-9)  # the ball's extent, rounded: a little inside the box
    per_step = np.linalg.norm(np.abs(theta) @ defect.T, axis=0) * (1.0 + 1e-9)  # max |d|_M over each step
    peak = float(np.max(per_step))
    lam = np.repeat(-bound.bound, per)[: per_step.size]  # each interval's own certified rate
    drift = _drift(per_step, lam, h / per) if rate > 0 else float("inf")
    covered = max(rho - drift, 0.0)
    initial = covered / worst_corner if worst_corner > 0 else 0.0  # the box scaled by this is inside the ball
    flight_drift, longest = float("inf"), 0.0
    hold_text = "the model has no rotors: a RotorPy flight is not covered"
    if rotors is not None:
        hold, hold_text = _hold(se3, boxes, enc, ref, half, theta, per_step, bound.bound, h, per, rotors)
        if hold is not None and flight_dt > h:
            hold_text += (f"; a control period of {flight_dt:g} s is longer than the certificate's {h:g} s "
                          f"intervals, over which the hold is bounded: a flight is not covered")
        elif hold is not None:
            flight_drift = hold.total(flight_dt)
            longest = hold.longest(rho, h) if not saturated else 0.0
            hold_text += (f", keeps a flight sampled every {flight_dt:g} s within {flight_drift:.3g} of the "
                          f"computed nominal")
    flight_covered = bool(rate > 0 and not saturated and flight_drift < rho)
    if rotors is not None and np.isfinite(flight_drift):
        hold_text += (f": a RotorPy flight starting within {rho - flight_drift:.3g} of the nominal is covered"
                      if flight_covered else f", not below the tube's radius {rho:.3g}: a RotorPy flight at "
                      f"{flight_dt:g} s is not covered (the continuous-time loop is)")
        hold_text += (f"; flights are covered up to a control period of {longest:.3g} s ({1.0 / longest:.4g} Hz)"
                      if longest > 0 else "; no control period above 1 ns is covered")
        hold_text += (" (the exact solution of RotorPy's model under the hold; the error of RotorPy's own RK45 "
                      "step and its quaternion renormalization are not bounded)")
    why = []
    uncovered = (f"the true nominal is not bounded inside the tube: the interpolant's defect (up to {peak:.3g} "
                 f"in M) at the rate {rate:.3g} 1/s drives it {drift:.3g} away, not below the tube's radius {rho:.3g}"
                 if rate > 0 and drift >= rho else "")
    if rate <= 0:
        k = int(np.argmax(bound.bound))
        why.append(f"not contracting over the tube: bound {float(bound.bound[k]):.4g} 1/s on [{k * h:.3g}, "
                   f"{(k + 1) * h:.3g}] s (corners {float(bound.corner_max[k]):.4g}, remainder "
                   f"{float(bound.remainder[k]):.4g})")
    if saturated:
        why.append(f"rotors saturate: over the tube the controller may ask for {t_low:.4g} to {t_high:.4g} N per "
                   f"rotor, the rotors give {lo:.4g} to {hi:.4g} N")
    b, f = dbox, initial
    rigorous = rate > 0 and not saturated and drift < rho
    flight_covered = flight_covered and rigorous
    speed, speed0 = ((f", {b.rotor_speed:g} rad/s", f", {f * b.rotor_speed:.3g} rad/s") if rotors is not None
                     else ("", ""))
    notes = (f"tube: deviations d from the computed nominal with sqrt(d^T M d) <= {rho:.4g}, inside the box "
             f"+-({b.position:g} m, {b.velocity:g} m/s, {b.attitude:g} rad, {b.rate:g} rad/s{speed}); the true nominal "
             f"stays within {drift:.3g} of it (the RK4 nominal's cubic Hermite interpolant every {h / per:g} s, "
             f"its defect bounded by Taylor's theorem with interval derivatives, up to {peak:.3g} in M, and "
             f"integrated at each interval's certified rate: dV <= -rate_k V + |d|_M); "
             f"initial deviations within {covered:.4g}, so within +-({f * b.position:.3g} m, "
             f"{f * b.velocity:.3g} m/s, {f * b.attitude:.3g} rad, {f * b.rate:.3g} rad/s{speed0}), are covered; "
             f"{search}; the Jacobian enclosed by interval arithmetic over {n} intervals x the whole tube "
             f"({n_refined} of them again over {per} sub-intervals; mean-value form, every corner of its linear "
             f"part, remainder {float(np.max(bound.remainder)):.3g} 1/s, rounding {bound.rounding:.2g} 1/s), rotor "
             f"thrusts enclosed over the tube, the reference's acceleration, velocity, yaw and yaw rate enclosed "
             f"from the primitive's closed form over every {h / per:g} s; "
             + ("rigorous about: " if rigorous else "would be rigorous (it is not certified) about: ")
             + ("the continuous-time rigid body" if rotors is None else "RotorPy's continuous-time multirotor")
             + " under SE3Control tracking the transformation system's solution "
             "through the exact rollout's table (which a 20x finer rollout matches to ~1e-9 in jerk); "
             f"model: {what}; time span certified: [0, {n * h:.4g}] s of the maneuver's "
             f"[0, {ref.t_end:.4g}] s (whole {h:g} s intervals), nothing after it; "
             "rate is the certified bound; verified_rate only re-checks the worst corner matrices found "
             "(verify_metric on M alone) and interpolation_bound is sampled_rate - rate (the corners' measure "
             "against the sound bound): neither is a certified rate; " + hold_text)
    cert = _issue((metric, theta, "identity" if saturated else "sdp", notes), jacobians=worst_j,
                  rate=rate, sampled_rate=sampled, rigorous=rigorous, region="tube",
                  n_samples=int(n * 2 ** loop.n),
                  norm="2", required=0.0, require=False, state_names=_state_names(loop.n),
                  system=f"quadrotor ({p.name}) + SE3Control", region_low=-half, region_high=half,
                  t_span=(0.0, float(n * h)), subject="closed_loop")
    if why:
        cert = replace(cert, contracting=False, notes=cert.notes + "; " + "; ".join(why))
    if uncovered:
        why.append(uncovered)
        cert = replace(cert, notes=cert.notes + "; " + uncovered)
    finalize(cert, require=require)
    tt = fine[::per]
    return QuadrotorCertificate(certificate=cert, t=tt, x=xs[::per], box=dbox, rho=rho, initial_scale=initial,
                                max_rotor_thrust=t_high, min_rotor_thrust=t_low,
                                rotor_thrust_range=(lo, hi), gains=gains, why_not="; ".join(why), drift=drift,
                                maneuver_end=float(ref.t_end), model=what, flight_covered=flight_covered,
                                hold_drift=flight_drift, flight_dt=float(flight_dt), speed_unit=unit,
                                longest_flight_dt=longest)
