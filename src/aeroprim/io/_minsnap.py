"""Demonstrations from RotorPy's minimum-snap planner (Mellinger & Kumar 2011) through waypoints.

:func:`minsnap_demonstration` samples RotorPy's ``MinSnap`` (piecewise 7th-order polynomials, time allocated
by an average speed) with its exact derivatives; :func:`minsnap_demonstrations` makes one per goal, a
generator of demonstrations to many goals for a maneuver library.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from aeroprim._checks import check_array, check_positive
from aeroprim._errors import ValidationError
from aeroprim.io._demonstration import Demonstration

__all__ = ["minsnap_demonstration", "minsnap_demonstrations", "minsnap_trajectory"]


def minsnap_trajectory(waypoints: ArrayLike, yaw: ArrayLike | None = None, *, v_avg: float = 1.0) -> Any:
    """RotorPy's ``MinSnap`` through waypoints (its QP solved silently).

    Parameters
    ----------
    waypoints : array_like, shape (n, 3)
        m, at least 0.1 m apart (RotorPy merges closer ones).
    yaw : array_like, shape (n,), optional
        Heading at each waypoint, rad (default 0).
    v_avg : float
        Average speed, m/s: segment durations are their lengths over it.

    Returns
    -------
    rotorpy.trajectories.minsnap.MinSnap
    """
    from rotorpy.trajectories.minsnap import MinSnap

    pts = check_array(waypoints, "waypoints", ndim=2)
    if pts.shape[1] != 3 or pts.shape[0] < 2:
        raise ValidationError(f"waypoints: expected shape (n >= 2, 3), got {pts.shape}")
    if np.any(np.linalg.norm(np.diff(pts, axis=0), axis=1) <= 0.1):
        raise ValidationError("waypoints: RotorPy's MinSnap merges waypoints closer than 0.1 m; space them out")
    yaws = np.zeros(pts.shape[0]) if yaw is None else check_array(yaw, "yaw", shape=(pts.shape[0],))
    return MinSnap(pts, yaw_angles=yaws, v_avg=check_positive(v_avg, "v_avg"), verbose=False)


def minsnap_demonstration(
    waypoints: ArrayLike, yaw: ArrayLike | None = None, *, v_avg: float = 1.0, dt: float = 0.01,
) -> Demonstration:
    """Sample a minimum-snap trajectory as a 4-D demonstration (x, y, z, yaw; world ENU).

    Parameters
    ----------
    waypoints : array_like, shape (n, 3)
        m; at least 0.1 m apart.
    yaw : array_like, shape (n,), optional
        Heading at each waypoint, rad (default 0).
    v_avg : float
        Average speed, m/s (sets the duration: path length / v_avg).
    dt : float
        Sample step, s.

    Returns
    -------
    Demonstration
        With the planner's exact velocities and accelerations (``yd``, ``ydd``), system ``"quadrotor"``.
    """
    traj = minsnap_trajectory(waypoints, yaw, v_avg=v_avg)
    duration = float(traj.t_keyframes[-1])
    t = np.linspace(0.0, duration, max(round(duration / check_positive(dt, "dt")), 1) + 1)
    rows = [traj.update(ti) for ti in t]
    y = np.array([[*r["x"], r["yaw"]] for r in rows])
    yd = np.array([[*r["x_dot"], r["yaw_dot"]] for r in rows])
    ydd = np.array([[*r["x_ddot"], r["yaw_ddot"]] for r in rows])
    pts = np.asarray(waypoints, dtype=np.float64)
    return Demonstration(t=t, y=y, yd=yd, ydd=ydd, state_names=("x", "y", "z", "yaw"),
                         units=("m", "m", "m", "rad"), system="quadrotor", source="rotorpy.MinSnap",
                         sha256="", metadata={"format": "minsnap", "waypoints": pts.tolist(), "v_avg": v_avg,
                                              "frame": "ENU (RotorPy world)", "duration": duration})


def minsnap_demonstrations(
    start: ArrayLike, goals: ArrayLike, *, via: ArrayLike | None = None, v_avg: float = 1.0, dt: float = 0.01,
) -> Iterator[Demonstration]:
    """One minimum-snap demonstration per goal, from ``start`` (optionally through ``via``).

    Parameters
    ----------
    start : array_like, shape (4,)
        x, y, z (m), yaw (rad).
    goals : array_like, shape (n_goals, 4)
    via : array_like, shape (n_via, 3), optional
        Waypoints every demonstration passes through (between start and goal), m.
    v_avg, dt
        As for :func:`minsnap_demonstration`.

    Yields
    ------
    Demonstration
    """
    s = check_array(start, "start", shape=(4,))
    gs = check_array(goals, "goals", ndim=2)
    if gs.shape[1] != 4:
        raise ValidationError(f"goals: expected shape (n_goals, 4) (x, y, z, yaw), got {gs.shape}")
    mid = np.zeros((0, 3)) if via is None else check_array(via, "via", ndim=2)
    for g in gs:
        pts = np.vstack([s[:3], mid, g[:3]])
        yaw = np.concatenate([[s[3]], np.full(mid.shape[0], s[3]), [g[3]]])
        yield minsnap_demonstration(pts, yaw, v_avg=v_avg, dt=dt)
