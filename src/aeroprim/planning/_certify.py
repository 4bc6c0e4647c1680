"""The certified clearance of a maneuver: its closed loop's tube (under the stated box and wind) against a world.

The tube's centre is the nominal flight (from the nominal start, no wind) of the continuous closed loop, solved
exactly on the maneuver's samples (:func:`aeroprim.planning._tube_inputs.exact_nominal`: the controller tracks
the samples interpolated linearly, and input-output linearization makes each axis a linear system while no
input saturates). Its radius is the exact error bound of :mod:`aeroprim.planning._iol_tube` (start box, wind
bound) plus :data:`NOMINAL_ALLOWANCE` for the simulator's RK4 flights, which are not the continuous loop.

The horizon ends at the first interval where a flight of the tube *may* saturate: the inputs ``a``, ``w`` and the
speed of every flight the error bound admits are bounded over each interval
(:func:`aeroprim.planning._tube_inputs.input_bounds`, the first 16 failing intervals bounded again on 8
sub-intervals), and before the first interval where a bound reaches a limit no flight saturates, so the linear
error system and the radius hold there (the argument: :mod:`aeroprim.planning._tube_inputs`). It also ends where
the nominal flight leaves ``input_fraction`` of its input limits (an extra margin, not needed by the argument).
:attr:`Assessment.horizon_reason` names the sample, the input, its bound and its limit. After the horizon (the
final approach, where the UAV slows below ``zeta_min`` and the law is regularized, and the turn-rate bound
``~ 1 / v`` reaches its limit) every state is *assumed* to lie in a terminal ball around the goal of radius
``max_k ||c_k - goal|| + 2 ||r(t_h)||`` (``t_h`` the horizon's end): that part is not proven, so the tube says
``rigorous=False``.

The certified clearance is the least over the horizon's samples of
``min(sd(c_k), d_envelope(c_k)) - ||r_k|| - s dt / 2`` (``s`` the bound on any flight's ground speed over the
horizon: the distance is 1-Lipschitz, so this bounds every point of the tube between samples too), and of the
terminal ball's ``min(sd(goal), d_envelope(goal)) - r_T``. The distances are evaluated on every 16th sample and
on the samples where the least can be (:func:`aeroprim.planning._clearance.least_clearance`): the same least.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

from aeroprim._errors import ValidationError
from aeroprim.analysis import ReachableTube
from aeroprim.control import UnicycleIOLGains
from aeroprim.planning._clearance import _nearest, least_clearance
from aeroprim.planning._flights import Flights, beyond_limits
from aeroprim.planning._iol_tube import (
    _GRID,
    FINE,
    Uncertainty,
    error_terms,
    grid_error_radius,
    grid_error_terms,
    grid_size,
    grid_sub_interval_terms,
    interval_error_terms,
    position_bound,
    sub_interval_terms,
)
from aeroprim.planning._maneuver import Maneuver
from aeroprim.planning._settings import PlanSettings
from aeroprim.planning._tube_inputs import (
    InputBounds,
    NominalFlight,
    _hull_terms,
    _sub_starts,
    exact_nominal,
    nominal_frames,
    tube_input_bounds,
)
from aeroprim.planning._world import World
from aeroprim.systems import Unicycle2D

__all__ = ["NOMINAL_ALLOWANCE", "WARM_MANEUVER", "Assessment", "assess", "horizon_reason", "nominal_flights",
           "nominal_on_reference", "warm_tube"]

#: Added to the tube's radius per axis (m): the integrated flights (RK4 at the maneuver's step on the sampled
#: reference, whose acceleration jumps at every hand-over) depart from the exact nominal flight by millimetres
#: (3.1 mm measured with hand-overs at 0.5, 10.6 mm at 0.8 in ``tests/planning``), which the error bound,
#: written for the exact closed loop, does not cover.
NOMINAL_ALLOWANCE = 0.02

FloatArray = NDArray[np.float64]

#: The vehicle model of the limits (its parameters are read only).
_SYSTEM = Unicycle2D()

#: How many of the first intervals where a bound reaches a limit are bounded again on 8 sub-intervals
#: (:func:`aeroprim.planning._tube_inputs.refine`; the first that still fails ends the horizon). On the
#: benchmark's forests they are the start's (where the box's errors change fastest) and the hand-overs' (where
#: the reference's acceleration jumps): without it 29 of 30 plans ended at t = 0; a second round of 8 moved no
#: horizon on 30 plans.
_REFINED = 16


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
        Why the horizon ended before the maneuver did (which input of a flight in the tube may reach its limit,
        or the nominal's margin, and when); empty when it did not.
    input_bounds : InputBounds or None
        Bounds on every flight's inputs and speed over each interval.
    proven_horizon : float
        Up to when (s) no flight of the tube can saturate an input or leave ``[zeta_min, v_max)``: the linear
        error system and the radius are proven up to it (the horizon ends there or earlier).
    proven_reason : str
        Which bound may reach which limit there (empty when none does before the maneuver's end).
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
    input_bounds: InputBounds | None = None
    proven_horizon: float = float("nan")
    proven_reason: str = ""


def _clear(world: World, p: FloatArray) -> tuple[FloatArray, NDArray[np.intp]]:
    """The clearance of the points ``p`` (P, dims) and the index of what is nearest (-1: the envelope):
    :meth:`World.nearest_obstacle` (by :func:`aeroprim.planning._clearance._nearest`, the same operations) and
    :meth:`World.bounds_distance`'s operations."""
    if world.n_obstacles:
        sd, idx = _nearest(world, p)
    else:
        sd, idx = np.full(p.shape[0], np.inf), np.full(p.shape[0], -1, dtype=np.intp)
    env = np.minimum(p - world.low, world.high - p).min(axis=1)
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


def nominal_on_reference(maneuver: Maneuver, x0: FloatArray,
                         gains: UnicycleIOLGains | None = None) -> Flights | None:
    """:func:`nominal_flights` when ``x0`` (4,) starts on the maneuver (its first sample's position and velocity,
    within 1e-9), else None."""
    yd, y = maneuver.yd, maneuver.y
    s, b, v = float(x0[3]), float(x0[2]), yd[0].tolist()
    p = y[0].tolist()
    # within 1e-9 m and m/s (np.allclose's test with rtol 0, on scalars: a NaN is never close)
    if not (abs(p[0] - float(x0[0])) <= 1e-9 and abs(p[1] - float(x0[1])) <= 1e-9
            and abs(v[0] - s * float(np.cos(b))) <= 1e-9 and abs(v[1] - s * float(np.sin(b))) <= 1e-9):
        return None
    return nominal_flights(maneuver, x0, gains)


def nominal_flights(maneuver: Maneuver, x0: FloatArray, gains: UnicycleIOLGains | None = None) -> Flights:
    """The continuous closed loop's nominal flight from ``x0`` (4,) as :class:`Flights` (one flight).

    :func:`aeroprim.planning._tube_inputs.exact_nominal`: exact while it does not saturate (an assessment's
    horizon says until when; after it, the linear solution, which the vehicle need not fly). Its inputs are
    ``a = V.u / |V|``, ``w = (V_1 u_2 - V_2 u_1) / |V|^2``.
    """
    g = gains if gains is not None else UnicycleIOLGains()
    nom = exact_nominal(maneuver.t, maneuver.y, maneuver.yd, maneuver.ydd, x0, g)
    return _as_flights(maneuver.t, nom, float(x0[2]))[0]


def _as_flights(t: FloatArray, nom: NominalFlight, heading: float,
                speed: FloatArray | None = None) -> tuple[Flights, FloatArray, FloatArray, FloatArray]:
    """The nominal as :class:`Flights`, and its ``a``, ``w`` and speed (N,) (``speed``: its ``np.hypot``, when at
    hand)."""
    vel, u = nom.velocity, nom.control
    v_1, v_2, u_1, u_2 = vel[:, 0], vel[:, 1], u[:, 0], u[:, 1]  # rows of axis-first arrays: contiguous
    v = np.hypot(v_1, v_2) if speed is None else speed
    beta = _unwrapped(np.arctan2(v_2, v_1))
    beta += heading - beta[0]
    with np.errstate(divide="ignore", invalid="ignore"):
        a = (v_1 * u_1 + v_2 * u_2) / v
        w = (v_1 * u_2 - v_2 * u_1) / (v * v)
    n = t.size
    x = np.empty((1, n, 4))
    x[0, :, 0], x[0, :, 1], x[0, :, 2], x[0, :, 3] = nom.position[:, 0], nom.position[:, 1], beta, v
    inputs = np.empty((1, n, 2))
    inputs[0, :, 0], inputs[0, :, 1] = a, w
    return Flights(t=t, x=x, u=inputs, wind=np.zeros((1, 2))), a, w, v


def _unwrapped(p: FloatArray) -> FloatArray:
    """``np.unwrap(p)`` (N,), the same numbers: ``p`` itself (``+ 0.0`` after the first, as unwrap adds its zero
    corrections) when no step reaches pi, which unwrap leaves alone. Modifies ``p``."""
    if p.size < 2 or not float(np.max(np.abs(p[1:] - p[:-1]))) < math.pi:  # (a NaN: unwrap's own answer)
        return np.unwrap(p)
    p[1:] += 0.0
    return p


@lru_cache(maxsize=64)
def _on_grid(dt: float, n: int, gains: UnicycleIOLGains, uncertainty: Uncertainty,
             speed: float) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
    """On the grid of ``n`` samples (:func:`aeroprim.planning._iol_tube.grid_size`): its times, the error terms
    over intervals (axis-first, (3, 3, 2, n - 1)), over sub-intervals, the radius per axis with
    :data:`NOMINAL_ALLOWANCE` (n, 2) and its norm (n,); read-only, to slice."""
    times = dt * np.arange(n, dtype=np.float64)
    between = grid_error_terms(dt, n, gains)[1].swapaxes(-1, -2)
    sub = grid_sub_interval_terms(dt, n, gains)
    pos_r = grid_error_radius(dt, n, gains, uncertainty, speed)[0] + NOMINAL_ALLOWANCE
    radius = np.hypot(pos_r[:, 0], pos_r[:, 1])
    for arr in (times, pos_r, radius):
        arr.setflags(write=False)
    return times, between, sub, pos_r, radius


#: The longest maneuver (s) whose tube terms :func:`warm_tube` builds by default. On the 100 benchmark forests the
#: maneuvers took 76-94 s at the pieces' speed limit and up to 261 s slowed (the planner's slowest, 0.35 of it);
#: the grids double (60, 120, 240, 480 s at ``dt = 0.1``): 300 s needs the 480 s one.
WARM_MANEUVER = 300.0


def warm_tube(settings: PlanSettings, longest: float = WARM_MANEUVER, speed: float | None = None) -> tuple[int, ...]:
    """Build what :func:`assess` keeps between calls for maneuvers up to ``longest`` seconds from ``speed`` (m/s;
    default the settings' start speed): the error bound's terms and radius on every grid such a maneuver is sliced
    from (:func:`aeroprim.planning._iol_tube.grid_size`: 600, 1200, 2400, ... samples; on this machine 10, 17,
    37 and 77 ms to build at ``dt = 0.1``, the first plan that needed one paid it in its tube stage) and, through
    one assessment of a 1 s straight flight in an empty world, the imports and small per-settings caches of the
    first call. Optional: :func:`assess` builds what it needs and keeps it. Returns the grids' sizes."""
    dt = float(settings.dt)
    v = float(settings.start_speed if speed is None else speed)
    sizes = []
    n, last = _GRID, grid_size(max(2, round(longest / dt) + 1))
    while n <= last:
        _on_grid(dt, n, settings.gains, settings.uncertainty, abs(v))
        sizes.append(n)
        n *= 2
    for h in (dt, dt / FINE):  # the hulls of the main pass and of the refinement's sub-intervals
        _hull_terms(settings.gains, h)
    for kp, kd in {(settings.gains.kp1, settings.gains.kd1), (settings.gains.kp2, settings.gains.kd2)}:
        _sub_starts(kp, kd, dt, FINE)
    t = dt * np.arange(round(1.0 / dt) + 1, dtype=np.float64)
    y = np.stack([v * t, np.zeros_like(t)], axis=1)
    yd = np.stack([np.full_like(t, v), np.zeros_like(t)], axis=1)
    world = World(np.array([-10.0, -10.0]), np.array([10.0 + v, 10.0]), (), name="warm")
    assess(world, Maneuver(t=t, y=y, yd=yd, ydd=np.zeros_like(y), parts=()), np.array([0.0, 0.0, 0.0, v]),
           y[-1].copy(), settings)
    return tuple(sizes)


def assess(world: World, maneuver: Maneuver, x0: FloatArray, goal: FloatArray, settings: PlanSettings) -> Assessment:
    """Bound the tube of the closed loop flying ``maneuver`` from ``x0`` (4,) and measure its clearance from ``world``.

    Parameters
    ----------
    world : World
    maneuver : Maneuver
        On a uniform grid.
    x0 : ndarray, shape (4,)
        Nominal start ``(x, y, beta, v)``.
    goal : ndarray, shape (2,)
    settings : PlanSettings

    Returns
    -------
    Assessment
    """
    system = _SYSTEM
    gains = settings.gains
    unc = settings.uncertainty
    t = maneuver.t
    steps = t[1:] - t[:-1]
    if t.size < 2 or float(steps.max() - steps.min()) > 1e-9 * float(steps[0]):
        raise ValidationError(f"maneuver.t: expected at least 2 uniform samples, got {t.size} "
                              f"with steps in [{float(steps.min()) if steps.size else 0.0:g}, "
                              f"{float(steps.max()) if steps.size else 0.0:g}] s")
    nom = exact_nominal(t, maneuver.y, maneuver.yd, maneuver.ydd, x0, gains)
    nominal, a_n, w_n, v_n = _as_flights(t, nom, float(x0[2]))
    speed0, heading0 = float(abs(x0[3])), float(x0[2])
    n = t.size
    grid = _on_grid(float(settings.dt), grid_size(n), gains, unc, speed0)
    if float(np.abs(t - grid[0][:n]).max()) <= 1e-9:  # on the grid
        between, sub = grid[1][..., : n - 1].swapaxes(-1, -2), grid[2][..., : FINE * (n - 1)]
        pos_r, radius = grid[3][:n], grid[4][:n]
    else:
        terms, between, sub = error_terms(t, gains), interval_error_terms(t, gains), sub_interval_terms(t, gains)
        pos_r = position_bound(terms, unc, speed0) + NOMINAL_ALLOWANCE
        radius = np.hypot(pos_r[:, 0], pos_r[:, 1])
    frames = nominal_frames(nom, gains, speed=v_n)
    # (N - 1,): an interval where a flight may saturate, after the first failing ones again on 8 sub-intervals
    bounds, off = tube_input_bounds(t, nom, frames, between, sub, unc, speed0, heading0, gains, system, _REFINED)
    j = int(off.argmax())  # the first failing interval, if any
    k_tube = j + 1 if off[j] else t.size  # samples [:k_tube] proven
    bad = beyond_limits(a_n, w_n, v_n, system, gains, settings.input_fraction)  # the nominal's own margin
    j = int(bad.argmax())
    k_nom = j if bad[j] else t.size
    k_h = max(min(k_tube, k_nom), 1)  # first sample off the horizon
    center = nom.position
    n_int = max(k_h - 1, 1)
    speed = float(bounds.speed_high[:n_int].max()) + math.sqrt(2.0) * unc.wind  # any flight's, on the horizon
    # the obstacles' distances only where the tube can come closest (exact: planning._clearance), and the goal's
    # when the horizon ends early (its offset -inf: evaluated, never the least)
    if k_h < t.size:
        clear, k_least, nearest = least_clearance(world, np.concatenate([center[:k_h], goal[None]]),
                                                  offset=np.append(radius[:k_h], -np.inf))
        clear, g_clear = clear[:k_h], float(clear[k_h])
    else:
        clear, k_least, nearest = least_clearance(world, center[:k_h], offset=radius[:k_h])
        g_clear = math.nan
    tube_clear = clear - radius[:k_h] - speed * settings.dt / 2
    k = int(np.argmin(tube_clear))
    best, where, when = float(tube_clear[k]), center[k], float(t[k])
    # the nearest obstacle there (least_clearance's own unless a rounding tie moved the least to another sample)
    obstacle = nearest if k == k_least else int(_clear(world, center[k : k + 1])[1][0])
    r_term = 0.0
    terminal = False
    reason = ""
    proven_reason = bounds.reason(k_tube - 1, float(t[k_tube - 1]), system, gains) if k_tube < t.size else ""
    if k_h < t.size:
        reason = proven_reason if k_tube <= k_nom else horizon_reason(nominal, k_h, 0.0, system, settings)
        off_goal = center[k_h - 1 :] - goal  # the largest distance from the goal: sqrt is monotone
        r_term = math.sqrt(float((off_goal[:, 0] * off_goal[:, 0] + off_goal[:, 1] * off_goal[:, 1]).max())) \
            + 2.0 * float(radius[k_h - 1])
        term = g_clear - r_term
        if term < best:
            best, where, when, obstacle = term, goal.copy(), float(t[k_h]), int(_clear(world, goal[None])[1][0])
            terminal = True
    radius_full = pos_r.copy()
    radius_full[k_h:] = r_term
    center_full = center.copy()
    center_full[k_h:] = goal
    reach = (speed * steps / 2)[:, None]  # a flight between samples is within this of one of them
    wide = np.maximum(radius_full[:-1], radius_full[1:])
    enc_lo = np.minimum(center_full[:-1], center_full[1:])
    enc_lo -= wide
    enc_lo -= reach
    enc_hi = np.maximum(center_full[:-1], center_full[1:])
    enc_hi += wide
    enc_hi += reach
    tube = ReachableTube(t=t, center=center_full, radius=radius_full, enclosure_low=enc_lo, enclosure_high=enc_hi,
                         growth=np.zeros(t.size - 1), method="iol-error-bound", rigorous=False,
                         x0_low=x0[:2] - unc.position, x0_high=x0[:2] + unc.position,
                         disturbance=np.full(2, unc.wind))
    return Assessment(tube=tube, horizon=float(t[k_h - 1]), terminal_radius=r_term, clearance=best, where=where,
                      when=when, obstacle=obstacle, nominal=nominal, terminal=terminal, horizon_reason=reason,
                      input_bounds=bounds, proven_horizon=float(t[k_tube - 1]),
                      proven_reason=proven_reason)
