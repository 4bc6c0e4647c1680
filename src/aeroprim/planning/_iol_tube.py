"""The reachable tube of the 2-D UAV under input-output linearization (eqs. 43-46), from its error dynamics.

Let ``x_n`` be the nominal flight (from the nominal initial state, no wind) and ``x`` any flight from the
initial box under a wind ``d`` (a velocity added to ``(x', y')``, ``|d_i| <= W``). While neither flight
saturates an input (``|a| < a_max``, ``|w| < w_max``) and both fly with ``zeta_min <= v < v_max`` (where the law
of eq. 44 is the exact inverse and the integrator does not stop), the controller makes
``d/dt (v cos b) = u1 = x_d'' + k_p1 (x_d - x) + k_d1 (x_d' - v cos b)`` for both, so per axis the position
difference ``eps = x - x_n`` and the model-velocity difference ``q = v cos b - v_n cos b_n`` obey the linear system

    eps' = q + d,    q' = -k_p eps - k_d q,

exactly. With ``Phi(t) = expm(A t)``, ``A = [[0, 1], [-k_p, -k_d]]`` and the wind constant during a flight,

    |eps(t)| <= |Phi_11(t)| r_p + |Phi_12(t)| r_q + W |int_0^t Phi_11(s) ds|,

``r_p`` the position half-width of the box and ``r_q = r_v + |v_0| r_b`` (``|cos b' - cos b| <= |b' - b|``)
bounding ``|q(0)|``; likewise ``q`` and the input difference ``u - u_n = -k_p eps - k_d q`` with the rows
``[0, 1] Phi`` and ``[-k_p, -k_d] Phi`` (:func:`error_bounds`). The default gains (double pole at -1 rad/s) give
``Phi_11 = (1 + t) e^-t >= 0`` with integral 2: a wind bound W costs at most 2 W of radius. The radius does
not depend on the maneuver, so the planner knows it before it routes.

The conditions (no input saturated, ``zeta_min <= v < v_max``) are not assumed: bounds on every flight's inputs
over the tube (:mod:`aeroprim.planning._tube_inputs`) end the tube's horizon where one may fail
(:func:`aeroprim.planning._certify.assess`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

from aeroprim._checks import check_positive, check_range
from aeroprim.control import UnicycleIOLGains

__all__ = [
    "Uncertainty",
    "error_bounds",
    "error_radius",
    "error_terms",
    "grid_error_bounds",
    "grid_error_radius",
    "grid_error_terms",
    "grid_size",
    "grid_sub_interval_terms",
    "interval_error_terms",
    "position_bound",
    "start_velocity_box",
    "sub_interval_terms",
]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Uncertainty:
    """The initial-state box and the wind bound a plan is certified for.

    Attributes
    ----------
    position : float
        Half-width of the initial box in x and y (m).
    heading : float
        Half-width in the heading (rad).
    speed : float
        Half-width in the speed (m/s).
    wind : float
        Bound on each horizontal wind component (m/s), constant during a flight.
    """

    position: float = 0.05
    heading: float = math.radians(2.0)
    speed: float = 0.02
    wind: float = 0.0

    def __post_init__(self) -> None:
        for name in ("position", "heading", "speed", "wind"):
            object.__setattr__(self, name, check_positive(getattr(self, name), name, allow_zero=True))
        check_range(self.heading, "heading", 0.0, math.pi / 2)

    def half_widths(self) -> FloatArray:
        """Half-widths of the box in the closed loop's state ``(x, y, beta, v)``, shape (4,)."""
        return np.array([self.position, self.position, self.heading, self.speed])


def transition(kp: float, kd: float, t: FloatArray) -> FloatArray:
    """``expm(A t)`` for ``A = [[0, 1], [-kp, -kd]]`` at times ``t`` (N,), shape (N, 2, 2), in closed form.

    Cayley-Hamilton: ``e^{At} = e^{s t} ((cosh(q t) - s sinh(q t)/q) I + sinh(q t)/q A)`` with ``s = -kd/2``,
    ``q = sqrt(s^2 - kp)`` (complex for oscillatory gains; ``sinh(q t)/q -> t`` at the double pole).
    """
    s = -0.5 * kd
    q = np.sqrt(complex(s * s - kp))
    tt = np.asarray(t, dtype=np.float64)
    qt = q * tt
    shq = tt.astype(complex) if abs(q) < 1e-9 else np.sinh(qt) / q
    c0 = (np.cosh(qt) - s * shq).real
    c1 = shq.real
    e = np.exp(s * tt)
    out = np.empty((tt.size, 2, 2))
    out[:, 0, 0] = e * c0
    out[:, 0, 1] = e * c1
    out[:, 1, 0] = e * (-kp * c1)
    out[:, 1, 1] = e * (c0 - kd * c1)
    return out


def error_radius(t: FloatArray, gains: UnicycleIOLGains, uncertainty: Uncertainty,
                 speed: float) -> tuple[FloatArray, FloatArray]:
    """Per-axis bounds on ``|x - x_n|``, ``|y - y_n|`` and on ``|q|`` at times ``t`` (N,); see the module.

    Parameters
    ----------
    t : ndarray, shape (N,)
        Times from the start (s), increasing from 0.
    gains : UnicycleIOLGains
    uncertainty : Uncertainty
    speed : float
        Nominal initial speed ``|v_0|`` (m/s).

    Returns
    -------
    position : ndarray, shape (N, 2)
        m.
    velocity : ndarray, shape (N, 2)
        Bound on the model-velocity differences ``q`` (m/s).
    """
    pos, vel, _ = error_bounds(t, gains, uncertainty, speed)
    return pos, vel


def _gain_pairs(gains: UnicycleIOLGains) -> tuple[tuple[float, float], tuple[float, float]]:
    return (gains.kp1, gains.kd1), (gains.kp2, gains.kd2)


def start_velocity_box(uncertainty: Uncertainty, speed: float, heading: float | None = None) -> FloatArray:
    """Per-axis bounds on ``|q(0)|`` (2,): ``|v cos b - v_0 cos b_0|`` and ``|v sin b - v_0 sin b_0|`` over the box.

    ``|v cos b - v_0 cos b_0| <= r_v max|cos b| + |v_0| |cos b - cos b_0|`` and
    ``|cos b - cos b_0| <= int |sin| <= r_b (|sin b_0| + r_b / 2)`` (and ``<= r_b``); without a heading, the
    worst over headings, ``r_v + |v_0| r_b``.
    """
    rv, rb, v0 = uncertainty.speed, uncertainty.heading, abs(float(speed))
    if heading is None:
        return np.full(2, rv + v0 * rb)
    c, s = abs(math.cos(heading)), abs(math.sin(heading))
    return np.array([rv * min(1.0, c + rb) + v0 * rb * min(1.0, s + rb / 2),
                     rv * min(1.0, s + rb) + v0 * rb * min(1.0, c + rb / 2)])


def error_terms(t: FloatArray, gains: UnicycleIOLGains) -> FloatArray:
    """``(3, 3, N, 2)``: for the position, velocity and input rows (see :func:`error_bounds`), per axis, the
    coefficients ``|g_1(t)|``, ``|g_2(t)|`` and ``|G(t)|``, ``G = int_0^t g_1`` (exact: see :func:`_both_terms`)."""
    return _both_terms(np.asarray(t, dtype=np.float64), gains)[0].swapaxes(-1, -2)


def interval_error_terms(t: FloatArray, gains: UnicycleIOLGains) -> FloatArray:
    """``(3, 3, N - 1, 2)``: :func:`error_terms`' coefficients bounded over each interval ``[t_k, t_{k+1}]``.

    Their largest value at the interval's ends and the fine points inside it (8 per interval) plus the slope's
    bound times half the fine step (:func:`_both_terms`).
    """
    return _both_terms(np.asarray(t, dtype=np.float64), gains)[1].swapaxes(-1, -2)


#: Fine points per interval where the coefficients are evaluated between samples (:func:`sub_interval_terms`).
FINE = 8


def _both_terms(t: FloatArray, gains: UnicycleIOLGains) -> tuple[FloatArray, FloatArray, FloatArray]:
    """:func:`error_terms`, :func:`interval_error_terms` and :func:`sub_interval_terms` with the axis before the
    time: (3, 3, 2, N), (3, 3, 2, N - 1) and (3, 3, 2, 8 (N - 1)) (each axis's row contiguous: the layout the
    bounds compute in).

    The wind's coefficient is exact: a constant wind ``d`` adds ``(int_0^t Phi(s) ds) B d`` to ``z(t)``, and
    ``int_0^t Phi = A^-1 (Phi(t) - I)`` (``A`` is invertible: ``k_p > 0``), so the row ``c`` gets
    ``G(t) = c A^-1 (Phi(t) - I) e_1`` times ``d``. Over an interval the coefficients are bounded by their
    largest value at its ends and its fine points plus ``max|g'| h / 2`` (``|g'| = |c A Phi|``, ``|G'| = |g_1|``
    entrywise at most ``sum|c A| max|Phi|`` and ``sum|c| max|Phi|``; ``max|Phi|`` over the span at most its
    largest entry on the fine points times ``e^{||A||_inf h}``, since ``Phi(tau + s) = e^{A s} Phi(tau)``).
    """
    out = np.empty((3, 3, 2, t.size))
    between = np.empty((3, 3, 2, max(t.size - 1, 0)))
    fine = np.linspace(0.0, float(t[-1]), max(2, FINE * (t.size - 1) + 1))  # on a uniform t, 8 per interval
    sub = np.empty((3, 3, 2, fine.size - 1))
    h = float(fine[1] - fine[0])
    starts = np.minimum(np.searchsorted(fine, t[:-1], side="left"), fine.size - 1)
    for axis, (kp, kd) in enumerate(_gain_pairs(gains)):
        a = np.array([[0.0, 1.0], [-kp, -kd]])
        phi = transition(kp, kd, t)  # (N, 2, 2)
        phi_f = transition(kp, kd, fine)
        phi_max = float(np.max(np.abs(phi_f))) * math.exp(float(np.linalg.norm(a, ord=np.inf)) * h)
        integ = np.linalg.solve(a[None], phi - np.eye(2)[None])[:, :, 0]  # (N, 2): int_0^t Phi e_1
        integ_f = np.linalg.solve(a[None], phi_f - np.eye(2)[None])[:, :, 0]
        for r, c in enumerate((np.array([1.0, 0.0]), np.array([0.0, 1.0]), np.array([-kp, -kd]))):
            g0 = np.abs(np.stack([c @ phi[:, :, 0].T, c @ phi[:, :, 1].T, integ @ c], axis=1))  # (N, 3)
            gf = np.abs(np.stack([c @ phi_f[:, :, 0].T, c @ phi_f[:, :, 1].T, integ_f @ c], axis=1))  # (F, 3)
            # the slopes' bounds: |c A Phi| entries for g_1, g_2; |c Phi e_1| for G
            slope = np.array([float(np.sum(np.abs(c @ a)))] * 2 + [float(np.sum(np.abs(c)))]) * phi_max
            out[r, :, axis] = g0.T
            sub[r, :, axis] = (np.maximum(gf[:-1], gf[1:]) + slope * h / 2.0).T
            if t.size > 1:
                inside = np.maximum.reduceat(gf, starts, axis=0)  # the fine points from t_k on (one past t_{k+1})
                between[r, :, axis] = (np.maximum(np.maximum(g0[:-1], g0[1:]), inside) + slope * h / 2.0).T
    return out, between, sub


def sub_interval_terms(t: FloatArray, gains: UnicycleIOLGains) -> FloatArray:
    """``(3, 3, 2, F - 1)``, axis-first: :func:`error_terms`' coefficients bounded over the quadrature's fine
    intervals (``F = 8 (N - 1) + 1`` points: on a uniform ``t``, 8 equal sub-intervals of each interval), the
    integral by its bound at the fine interval's end."""
    return _both_terms(np.asarray(t, dtype=np.float64), gains)[2]


def _compose(terms: FloatArray, uncertainty: Uncertainty, speed: float,
             heading: float | None) -> tuple[FloatArray, FloatArray, FloatArray]:
    rq = start_velocity_box(uncertainty, speed, heading)
    tt = terms.swapaxes(-1, -2)  # (3, 3, 2, N): contiguous rows where the terms are the cached ones
    b = tt[:, 0] * uncertainty.position + tt[:, 1] * rq[:, None] + tt[:, 2] * uncertainty.wind
    return b[0].T, b[1].T, b[2].T


def position_bound(terms: FloatArray, uncertainty: Uncertainty, speed: float) -> FloatArray:
    """The position rows of :func:`error_bounds` (N, 2) from :func:`error_terms`, for any start heading."""
    return _compose(terms, uncertainty, speed, None)[0]


def error_bounds(t: FloatArray, gains: UnicycleIOLGains, uncertainty: Uncertainty, speed: float,
                 heading: float | None = None) -> tuple[FloatArray, FloatArray, FloatArray]:
    """:func:`error_radius`'s two bounds and the bound on the commanded inputs' difference ``|u_i - u_n,i|``.

    ``u - u_n = q' = -k_p eps - k_d q`` per axis (the second row of ``A z``), so with
    ``g(t) = c Phi(t)`` (``c = [1, 0]`` for the position, ``[0, 1]`` for ``q``, ``[-k_p, -k_d]`` for the input)
    each is bounded by ``|g_1(t)| r_p + |g_2(t)| r_q + W |int_0^t g_1(s) ds|`` (``r_q``:
    :func:`start_velocity_box`, for the nominal start ``heading`` when given; the wind constant, its integral
    exact: :func:`_both_terms`).

    Returns
    -------
    position, velocity, input : ndarray, shape (N, 2)
        m, m/s, m/s^2.
    """
    return _compose(error_terms(np.asarray(t, dtype=np.float64), gains), uncertainty, speed, heading)


#: Samples of the shortest grid :func:`grid_error_radius` computes on; longer grids double it.
_GRID = 600


def grid_size(n_steps: int) -> int:
    """The samples ``600 * 2^k >= n_steps`` of the grid the ``grid_*`` functions compute on (then slice)."""
    n = _GRID
    while n < n_steps:
        n *= 2
    return n


@lru_cache(maxsize=16)
def _grid_terms(dt: float, n: int, gains: UnicycleIOLGains) -> tuple[FloatArray, FloatArray, FloatArray]:
    out = _both_terms(dt * np.arange(n, dtype=np.float64), gains)
    for arr in out:
        arr.setflags(write=False)
    return out


def grid_error_bounds(dt: float, n_steps: int, gains: UnicycleIOLGains, uncertainty: Uncertainty,
                      speed: float, heading: float | None = None) -> tuple[FloatArray, FloatArray, FloatArray]:
    """:func:`error_bounds` on the uniform grid ``dt * arange(n_steps)``, each (n_steps, 2).

    The bounds are linear in the box's half-widths: their coefficients are computed once on
    ``600 * 2^k >= n_steps`` samples, cached, and sliced (the wind integral's quadrature runs on that grid; its
    error bound holds on any grid), so the result depends on ``n_steps`` only through ``k``: the same query
    gives the same arrays whether cached or not.
    """
    return _compose(grid_error_terms(dt, n_steps, gains)[0], uncertainty, speed, heading)


def grid_error_terms(dt: float, n_steps: int, gains: UnicycleIOLGains) -> tuple[FloatArray, FloatArray]:
    """:func:`error_terms` and :func:`interval_error_terms` on the uniform grid ``dt * arange(n_steps)``: computed
    once on ``600 * 2^k >= n_steps`` samples, cached (read-only) and sliced, shapes (3, 3, n_steps, 2) and
    (3, 3, n_steps - 1, 2)."""
    n = _GRID
    while n < n_steps:
        n *= 2
    at, between, _ = _grid_terms(float(dt), n, gains)
    return at[..., :n_steps].swapaxes(-1, -2), between[..., : max(n_steps - 1, 0)].swapaxes(-1, -2)


def grid_sub_interval_terms(dt: float, n_steps: int, gains: UnicycleIOLGains) -> FloatArray:
    """:func:`sub_interval_terms` on the uniform grid ``dt * arange(n_steps)``, cached with
    :func:`grid_error_terms` (read-only, (3, 3, 2, 8 (n_steps - 1)))."""
    n = _GRID
    while n < n_steps:
        n *= 2
    return _grid_terms(float(dt), n, gains)[2][..., : FINE * max(n_steps - 1, 0)]


@lru_cache(maxsize=64)
def _grid_radius(dt: float, n: int, gains: UnicycleIOLGains, uncertainty: Uncertainty,
                 speed: float) -> tuple[FloatArray, FloatArray]:
    pos, vel, _ = _compose(_grid_terms(dt, n, gains)[0].swapaxes(-1, -2), uncertainty, speed, None)
    pos, vel = np.ascontiguousarray(pos), np.ascontiguousarray(vel)
    pos.setflags(write=False)
    vel.setflags(write=False)
    return pos, vel


def grid_error_radius(dt: float, n_steps: int, gains: UnicycleIOLGains, uncertainty: Uncertainty,
                      speed: float) -> tuple[FloatArray, FloatArray]:
    """:func:`error_radius` on the uniform grid ``dt * arange(n_steps)``: computed once on ``600 * 2^k >= n_steps``
    samples (:func:`grid_error_terms`), cached and sliced: read-only arrays (n_steps, 2)."""
    n = _GRID
    while n < n_steps:
        n *= 2
    pos, vel = _grid_radius(float(dt), n, gains, uncertainty, float(speed))
    return pos[:n_steps], vel[:n_steps]
