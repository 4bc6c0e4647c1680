"""A dynamically feasible first guess for a cold MPC solve: turn towards the goal, drive, turn to its heading.

Each sample of the guess either only turns (``v = 0``) or only drives (``w = 0``), so Euler and RK4 prediction
both reproduce it exactly and the guess satisfies the NLP's dynamics constraints. Starting IPOPT from it
keeps the first solve away from the saddle point of a vehicle at rest with a purely lateral goal (at ``u = 0``
the gradient of every cost with respect to the input vanishes there), and, when the horizon is long enough,
it is a feasible point for a terminal constraint.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["turn_drive_turn"]

#: Fraction of the input limits the guess uses (it stays strictly inside the bounds, as IPOPT prefers).
_USE = 0.9


def _wrap(angle: float) -> float:
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def _segment(amount: float, limits: tuple[float, float], dt: float) -> list[float]:
    """Rates over whole samples that cover ``amount`` (signed) within ``_USE`` of ``limits``; none if it cannot."""
    rate = limits[1] if amount > 0 else -limits[0]
    if abs(amount) < 1e-12 or rate <= 0:
        return []
    steps = max(1, math.ceil(abs(amount) / (_USE * rate * dt) - 1e-9))
    return [amount / (steps * dt)] * steps


def turn_drive_turn(
    x0: np.ndarray,
    goal: np.ndarray,
    horizon: int,
    dt: float,
    v_limits: tuple[float, float],
    w_limits: tuple[float, float],
) -> tuple[np.ndarray, np.ndarray]:
    """States and inputs of a turn-drive-turn path from ``x0`` to ``goal``, padded with rest or cut to the horizon.

    The vehicle drives forwards or backwards (where its speed limits allow), whichever needs less turning;
    a segment its limits forbid (e.g. a turn with ``w_min = 0``) is left out.

    Parameters
    ----------
    x0, goal : ndarray, shape (3,)
        ``(x, y, beta)`` in m, m, rad; the goal heading is taken as given (no wrap-around).
    horizon : int
        N, the number of samples of the guess.
    dt : float
        Sample time in s.
    v_limits, w_limits : (float, float)
        ``(lower, upper)`` speed and turn-rate limits in m/s and rad/s.

    Returns
    -------
    states : ndarray, shape (N + 1, 3)
    inputs : ndarray, shape (N, 2)
    """
    d = goal[:2] - x0[:2]
    dist = float(np.hypot(d[0], d[1]))
    beta0, beta_goal = float(x0[2]), float(goal[2])
    if dist < 1e-9:
        plan = [(0.0, beta_goal - beta0)]
    else:
        toward = math.atan2(d[1], d[0])
        options = []
        for sign, direction in ((1.0, toward), (-1.0, toward + math.pi)):
            first = _wrap(direction - beta0)
            if (v_limits[1] if sign > 0 else -v_limits[0]) > 0:
                options.append((abs(first) + abs(beta_goal - beta0 - first), sign, first))
        _, sign, first = min(options, default=(0.0, 1.0, 0.0))
        plan = [(0.0, first), (sign * dist, 0.0), (0.0, beta_goal - beta0 - first)]
    inputs: list[tuple[float, float]] = []
    for distance, turn in plan:
        if turn:
            inputs += [(0.0, w) for w in _segment(turn, w_limits, dt)]
        else:
            inputs += [(v, 0.0) for v in _segment(distance, v_limits, dt)]
    u = np.zeros((horizon, 2))
    take = min(horizon, len(inputs))
    if take:
        u[:take] = inputs[:take]
    states = np.empty((horizon + 1, 3))
    states[0] = x0
    for k in range(horizon):
        v, w = u[k]
        beta = states[k, 2]
        states[k + 1] = states[k] + dt * np.array([v * math.cos(beta), v * math.sin(beta), w])
    return states, u
