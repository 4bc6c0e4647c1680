"""The certified clearance of a maneuver: its closed loop's tube (under the stated box and wind) against a world.

The nominal flight (from the nominal start, no wind) is the tube's centre. When the nominal start lies on the
maneuver (its position and velocity are the reference's first sample, as the planner makes it), input-output
linearization makes ``d/dt (v cos b, v sin b) = x_d''`` from the same initial state, so the nominal flight *is*
the reference while no input saturates: :func:`nominal_on_reference` reads it from the maneuver's samples, with
its inputs ``a = (x' x'' + y' y'') / v``, ``w = (x' y'' - y' x'') / v^2``, and no integration
(``tests/planning`` checks it against the integrated closed loop; the integrated flights depart from it by a few
millimetres: :data:`NOMINAL_ALLOWANCE` is added to the radius). Otherwise the nominal flight is integrated. Its
radius is
:func:`aeroprim.planning._iol_tube.error_radius`. The tube holds on the horizon where the nominal flight keeps
its inputs within ``input_fraction`` of their limits and its speed, widened by the tube's speed spread, inside
``[zeta_min, v_max)``; after it (the final approach, where the UAV slows down to its goal) every state lies in a
terminal ball around the goal of radius ``max_k ||c_k - goal|| + 2 ||r(t_h)||`` (``t_h`` the horizon's end).

The certified clearance is the least over the horizon's samples of
``min(sd(c_k), d_envelope(c_k)) - ||r_k|| - s dt / 2`` (``s`` the largest speed of any flight in the tube: the
distance is 1-Lipschitz, so this bounds every point of the tube between samples too), and of the terminal
ball's ``min(sd(goal), d_envelope(goal)) - r_T``. The distances are evaluated on every 16th sample and on the
samples where the least can be (:func:`aeroprim.planning._clearance.least_clearance`): the same least.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from aeroprim.analysis import ReachableTube
from aeroprim.planning._clearance import least_clearance
from aeroprim.planning._flights import Flights, fly
from aeroprim.planning._iol_tube import error_radius, grid_error_radius
from aeroprim.planning._maneuver import Maneuver
from aeroprim.planning._settings import PlanSettings
from aeroprim.planning._world import World
from aeroprim.systems import Unicycle2D

__all__ = ["NOMINAL_ALLOWANCE", "Assessment", "assess", "horizon_reason", "nominal_on_reference"]

#: Added to the tube's radius per axis (m): the integrated flights (RK4 at the maneuver's step on the sampled
#: reference, whose acceleration jumps at every hand-over) depart from the exact nominal flight by millimetres
#: (3.1 mm measured with hand-overs at 0.5, 10.6 mm at 0.8 in ``tests/planning``), which the error bound,
#: written for the exact closed loop, does not cover.
NOMINAL_ALLOWANCE = 0.02

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class Assessment:
    """A maneuver's tube and its clearance.

    Attributes
    ----------
    tube : ReachableTube
        Over the positions ``(x, y)``; ``method="iol-error-bound"``, ``rigorous=False``.
    horizon : float
        The tube's horizon (s); after it the terminal ball.
    terminal_radius : float
        m.
    clearance : float
        Certified minimum clearance (m).
    where : ndarray, shape (2,)
        Where it is attained (a tube centre, or the goal for the terminal ball).
    when : float
        When (s).
    obstacle : int
        Index of the nearest obstacle there (-1: the envelope).
    nominal : Flights
        The nominal flight.
    terminal : bool
        The clearance is the terminal ball's (the tube's horizon ended before the maneuver did).
    horizon_reason : str
        Why the horizon ended before the maneuver did (which input saturated or which speed bound was
        crossed, and when); empty when it did not.
    """

    tube: ReachableTube
    horizon: float
    terminal_radius: float
    clearance: float
    where: FloatArray
    when: float
    obstacle: int
    nominal: Flights
    terminal: bool = False
    horizon_reason: str = ""


def _clear(world: World, p: FloatArray) -> tuple[FloatArray, NDArray[np.intp]]:
    sd, idx = world.nearest_obstacle(p)
    env = world.bounds_distance(p)
    return np.minimum(sd, env), np.where(env < sd, -1, idx)


def horizon_reason(nominal: Flights, k: int, spread: float, system: Unicycle2D, settings: PlanSettings) -> str:
    """Why sample ``k`` of the nominal flight is off the tube's horizon, in words (SI units)."""
    gains, f, p = settings.gains, settings.input_fraction, system.params
    a, w = (float(v) for v in nominal.u[0, k])
    v = float(nominal.x[0, k, 3])
    when = f"at t = {float(nominal.t[k]):.1f} s"
    if abs(a) > f * gains.a_max:
        return (f"the nominal flight's acceleration reaches {a:.2f} m/s^2 {when}, beyond {f:.0%} of its limit "
                f"{gains.a_max:.2f} m/s^2")
    if w > f * p.w_max or w < f * p.w_min:
        lim = p.w_max if w > 0 else p.w_min
        return (f"the nominal flight's turn rate reaches {w:.2f} rad/s {when}, beyond {f:.0%} of its limit "
                f"{lim:.2f} rad/s")
    if v - spread < gains.zeta_min:
        return (f"the nominal flight's speed drops to {v:.3f} m/s {when}, less than the tube's speed spread "
                f"{spread:.3f} m/s above the controller's least speed {gains.zeta_min:.3f} m/s")
    return (f"the nominal flight's speed reaches {v:.3f} m/s {when}, within the tube's speed spread {spread:.3f} m/s "
            f"of the vehicle's top speed {p.v_max:.3f} m/s")


def nominal_on_reference(maneuver: Maneuver, x0: FloatArray) -> Flights | None:
    """The nominal flight when ``x0`` (4,) starts on the maneuver (else None); see the module docstring."""
    y, yd, ydd = maneuver.y, maneuver.yd, maneuver.ydd
    s, b, v = float(x0[3]), float(x0[2]), yd[0].tolist()
    p = y[0].tolist()
    # within 1e-9 m and m/s (np.allclose's test with rtol 0, on scalars: a NaN is never close)
    if not (abs(p[0] - float(x0[0])) <= 1e-9 and abs(p[1] - float(x0[1])) <= 1e-9
            and abs(v[0] - s * float(np.cos(b))) <= 1e-9 and abs(v[1] - s * float(np.sin(b))) <= 1e-9):
        return None
    v = np.hypot(yd[:, 0], yd[:, 1])
    if np.any(v <= 0.0):
        return None
    beta = np.unwrap(np.arctan2(yd[:, 1], yd[:, 0]))
    beta += x0[2] - beta[0]
    a = (yd[:, 0] * ydd[:, 0] + yd[:, 1] * ydd[:, 1]) / v
    w = (yd[:, 0] * ydd[:, 1] - yd[:, 1] * ydd[:, 0]) / (v * v)
    x = np.stack([y[:, 0], y[:, 1], beta, v], axis=1)[None]
    return Flights(t=maneuver.t, x=x, u=np.stack([a, w], axis=1)[None], wind=np.zeros((1, 2)))


def assess(world: World, maneuver: Maneuver, x0: FloatArray, goal: FloatArray, settings: PlanSettings) -> Assessment:
    """Fly the nominal closed loop from ``x0`` (4,), bound its tube and measure its clearance from ``world``.

    Parameters
    ----------
    world : World
    maneuver : Maneuver
    x0 : ndarray, shape (4,)
        Nominal start ``(x, y, beta, v)``.
    goal : ndarray, shape (2,)
    settings : PlanSettings

    Returns
    -------
    Assessment
    """
    system = Unicycle2D()
    gains = settings.gains
    unc = settings.uncertainty
    nominal = nominal_on_reference(maneuver, x0)
    if nominal is None:
        nominal = fly(maneuver.reference(), x0[None], np.zeros((1, 2)), gains=gains, system=system)
    t = nominal.t
    if t.size > 1 and float(np.max(np.abs(t - settings.dt * np.arange(t.size)))) <= 1e-9:  # on the grid
        pos_r, vel_r = grid_error_radius(settings.dt, t.size, gains, unc, float(abs(x0[3])))
    else:
        pos_r, vel_r = error_radius(t, gains, unc, float(abs(x0[3])))
    pos_r = pos_r + NOMINAL_ALLOWANCE
    spread = np.hypot(vel_r[:, 0], vel_r[:, 1])
    v = nominal.x[0, :, 3]
    bad = nominal.saturated(system, gains, settings.input_fraction)[0]
    bad |= (v - spread < gains.zeta_min) | (v + spread >= system.params.v_max)
    k_h = int(np.argmax(bad)) if np.any(bad) else t.size  # first sample off the horizon
    k_h = max(k_h, 1)
    center = nominal.x[0, :, :2]
    radius = np.hypot(pos_r[:, 0], pos_r[:, 1])
    speed = float(np.max(np.abs(v))) + float(np.max(spread)) + np.sqrt(2.0) * unc.wind
    # the obstacles' distances only where the tube can come closest (exact: planning._clearance)
    clear, k_least, nearest = least_clearance(world, center[:k_h], offset=radius[:k_h])
    tube_clear = clear - radius[:k_h] - speed * settings.dt / 2
    k = int(np.argmin(tube_clear))
    best, where, when = float(tube_clear[k]), center[k], float(t[k])
    # the nearest obstacle there (least_clearance's own unless a rounding tie moved the least to another sample)
    obstacle = nearest if k == k_least else int(_clear(world, center[k : k + 1])[1][0])
    r_term = 0.0
    terminal = False
    reason = horizon_reason(nominal, k_h, float(spread[k_h]), system, settings) if k_h < t.size else ""
    if k_h < t.size:
        r_term = float(np.max(np.linalg.norm(center[k_h - 1 :] - goal, axis=1)) + 2.0 * radius[k_h - 1])
        g_clear, g_idx = _clear(world, goal[None])
        term = float(g_clear[0]) - r_term
        if term < best:
            best, where, when, obstacle = term, goal.copy(), float(t[k_h]), int(g_idx[0])
            terminal = True
    radius_full = pos_r.copy()
    radius_full[k_h:] = r_term
    center_full = center.copy()
    center_full[k_h:] = goal
    enc_lo = np.minimum(center_full[:-1], center_full[1:]) - np.maximum(radius_full[:-1], radius_full[1:])
    enc_hi = np.maximum(center_full[:-1], center_full[1:]) + np.maximum(radius_full[:-1], radius_full[1:])
    tube = ReachableTube(t=t, center=center_full, radius=radius_full, enclosure_low=enc_lo, enclosure_high=enc_hi,
                         growth=np.zeros(t.size - 1), method="iol-error-bound", rigorous=False,
                         x0_low=x0[:2] - unc.position, x0_high=x0[:2] + unc.position,
                         disturbance=np.full(2, unc.wind))
    return Assessment(tube=tube, horizon=float(t[k_h - 1]), terminal_radius=r_term, clearance=best, where=where,
                      when=when, obstacle=obstacle, nominal=nominal, terminal=terminal, horizon_reason=reason)
