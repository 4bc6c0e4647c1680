"""The 2-D tube's conditions over the whole tube: the exact nominal flight and bounds on every flight's inputs.

**The nominal flight, exactly.** The controller tracks the maneuver's samples interpolated linearly
(:meth:`aeroprim.control.Reference.at`: ``y_d``, ``v_d``, ``a_d`` each linear between samples). While it does
not saturate, input-output linearization makes each axis of the nominal flight (no wind) the linear system
``xi' = V``, ``V' = u = a_d + k_p (y_d - xi) + k_d (v_d - V)``, driven by ``b = a_d + k_p y_d + k_d v_d``, which
is linear on every interval: :func:`exact_nominal` solves it exactly (first-order-hold discretization, the
recurrence run by :func:`scipy.signal.lfilter`), from any start with a positive speed.

**Its inputs between samples.** On an interval ``a_d''``, ``y_d''``, ``v_d''`` vanish, so ``u = u_n`` obeys
``u'' = -k_p u - k_d u'``: ``(u, u')(t_k + tau) = Phi(tau) (u_k, u'_k)`` with
``u'_k = a_d' + k_p (y_d' - V_k) + k_d (v_d' - u_k)`` (the interval's slopes), and
``V(t_k + tau) = V_k + int_0^tau u``. The entries of ``Phi`` and of its integral over ``tau in [0, h]`` are
enclosed (64 points and the derivative bound between them), so the nominal's ``u`` and ``V`` lie in boxes
over each interval.

**Every flight's inputs.** Any flight of the tube has ``u = u_n + delta``, ``V = V_n + q`` with
the components of ``delta``, ``q`` along the nominal's direction of flight and across it bounded over each
interval (:func:`frame_bounds` of :func:`aeroprim.planning._iol_tube.interval_error_terms`), and commands
``a = V.u / |V|``, ``w = (V_1 u_2 - V_2 u_1) / |V|^2``, its speed ``v = |V|``: interval arithmetic on the boxes
bounds ``|a|``, ``w`` and ``v`` on every interval (:func:`input_bounds`; where a bound reaches a limit, again on
8 sub-intervals: :func:`refine`). Before the first interval where a bound
may reach a limit (``|a| < a_max``, ``w_min < w < w_max``, ``zeta_min < v < v_max``, strictly) no flight can
saturate: if one did, there would be a first time it reached a limit, before which its error obeys the linear
system, so its inputs there lie inside the bounds, strictly inside the limits — a contradiction. So the linear
error system, the radius and these bounds hold up to that interval's start.

What this rests on: the model of :func:`aeroprim.analysis.closed_loop_field` (the unicycle with the
integrator ``zeta = v``, inputs clipped), continuous in time, with a constant wind in the bound and a start in
the box; ``k_beta = 0`` (the maneuvers name no heading); rounding is not enclosed (relative 1e-15 of metres).
The simulator's RK4 flights are not the continuous loop: :data:`aeroprim.planning._certify.NOMINAL_ALLOWANCE`
covers their departure, measured, not bounded.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

from aeroprim.control import UnicycleIOLGains
from aeroprim.planning._iol_tube import FINE, Uncertainty, transition
from aeroprim.systems import Unicycle2D

__all__ = ["InputBounds", "NominalFlight", "exact_nominal", "frame_bounds", "input_bounds", "isotropic",
           "nominal_frames", "refine", "tube_input_bounds"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class NominalFlight:
    """The nominal flight of the continuous closed loop while it does not saturate.

    Attributes
    ----------
    position, velocity, control : ndarray, shape (N, 2)
        ``xi``, the model velocity ``V = v (cos b, sin b)`` and the linearizing input ``u`` at the samples.
    slope : ndarray, shape (N - 1, 2)
        ``u'`` at the start of each interval.
    rows : ndarray, shape (3, 2, N), optional
        ``u``, ``u'`` (its last column 0: no interval starts there) and ``V`` axis-first, the arrays the fields
        are views of (:func:`exact_nominal`'s; None: stacked from the fields when needed).
    """

    position: FloatArray
    velocity: FloatArray
    control: FloatArray
    slope: FloatArray
    rows: FloatArray | None = None


@lru_cache(maxsize=32)
def _foh(kp: float, kd: float, h: float) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``Phi(h)``, and the first-order hold's ``G0``, ``G1`` (2,): ``s_{k+1} = Phi s_k + G0 b_k + G1 b_{k+1}``."""
    from scipy.linalg import expm

    m = np.zeros((4, 4))
    m[:2, :2] = [[0.0, 1.0], [-kp, -kd]]
    m[1, 2] = 1.0  # V' gets b
    m[2, 3] = 1.0  # b' = beta, constant on the interval
    e = expm(m * h)
    phi, f0, f1 = e[:2, :2], e[:2, 2], e[:2, 3]
    out = (phi, f0 - f1 / h, f1 / h)
    for arr in out:
        arr.setflags(write=False)
    return out


def exact_nominal(t: FloatArray, y: FloatArray, yd: FloatArray, ydd: FloatArray, x0: FloatArray,
                  gains: UnicycleIOLGains) -> NominalFlight:
    """The continuous closed loop's nominal flight (no wind) from ``x0`` (4,) on the reference's samples.

    Parameters
    ----------
    t : ndarray, shape (N,)
        Uniform sample times (s).
    y, yd, ydd : ndarray, shape (N, 2)
        The reference's samples.
    x0 : ndarray, shape (4,)
        ``(x, y, beta, v)``.
    gains : UnicycleIOLGains

    Returns
    -------
    NominalFlight
        Exact (to rounding) while the flight does not saturate (:func:`input_bounds` says until when).
    """
    from scipy.signal import lfilter

    n = t.size
    h = float(t[1] - t[0]) if n > 1 else 1.0
    iso = isotropic(gains)
    # per-axis gains: scalars when the axes share them (cheaper broadcasts), else columns (2, 1)
    kp: float | FloatArray = gains.kp1 if iso else np.array([[gains.kp1], [gains.kp2]])
    kd: float | FloatArray = gains.kd1 if iso else np.array([[gains.kd1], [gains.kd2]])
    # (2, N) copies, the axis first: every operation below on C-contiguous operands (numpy's fast loops)
    y_, yd_, ydd_ = (np.ascontiguousarray(arr.T) for arr in (y, yd, ydd))
    # one buffer (xi, u, u', V) x axis x sample: NominalFlight's fields are views of it, and its rows u, u', V
    # (3, 2, N) are what the bounds project (one call each operation for the three)
    buf = np.empty((4, 2, n))
    pos, vel = buf[0], buf[3]
    state = buf[0::3].transpose(1, 0, 2)  # (axis, (xi, V), sample), a view: the recurrence writes into buf
    state[:, 0, 0] = x0[:2]
    state[:, 1, 0] = float(x0[3]) * np.cos(x0[2]), float(x0[3]) * np.sin(x0[2])
    if n > 1:
        drive = np.multiply(y_, kp)  # (2, N): V' = drive - k_p xi - k_d V, drive = ydd + k_p y + k_d yd
        drive += ydd_
        drive += np.multiply(yd_, kd)
        for ax in (slice(0, 2),) if iso else (slice(0, 1), slice(1, 2)):  # views, not fancy-index copies
            phi, g0, g1 = _foh(*_pairs(gains)[ax.start], h)
            # s_{k+1} = Phi s_k + forcing_k: (axes, 2, N - 1)
            forcing = drive[ax, None, :-1] * g0[:, None] + drive[ax, None, 1:] * g1[:, None]
            s0 = state[ax, :, 0]
            s1 = s0 @ phi.T + forcing[:, :, 0]
            state[ax, :, 1] = s1
            if n > 2:
                # Cayley-Hamilton: s_{k+2} - tr s_{k+1} + det s_k = forcing_{k+1} + (Phi - tr I) forcing_k
                tr, det, cols = _recurrence(*_pairs(gains)[ax.start], h)
                rhs = np.multiply(cols[0], forcing[:, 0:1, :-1])  # (Phi - tr I) forcing_k by its columns
                rhs += cols[1] * forcing[:, 1:2, :-1]
                np.add(forcing[:, :, 1:], rhs, out=rhs)
                axes = ax.stop - ax.start
                m = 2 * axes
                # direct form II transposed with y[-1] = s1, y[-2] = s0
                zi = np.array([[tr * p - det * q, -det * p]
                               for p, q in zip(s1.reshape(m).tolist(), s0.reshape(m).tolist(), strict=True)])
                out, _ = lfilter([1.0], [1.0, -tr, det], rhs.reshape(m, n - 2), axis=1, zi=zi)
                state[ax, :, 2:] = out.reshape(axes, 2, n - 2)
    u = np.subtract(y_, pos, out=buf[1])  # ydd + k_p (y - xi) + k_d (yd - V)
    u *= kp
    u += ydd_
    tmp = np.subtract(yd_, vel)
    tmp *= kd
    u += tmp
    slope = buf[2, :, :-1]
    if n > 1 and iso:
        _slopes(y_, yd_, ydd_, vel, u, gains.kp1, gains.kd1, h, buf[2])
    elif n > 1:
        slope[...] = (np.diff(ydd_, axis=1) + kp * np.diff(y_, axis=1) + kd * np.diff(yd_, axis=1)) / h \
            - kp * vel[:, :-1] - kd * u[:, :-1]
    buf[2, :, -1] = 0.0  # no interval starts at the last sample
    # (N, 2) views of the axis-first rows
    return NominalFlight(position=pos.T, velocity=vel.T, control=u.T, slope=slope.T, rows=buf[1:])


def _slopes(y: FloatArray, yd: FloatArray, ydd: FloatArray, vel: FloatArray, u: FloatArray, kp: float, kd: float,
            h: float, into: FloatArray) -> None:
    """``u'`` at the intervals' starts into ``into[:, :-1]`` (``into``: (2, N), C-contiguous; its last column is
    overwritten too): ``(diff(ydd) + k_p diff(y) + k_d diff(yd)) / h - k_p V - k_d u`` from the axis-first (2, N)
    C-contiguous rows, computed on them flattened (one contiguous run each operation; the entry between the two
    axes' rows is computed and dropped)."""
    f_y, f_yd, f_ydd, f_v, f_u = (arr.reshape(-1) for arr in (y, yd, ydd, vel, u))
    out = into.reshape(-1)[:-1]
    np.subtract(f_ydd[1:], f_ydd[:-1], out=out)
    tmp = np.subtract(f_y[1:], f_y[:-1])
    tmp *= kp
    out += tmp
    np.subtract(f_yd[1:], f_yd[:-1], out=tmp)
    tmp *= kd
    out += tmp
    out /= h
    np.multiply(f_v[:-1], kp, out=tmp)
    out -= tmp
    np.multiply(f_u[:-1], kd, out=tmp)
    out -= tmp


@lru_cache(maxsize=32)
def _recurrence(kp: float, kd: float, h: float) -> tuple[float, float, FloatArray]:
    """``tr Phi(h)``, ``det Phi(h)`` and the columns of ``Phi(h) - tr I``, (2, 2, 1) read-only (``[j]``: column
    ``j`` as a (2, 1) column)."""
    phi = _foh(kp, kd, h)[0]
    tr, det = float(phi[0, 0] + phi[1, 1]), float(phi[0, 0] * phi[1, 1] - phi[0, 1] * phi[1, 0])
    cols = np.ascontiguousarray((phi - tr * np.eye(2)).T[:, :, None])
    cols.setflags(write=False)
    return tr, det, cols


@lru_cache(maxsize=32)
def _hulls(kp: float, kd: float, h: float) -> FloatArray:
    """``(2, 4)``: midpoints and radii of enclosures over ``tau in [0, h]`` of ``Phi_11, Phi_12, int Phi_11,
    int Phi_12``."""
    m = 64
    tau = np.linspace(0.0, h, m + 1)
    phi = transition(kp, kd, tau)
    a = np.array([[0.0, 1.0], [-kp, -kd]])
    # int_0^tau Phi = A^-1 (Phi(tau) - I)  (A is invertible: k_p > 0)
    integ = np.linalg.solve(a[None], phi - np.eye(2)[None])
    vals = np.stack([phi[:, 0, 0], phi[:, 0, 1], integ[:, 0, 0], integ[:, 0, 1]], axis=1)
    # between the points (within h / 2m of one): |d/dtau Phi_ij| = |(A Phi)_ij| <= ||A||_inf max|Phi|,
    # |d/dtau int Phi| = |Phi|; max|Phi| over [0, h] <= its largest entry on the points e^{||A||_inf h / m}
    # (Phi(tau + s) = e^{A s} Phi(tau))
    norm = float(np.linalg.norm(a, ord=np.inf))
    big = float(np.max(np.abs(phi))) * math.exp(norm * h / m)
    slack = np.array([norm, norm, 1.0, 1.0]) * big * h / m / 2.0
    lo, hi = vals.min(axis=0) - slack, vals.max(axis=0) + slack
    out = np.stack([(lo + hi) / 2.0, (hi - lo) / 2.0])
    out.setflags(write=False)
    return out


@lru_cache(maxsize=32)
def _hull_terms(gains: UnicycleIOLGains, h: float) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """:func:`_hulls`' entries stacked for :func:`_box_bounds`, read-only: the midpoints of ``(Phi_11, int Phi_11)``
    and of ``(Phi_12, int Phi_12)``, then their radii, each (2, 1, 1) when the axes share their gains, else
    (2, 2, 1) (a column per axis), to broadcast over axis-first ``(2, M)`` rows."""
    if isotropic(gains):
        hull = _hulls(gains.kp1, gains.kd1, h)[:, :, None, None]  # (2, 4, 1, 1)
    else:
        hull = np.stack([_hulls(kp, kd, h) for kp, kd in _pairs(gains)], axis=-1)[..., None]  # (2, 4, 2, 1)
    out = (hull[0, [0, 2]], hull[0, [1, 3]], hull[1, [0, 2]], hull[1, [1, 3]])
    for arr in out:
        arr.setflags(write=False)
    return out


@dataclass(frozen=True, eq=False)
class InputBounds:
    """Bounds over each interval ``[t_k, t_{k+1}]`` on what any flight of the tube commands, shape (N - 1,).

    Attributes
    ----------
    accel : ndarray
        Upper bound on ``|a|`` (m/s^2).
    turn_low, turn_high : ndarray
        Bounds on ``w`` (rad/s).
    speed_low, speed_high : ndarray
        Bounds on ``v`` (m/s).
    """

    accel: FloatArray
    turn_low: FloatArray
    turn_high: FloatArray
    speed_low: FloatArray
    speed_high: FloatArray

    def violations(self, system: Unicycle2D, gains: UnicycleIOLGains) -> NDArray[np.bool_]:
        """(5, N - 1): where ``|a|``, ``w`` (above, below), ``v`` (below, above) may reach a limit (the least speed
        is ``zeta_min``, or the vehicle's ``v_min`` if larger: below either the loop is not the linear one)."""
        p = system.params
        return np.stack([self.accel >= gains.a_max, self.turn_high >= p.w_max, self.turn_low <= p.w_min,
                         self.speed_low <= max(gains.zeta_min, p.v_min), self.speed_high >= p.v_max])

    def failing(self, system: Unicycle2D, gains: UnicycleIOLGains) -> NDArray[np.bool_]:
        """(N - 1,): the intervals where any of :meth:`violations` holds."""
        return _failing(self.accel, self.turn_low, self.turn_high, self.speed_low, self.speed_high, system, gains)

    def reason(self, k: int, t: float, system: Unicycle2D, gains: UnicycleIOLGains) -> str:
        """Why interval ``k`` (starting at ``t``) is off the horizon, in words (SI units): the sample, the input,
        its bound and its limit."""
        p = system.params
        bad = (self.accel[k] >= gains.a_max, self.turn_high[k] >= p.w_max, self.turn_low[k] <= p.w_min,
               self.speed_low[k] <= max(gains.zeta_min, p.v_min))
        when = f"between samples {k} and {k + 1} (t = {t:.1f} s)"
        if bad[0]:
            return (f"the acceleration of a flight in the tube may reach {self.accel[k]:.3f} m/s^2 {when}, its "
                    f"limit {gains.a_max:.3f} m/s^2")
        if bad[1]:
            return (f"the turn rate of a flight in the tube may reach {self.turn_high[k]:.3f} rad/s {when}, its "
                    f"limit {p.w_max:.3f} rad/s")
        if bad[2]:
            return (f"the turn rate of a flight in the tube may reach {self.turn_low[k]:.3f} rad/s {when}, its "
                    f"limit {p.w_min:.3f} rad/s")
        if bad[3]:
            return (f"the speed of a flight in the tube may drop to {self.speed_low[k]:.3f} m/s {when}, the "
                    f"controller's least speed {max(gains.zeta_min, p.v_min):.3f} m/s")
        return (f"the speed of a flight in the tube may reach {self.speed_high[k]:.3f} m/s {when}, the vehicle's "
                f"top speed {p.v_max:.3f} m/s")


def _failing(accel: FloatArray, turn_low: FloatArray, turn_high: FloatArray, speed_low: FloatArray,
             speed_high: FloatArray, system: Unicycle2D, gains: UnicycleIOLGains) -> NDArray[np.bool_]:
    """:meth:`InputBounds.failing` on the bounds' rows (any shape, the same)."""
    p = system.params
    out = accel >= gains.a_max
    out |= turn_high >= p.w_max
    out |= turn_low <= p.w_min
    out |= speed_low <= max(gains.zeta_min, p.v_min)
    out |= speed_high >= p.v_max
    return out


def isotropic(gains: UnicycleIOLGains) -> bool:
    """Both axes have the same gains: the error system is the same in every rotated frame."""
    return gains.kp1 == gains.kp2 and gains.kd1 == gains.kd2


def _pairs(gains: UnicycleIOLGains) -> tuple[tuple[float, float], tuple[float, float]]:
    return (gains.kp1, gains.kd1), (gains.kp2, gains.kd2)


def nominal_frames(nominal: NominalFlight, gains: UnicycleIOLGains, speed: FloatArray | None = None) -> FloatArray:
    """(N, 2): the unit ``e`` along the nominal's velocity at each sample (its frame is ``e`` and ``n``, ``e``
    turned left by 90 deg); ``(1, 0)`` (the world's axes) where the nominal is at rest or the gains differ
    between the axes. A view of an axis-first (2, N) array. ``speed`` (N,): the velocity's ``np.hypot``, when
    already at hand."""
    vel = nominal.velocity.T
    out = np.zeros(vel.shape)
    if not isotropic(gains):
        out[0] = 1.0
        return out.T
    s = np.hypot(vel[0], vel[1]) if speed is None else speed
    np.divide(vel, s, out=out, where=s > 0)
    out[0] += s <= 0
    return out.T


def _to_frame(e: FloatArray, vec: FloatArray) -> FloatArray:
    """``(e.vec, n.vec)`` (..., 2, M) for units ``e`` (2, M) and vectors ``vec`` (..., 2, M), both axis-first,
    ``n = (-e_2, e_1)``."""
    out = np.empty(vec.shape)
    np.multiply(e[0], vec[..., 0, :], out=out[..., 0, :])
    out[..., 0, :] += e[1] * vec[..., 1, :]
    np.multiply(e[0], vec[..., 1, :], out=out[..., 1, :])
    out[..., 1, :] -= e[1] * vec[..., 0, :]
    return out


def _weights(e: FloatArray, uncertainty: Uncertainty, speed: float, heading: float) -> FloatArray:
    """(4, M): ``max|m.eps_0|``, ``max|m.q_0|`` (two rows, ``m = e, n``) and ``max|m.d|`` for ``e`` axis-first
    (2, M) (see :func:`frame_bounds`; ``|n_1| + |n_2| = |e_1| + |e_2|``)."""
    rp, rv, rb, w = uncertainty.position, uncertainty.speed, uncertainty.heading, uncertainty.wind
    v0 = abs(float(speed))
    along, across = rv + v0 * (1.0 - math.cos(rb)), (v0 + rv) * math.sin(rb)
    out = np.empty((4, e.shape[1]))
    mag = np.abs(e)
    l1 = np.add(mag[0], mag[1], out=out[0])
    np.multiply(l1, w, out=out[3])
    l1 *= rp
    c0, s0 = math.cos(heading), math.sin(heading)
    cs = e[0] * np.array([[c0], [s0]])
    cs += e[1] * np.array([[s0], [-c0]])
    np.abs(cs, out=cs)  # |e.e0| = |n.e0^perp|, |n.e0| = |e.e0^perp|
    q0 = np.multiply(cs, along, out=out[1:3])
    q0 += cs[::-1] * across
    return out


def frame_bounds(terms: FloatArray, e: FloatArray, uncertainty: Uncertainty, speed: float,
                 heading: float) -> FloatArray:
    """Bounds on the errors' components along each sample's frame (:func:`nominal_frames`).

    The error of a flight is ``eps(t) = g_1(t) eps_0 + g_2(t) q_0 + int g_1(t - s) d ds`` (and likewise ``q``,
    ``delta = u - u_n``), with scalar ``g`` when the gains are the same on both axes (else the frames are the
    world's axes, each with its own ``g``), so its component along a unit ``m`` is bounded by
    ``|g_1| max|m.eps_0| + |g_2| max|m.q_0| + int|g_1| max|m.d|``: ``max|m.eps_0| = r_p (|m_1| + |m_2|)``,
    ``max|m.d| = W (|m_1| + |m_2|)``, and with ``q_0 = v e(b) - v_0 e(b_0)``,
    ``|e(b_0).q_0| <= r_v + v_0 (1 - cos r_b)``, ``|e(b_0)^perp.q_0| <= (v_0 + r_v) sin r_b``.

    Parameters
    ----------
    terms : ndarray, shape (R, 3, M, 2)
        Rows of :func:`aeroprim.planning._iol_tube.error_terms` at samples or
        :func:`aeroprim.planning._iol_tube.interval_error_terms` over intervals (e.g. all three: position,
        velocity, input), their three coefficients, per axis.
    e : ndarray, shape (M, 2)
        The frames' first units.
    uncertainty : Uncertainty
    speed, heading : float
        The nominal start's speed (m/s) and heading (rad).

    Returns
    -------
    ndarray, shape (R, M, 2)
        Along ``e`` and ``n``, per row.
    """
    return _weighted(terms.swapaxes(-1, -2), _weights(e.T, uncertainty, speed, heading)).swapaxes(-1, -2)


def _weighted(tt: FloatArray, weights: FloatArray) -> FloatArray:
    """:func:`frame_bounds` axis-first: ``tt`` (R, 3, 2, M), ``weights`` :func:`_weights`' (4, M) -> (R, 2, M)."""
    return tt[:, 0] * weights[0] + tt[:, 1] * weights[1:3] + tt[:, 2] * weights[3]


def _box_bounds(starts: FloatArray, err: FloatArray,
                hull: tuple[FloatArray, FloatArray, FloatArray, FloatArray]) -> FloatArray:
    """Bounds over intervals, stacked ``(5, M)`` in :class:`InputBounds`' order (``accel``, ``turn_low``,
    ``turn_high``, ``speed_low``, ``speed_high``), from the nominal's ``u``, ``u'``, ``V`` at their starts
    (``starts``, (3, 2, M)) and the bounds of the errors ``q`` and ``u - u_n`` over them (``err``, (2, 2, M)), all
    axis-first along the intervals' frames; ``hull``: :func:`_hull_terms`.

    Midpoint-radius arithmetic: the nominal's ``u = Phi_11 u_0 + Phi_12 u'_0``, ``V = V_0 + int Phi_11 u_0 +
    int Phi_12 u'_0`` with the hulls' enclosures (exact for a scalar times an interval), any flight's ``u`` and
    ``V`` within the errors' bounds of them (midpoints ``u_m``, ``V_m``, radii ``u_r``, ``V_r``). Then ``|V|``
    from the components' least and largest magnitudes, ``|a| = |V.u| / |V| <= |u|``, and
    ``w = (V_1 u_2 - V_2 u_1) / |V|^2 = u_2 k - V_2 u_1 / |V|^2`` (the frame is a rotation: the world's cross
    product): where ``V_1`` keeps its sign, ``k = V_1 / |V|^2`` lies in ``sign(V_1) [|V_1|_min / max|V|^2,
    1 / |V_1|_min]`` and ``|V_2 u_1| / |V|^2 <= max|u_1| max |V_2| / (V_1^2 + V_2^2)`` over the box of
    ``|V_1|``, ``|V_2|`` (at ``|V_1|_min`` and ``|V_2|`` nearest to it: not ``max|V_2| / min|V|^2``, which
    pairs the largest ``|V_2|`` with the least ``|V|``); elsewhere
    ``|w| <= max|V| max|u| / min|V|^2``. (Few, whole-array numpy calls: their count, not the arrays' size, is
    the cost at the planner's sizes.)
    """
    c0, c1, r0, r1 = hull
    n = starts.shape[2]
    mag = np.abs(starts[:2])  # |u_0|, |u'_0|
    mid = np.multiply(c0, starts[0])  # rows u_m, V_m
    mid[1] += starts[2]
    mid += c1 * starts[1]
    rad = np.multiply(r0, mag[0])  # rows u_r, V_r
    rad += r1 * mag[1]
    rad += err[::-1]
    um, vm, ur, vr = mid[0], mid[1], rad[0], rad[1]
    np.abs(mid, out=mag)
    ext = np.empty((2, 2, n))  # the components' least and largest |V|
    vmin, vmax = ext[0], ext[1]
    np.subtract(mag[1], vr, out=vmin)
    np.maximum(vmin, 0.0, out=vmin)
    np.add(mag[1], vr, out=vmax)
    umax = mag[0]
    umax += ur
    out = np.empty((5, n))
    sq = np.multiply(ext, ext)
    np.add(sq[:, 0], sq[:, 1], out=out[3:])  # |V|^2 least and largest
    sq_1, sq_hi = sq[0, 0], out[4]
    accel = np.hypot(umax[0], umax[1], out=out[0])
    # where V_1 keeps its sign: w = u_2 k - V_2 u_1 / |V|^2, k in sign(V_1) [k_a, k_b]; (sign(V_1) u_2) |k|
    every = n == 0 or bool(vmin[0].min() > 0.0)  # (a NaN: not every, as with all())
    # |V_2 u_1| / |V|^2 <= max|u_1| c / (|V_1|_min^2 + c^2), c = clip(|V_1|_min, |V_2|_min, |V_2|_max): the
    # largest |V_2| / (V_1^2 + V_2^2) on the box (it falls with |V_1|; in |V_2| it rises up to |V_1|, then falls)
    c = np.maximum(vmin[0], vmin[1])
    np.minimum(c, vmax[1], out=c)
    side = umax[0] * c
    c *= c
    c += sq_1
    k = np.empty((2, n))  # k_a, k_b
    np.divide(vmin[0], sq_hi, out=k[0])
    if every:
        np.divide(1.0, vmin[0], out=k[1])
        side /= c
    else:  # finite stand-ins where V_1 may vanish (replaced below), the rest as above
        one = vmin[0] > 0.0
        np.divide(1.0, vmin[0] + ~one, out=k[1])
        side /= c + ~one
    neg = vm[0] < 0.0
    u2m = np.where(neg, -um[1], um[1]) if bool(neg.any()) else um[1]
    hl = np.empty((2, n))  # u_2's largest and least (sign(V_1) u_2)
    np.add(u2m, ur[1], out=hl[0])
    np.subtract(u2m, ur[1], out=hl[1])
    w = hl[:, None] * k  # (2, 2, M): hi k_a, hi k_b; lo k_a, lo k_b
    w_hi = np.maximum(w[0, 0], w[0, 1], out=out[2])
    w_lo = np.minimum(w[1, 0], w[1, 1], out=out[1])
    w_hi += side
    w_lo -= side
    if not every:  # V_1 may vanish: |w| <= |V| |u| / |V|^2
        rest = ~one
        sq_lo = out[3]
        wide = np.divide(np.sqrt(sq_hi[rest]) * accel[rest], sq_lo[rest],
                         out=np.full(int(np.count_nonzero(rest)), np.inf), where=sq_lo[rest] > 0.0)
        w_hi[rest], w_lo[rest] = wide, -wide
    np.sqrt(out[3:], out=out[3:])
    return out


def _as_bounds(stack: FloatArray) -> InputBounds:
    return InputBounds(accel=stack[0], turn_low=stack[1], turn_high=stack[2], speed_low=stack[3],
                       speed_high=stack[4])


def input_bounds(t: FloatArray, nominal: NominalFlight, e: FloatArray, vel_between: FloatArray,
                 inp_between: FloatArray, gains: UnicycleIOLGains) -> InputBounds:
    """Bounds on every flight's ``|a|``, ``w``, ``v`` over each interval; see the module docstring.

    Parameters
    ----------
    t : ndarray, shape (N,)
        Uniform sample times (s).
    nominal : NominalFlight
    e : ndarray, shape (N, 2)
        :func:`nominal_frames`: interval ``k`` is bounded in sample ``k``'s frame.
    vel_between, inp_between : ndarray, shape (N - 1, 2)
        Bounds on the components of ``q`` and ``u - u_n`` along the frame over each interval
        (:func:`frame_bounds` of :func:`aeroprim.planning._iol_tube.interval_error_terms`).
    gains : UnicycleIOLGains

    Returns
    -------
    InputBounds
    """
    fr = e[:-1].T
    err = np.stack([vel_between.T, inp_between.T])
    return _as_bounds(_box_bounds(_to_frame(fr, _starts(nominal)), err, _hull_terms(gains, float(t[1] - t[0]))))


def _starts(nominal: NominalFlight) -> FloatArray:
    """(3, 2, N - 1): the nominal's ``u``, ``u'``, ``V`` at the intervals' starts, axis-first (a view of
    :attr:`NominalFlight.rows` when at hand)."""
    if nominal.rows is not None:
        return nominal.rows[:, :, :-1]
    return np.stack([nominal.control[:-1].T, nominal.slope.T, nominal.velocity[:-1].T])


@lru_cache(maxsize=32)
def _sub_starts(kp: float, kd: float, h: float, parts: int) -> FloatArray:
    """``(4, parts)``: ``Phi_11, Phi_12, Phi_21, Phi_22`` and ``(2, parts)`` ``int Phi_11, int Phi_12`` at the
    sub-intervals' starts ``tau_j = j h / parts``, stacked (6, parts)."""
    tau = np.arange(parts, dtype=np.float64) * (h / parts)
    phi = transition(kp, kd, tau)
    a = np.array([[0.0, 1.0], [-kp, -kd]])
    integ = np.linalg.solve(a[None], phi - np.eye(2)[None])
    out = np.stack([phi[:, 0, 0], phi[:, 0, 1], phi[:, 1, 0], phi[:, 1, 1], integ[:, 0, 0], integ[:, 0, 1]])
    out.setflags(write=False)
    return out


def refine(bounds: InputBounds, ks: NDArray[np.intp], t: FloatArray, nominal: NominalFlight, e: FloatArray,
           sub: FloatArray, uncertainty: Uncertainty, speed: float, heading: float,
           gains: UnicycleIOLGains) -> InputBounds:
    """``bounds`` with the intervals ``ks`` bounded again on their 8 equal sub-intervals (tighter: the hulls are
    over shorter spans), in the same frame, intersected with the first bounds; the others unchanged.

    On a sub-interval starting at ``t_k + tau_j`` the nominal starts from ``(u, u') = Phi(tau_j) (u_k, u'_k)``,
    ``V = V_k + int_0^tau_j u``; the errors' coefficients over it are ``sub``'s.

    Parameters
    ----------
    bounds : InputBounds
    ks : ndarray of int, shape (K,)
    t : ndarray, shape (N,)
        Uniform sample times (s).
    nominal : NominalFlight
    e : ndarray, shape (N, 2)
        :func:`nominal_frames`.
    sub : ndarray, shape (3, 3, 2, 8 (N - 1))
        :func:`aeroprim.planning._iol_tube.sub_interval_terms` (axis-first: row, coefficient, axis, sub-interval).
    uncertainty : Uncertainty
    speed, heading : float
        The nominal start's speed (m/s) and heading (rad).
    gains : UnicycleIOLGains

    Returns
    -------
    InputBounds
    """
    if ks.size == 0:
        return bounds
    fr = e[:-1].T
    stack = np.stack([bounds.accel, bounds.turn_low, bounds.turn_high, bounds.speed_low, bounds.speed_high])
    return _as_bounds(_refined(stack, ks, _to_frame(fr, _starts(nominal)), _weights(fr, uncertainty, speed, heading),
                               sub, float(t[1] - t[0]), gains))


def _refined(stack: FloatArray, ks: NDArray[np.intp], proj: FloatArray, weights: FloatArray, sub: FloatArray,
             h: float, gains: UnicycleIOLGains) -> FloatArray:
    """:func:`refine` on :func:`_box_bounds`' ``stack`` (5, M), in place (returned): ``proj`` (3, 2, M) the
    nominal's ``u``, ``u'``, ``V`` at the intervals' starts in their frames and ``weights`` :func:`_weights`' there
    (4, M), all intervals' (axis-first)."""
    parts = FINE
    at = proj[:, :, ks]  # (3, 2, K)
    wk = weights[:, ks]  # (4, K)
    pe, pq, pw = wk[0], wk[1:3], wk[3]
    k_n = ks.size
    terms = sub[1:].reshape(2, 3, 2, -1, parts)[:, :, :, ks]  # velocity and input rows, (2, 3, 2, K, S)
    # |g_1| r_p (|m_1| + |m_2|) + |g_2| max|m.q_0| + int|g_1| W (|m_1| + |m_2|), per frame component m
    err = (terms[:, 0] * pe[:, None] + terms[:, 2] * pw[:, None]) + terms[:, 1] * pq[:, :, None]  # (2, 2, K, S)
    starts = np.empty((3, 2, k_n, parts))  # u, u', V at the sub-intervals' starts
    for ax in (slice(0, 2),) if isotropic(gains) else (slice(0, 1), slice(1, 2)):  # the axes sharing gains
        kp, kd = _pairs(gains)[ax.start]
        rows = _sub_starts(kp, kd, h, parts)  # Phi_11, Phi_12, Phi_21, Phi_22, int Phi_11, int Phi_12
        uk, dk = at[0, ax, :, None], at[1, ax, :, None]  # (axes, K, 1)
        us = starts[:2, ax]
        np.multiply(rows[0:3:2, None, None], uk, out=us)  # (Phi_11, Phi_21) u_k + (Phi_12, Phi_22) u'_k
        us += rows[1:4:2, None, None] * dk
        np.add(at[2, ax, :, None], rows[4] * uk, out=starts[2, ax])
        starts[2, ax] += rows[5] * dk
    flat = _box_bounds(starts.reshape(3, 2, -1), err.reshape(2, 2, -1),
                       _hull_terms(gains, h / parts)).reshape(5, k_n, parts)
    cur = stack[:, ks]  # (5, K); upper bounds in rows 0, 2, 4, lower bounds in rows 1, 3
    np.minimum(cur[0::2], flat[0::2].max(axis=2), out=cur[0::2])
    np.maximum(cur[1::2], flat[1::2].min(axis=2), out=cur[1::2])
    stack[:, ks] = cur
    return stack


def tube_input_bounds(t: FloatArray, nominal: NominalFlight, e: FloatArray, between: FloatArray, sub: FloatArray,
                      uncertainty: Uncertainty, speed: float, heading: float, gains: UnicycleIOLGains,
                      system: Unicycle2D, refined: int) -> tuple[InputBounds, NDArray[np.bool_]]:
    """:func:`input_bounds` on every interval, then the first ``refined`` failing ones again (:func:`refine`), and
    where a bound may then reach a limit (:meth:`InputBounds.failing`, (N - 1,)): the same numbers as those
    calls in turn, with the nominal's projections on the frames and the weights computed once.

    Parameters
    ----------
    t : ndarray, shape (N,)
        Uniform sample times (s).
    nominal : NominalFlight
    e : ndarray, shape (N, 2)
        :func:`nominal_frames`.
    between : ndarray, shape (3, 3, N - 1, 2)
        :func:`aeroprim.planning._iol_tube.interval_error_terms`.
    sub : ndarray, shape (3, 3, 2, 8 (N - 1))
        :func:`aeroprim.planning._iol_tube.sub_interval_terms`.
    uncertainty : Uncertainty
    speed, heading : float
        The nominal start's speed (m/s) and heading (rad).
    gains : UnicycleIOLGains
    system : Unicycle2D
    refined : int
        How many of the first failing intervals are bounded again on 8 sub-intervals.

    Returns
    -------
    bounds : InputBounds
    failing : ndarray of bool, shape (N - 1,)
    """
    h = float(t[1] - t[0])
    fr = e[:-1].T  # interval k in sample k's frame, (2, M)
    proj = _to_frame(fr, _starts(nominal))  # (3, 2, M)
    weights = _weights(fr, uncertainty, speed, heading)
    err = _weighted(between[1:].swapaxes(-1, -2), weights)  # (2, 2, M): velocity, input
    stack = _box_bounds(proj, err, _hull_terms(gains, h))
    off = _failing(stack[0], stack[1], stack[2], stack[3], stack[4], system, gains)
    ks = np.flatnonzero(off)[:refined]
    if ks.size:  # only the columns ks change
        cur = _refined(stack, ks, proj, weights, sub, h, gains)[:, ks]
        off[ks] = _failing(cur[0], cur[1], cur[2], cur[3], cur[4], system, gains)
    return _as_bounds(stack), off
