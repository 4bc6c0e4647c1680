"""Fly trajectories given on a grid (a batch of DMP rollouts, e.g. PI^2's) in RotorPy, and measure the error.

A learning cost sees its rollouts as arrays (:class:`~aeroprim.systems.Trajectories`), not as primitives:
:class:`GridTrajectory` makes one of them a RotorPy trajectory (``update(t)`` at the grid times RotorPy steps
on: a lookup; after the grid, the last position at rest), and :func:`flown_errors` flies every rollout of a
batch with :func:`~aeroprim.sim.fly` and returns the tracking error on the batch's grid.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from aeroprim._errors import ValidationError
from aeroprim.sim._trajectory import position_yaw_indices
from aeroprim.sim._wind import parse_wind
from aeroprim.systems import QuadrotorParams, Trajectories

__all__ = ["GridTrajectory", "flown_errors"]

FloatArray = NDArray[np.float64]
_KEYS = ("x", "x_dot", "x_ddot", "x_dddot", "x_ddddot")


class GridTrajectory:
    """One trajectory on a uniform grid as RotorPy's flat outputs (duck-typed: ``update(t) -> dict``).

    Parameters
    ----------
    t : ndarray, shape (n,)
        Uniform grid from 0, s.
    flat : ndarray, shape (n, 5, D)
        Position, velocity, acceleration, jerk and snap of the D dimensions (x, y, z[, yaw]).
    state_names : tuple of str
        Say which dimension is which (:func:`~aeroprim.sim.position_yaw_indices`).
    yaw : float
        Heading without a yaw dimension, rad.
    """

    def __init__(self, t: FloatArray, flat: FloatArray, state_names: tuple[str, ...] = (), yaw: float = 0.0) -> None:
        if t.ndim != 1 or t.size < 2 or flat.shape[:2] != (t.size, 5):
            raise ValidationError(f"flat: expected shape ({t.size}, 5, D) on a grid of >= 2 times, got {flat.shape}")
        pos, self._yaw_idx = position_yaw_indices(state_names or ("x", "y", "z", "yaw")[:flat.shape[2]])
        self._pos, self._yaw = pos, float(yaw)
        self.dt = float(t[1] - t[0])
        self.t_end = float(t[-1])
        self._flat = flat

    def update(self, t: float) -> dict[str, Any]:
        """Flat outputs at the grid time nearest ``t`` (s); after the grid, its last position at rest."""
        t = float(t)
        if t != t:
            raise ValidationError("t: expected a time, got nan")
        n = self._flat.shape[0]
        i = n - 1 if t > self.t_end else max(round(t / self.dt), 0)
        row = self._flat[i]
        out: dict[str, Any] = {key: np.array(row[j, self._pos]) for j, key in enumerate(_KEYS)}
        k = self._yaw_idx
        out |= {"yaw": self._yaw if k is None else float(row[0, k]),
                "yaw_dot": 0.0 if k is None else float(row[1, k]), "yaw_ddot": 0.0 if k is None else float(row[2, k])}
        if t > self.t_end + 1e-9:
            for key in _KEYS[1:]:
                out[key] = np.zeros(3)
            out["yaw_dot"] = out["yaw_ddot"] = 0.0
        return out


def flown_errors(traj: Trajectories, params: QuadrotorParams | str = "crazyflie", *, wind: str | None = None,
                 seed: int = 0) -> FloatArray:
    """Fly every rollout of ``traj`` in RotorPy and measure the tracking error on its grid.

    Parameters
    ----------
    traj : Trajectories
        ``y`` (K, n, D) over x, y, z[, yaw] with ``yd``, ``ydd`` and (else central differences are used)
        ``yddd``, ``ydddd``, on a uniform grid whose step is the simulator's.
    params : QuadrotorParams or str
    wind : str, optional
        :func:`~aeroprim.sim.parse_wind` specification (Dryden gusts seeded by ``seed``, the same for every
        rollout).
    seed : int

    Returns
    -------
    ndarray, shape (K, n)
        ``|x_flown(t) - x(t)|`` (m) at the grid times; inf from where a flight fails (RotorPy's crash or
        over-speed exits) onwards.
    """
    from aeroprim.sim._flight import fly

    y = np.asarray(traj.y, dtype=np.float64)
    if y.ndim == 2:
        y = y[None]
    t = np.asarray(traj.t, dtype=np.float64)
    dt = float(t[1] - t[0])
    if traj.yd is None or traj.ydd is None:
        raise ValidationError("traj: flying rollouts needs their velocities and accelerations")
    yd, ydd = np.asarray(traj.yd).reshape(y.shape), np.asarray(traj.ydd).reshape(y.shape)
    jerk = np.gradient(ydd, dt, axis=1) if traj.yddd is None else np.asarray(traj.yddd).reshape(y.shape)
    snap = np.gradient(jerk, dt, axis=1) if traj.ydddd is None else np.asarray(traj.ydddd).reshape(y.shape)
    spec = parse_wind(wind)
    pos, _ = position_yaw_indices(traj.names or ("x", "y", "z", "yaw")[:y.shape[2]])
    out = np.full(y.shape[:2], np.inf)
    for k in range(y.shape[0]):
        flat = np.stack([y[k], yd[k], ydd[k], jerk[k], snap[k]], axis=1)
        try:
            flight = fly(GridTrajectory(t, flat, traj.names), params, wind=spec, dt=dt, t_final=float(t[-1]) + dt,
                         maneuver_end=float(t[-1]), rng=seed)
        except (ValueError, FloatingPointError, np.linalg.LinAlgError):
            continue  # diverged inside RotorPy: inf
        m = min(flight.t.size, t.size)
        e = np.linalg.norm(flight.position[:m] - y[k, :m][:, pos], axis=1)
        if not flight.ok:
            e[-1:] = np.inf
        out[k, :m] = e
    return out
