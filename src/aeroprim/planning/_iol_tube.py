"""The reachable tube of the 2-D UAV under input-output linearization (eqs. 43-46), from its error dynamics.

Let ``x_n`` be the nominal flight (from the nominal initial state, no wind) and ``x`` any flight from the
initial box under a wind ``d`` (a velocity added to ``(x', y')``, ``|d_i| <= W``). While neither flight
saturates an input (``|a| < a_max``, ``|w| < w_max``) and both fly with ``zeta_min <= v < v_max`` (where the law
of eq. 44 is the exact inverse and the integrator does not stop), the controller makes
``d/dt (v cos b) = u1 = x_d'' + k_p1 (x_d - x) + k_d1 (x_d' - v cos b)`` for both, so per axis the position
difference ``eps = x - x_n`` and the model-velocity difference ``q = v cos b - v_n cos b_n`` obey the linear system

    eps' = q + d,    q' = -k_p eps - k_d q,

exactly. With ``Phi(t) = expm(A t)``, ``A = [[0, 1], [-k_p, -k_d]]``,

    |eps(t)| <= |Phi_11(t)| r_p + |Phi_12(t)| r_q + W int_0^t |Phi_11(s)| ds,

``r_p`` the position half-width of the box and ``r_q = r_v + (|v_0| + r_v) r_b`` (``|cos b' - cos b| <= |b' - b|``)
bounding ``|q(0)|``. The default gains (double pole at -1 rad/s) give ``Phi_11 = (1 + t) e^-t >= 0`` with
integral 2: a wind bound W costs at most 2 W of radius. The radius does not depend on the maneuver, so the
planner knows it before it routes.

The tube is stated on the horizon where the nominal flight keeps a margin from those conditions (inputs below
``fraction`` of their limits, speed at least ``zeta_min`` plus the tube's speed spread); it is not rigorous
(``rigorous=False``): the conditions are checked on the nominal flight and measured on Monte-Carlo flights
(:func:`monte_carlo_flights`), never assumed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

from aeroprim._checks import check_positive, check_range
from aeroprim.control import UnicycleIOLGains

__all__ = ["Uncertainty", "error_radius", "grid_error_radius"]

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
    rq = uncertainty.speed + (abs(speed) + uncertainty.speed) * uncertainty.heading
    out = np.empty((t.size, 2))
    vel = np.empty((t.size, 2))
    fine = np.linspace(0.0, float(t[-1]), max(2, 8 * t.size))
    for axis, (kp, kd) in enumerate(((gains.kp1, gains.kd1), (gains.kp2, gains.kd2))):
        a = np.array([[0.0, 1.0], [-kp, -kd]])
        phi = transition(kp, kd, t)  # (N, 2, 2)
        phi_f = transition(kp, kd, fine)
        upper = np.minimum(np.searchsorted(fine, t, side="left"), fine.size - 1)  # first fine time >= t
        # trapezoid plus a bound on its error (|Phi|'' is bounded by the largest |A^2| row sum)
        slack = np.linalg.norm(a @ a, ord=np.inf) * float(fine[1] - fine[0]) ** 2 / 8.0 * np.arange(fine.size)
        areas = []
        for row in (0, 1):
            g = np.abs(phi_f[:, row, 0])
            area = np.concatenate([[0.0], np.cumsum(0.5 * (g[1:] + g[:-1]) * np.diff(fine))])
            areas.append(uncertainty.wind * (area + slack)[upper])
        out[:, axis] = np.abs(phi[:, 0, 0]) * uncertainty.position + np.abs(phi[:, 0, 1]) * rq + areas[0]
        vel[:, axis] = np.abs(phi[:, 1, 0]) * uncertainty.position + np.abs(phi[:, 1, 1]) * rq + areas[1]
    return out, vel


#: Samples of the shortest grid :func:`grid_error_radius` computes on; longer grids double it.
_GRID = 600


@lru_cache(maxsize=64)
def _grid_radius(dt: float, n: int, gains: UnicycleIOLGains, uncertainty: Uncertainty,
                 speed: float) -> tuple[FloatArray, FloatArray]:
    pos, vel = error_radius(dt * np.arange(n, dtype=np.float64), gains, uncertainty, speed)
    pos.setflags(write=False)
    vel.setflags(write=False)
    return pos, vel


def grid_error_radius(dt: float, n_steps: int, gains: UnicycleIOLGains, uncertainty: Uncertainty,
                      speed: float) -> tuple[FloatArray, FloatArray]:
    """:func:`error_radius` on the uniform grid ``dt * arange(n_steps)``, cached: read-only arrays (n_steps, 2).

    It is computed once on ``600 * 2^k >= n_steps`` samples and sliced (the wind integral's quadrature runs on
    that grid; its error bound holds on any grid), so the result depends on ``n_steps`` only through ``k``:
    the same query gives the same arrays whether cached or not.
    """
    n = _GRID
    while n < n_steps:
        n *= 2
    pos, vel = _grid_radius(float(dt), n, gains, uncertainty, float(speed))
    return pos[:n_steps], vel[:n_steps]
