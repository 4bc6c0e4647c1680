"""The least clearance of many points from a world's obstacles and envelope, exactly, evaluated where it can be least.

The clearance ``min(signed distance, envelope distance)`` is 1-Lipschitz, so a point's clearance is at least a
nearby evaluated point's less the distance between them: :func:`least_clearance` evaluates every
``stride``-th point, then only the points whose bound does not exceed the least value found. The quadrotor's
tube check (:func:`aeroprim.planning._quad_planner.tube_clearance`) and the straight route's check
(:func:`aeroprim.planning._route_plan.straight_route`) use it.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from aeroprim.planning._world import World

__all__ = ["least_clearance"]

FloatArray = NDArray[np.float64]


#: Slack (m) of the bound test: a point is evaluated when its bound is within this of the least value found,
#: so that rounding in the bound never leaves out a point that could be the minimum.
_SLACK = 1e-9


def least_clearance(world: World, points: FloatArray, stride: int = 16, *, offset: FloatArray | None = None,
                    envelope: bool = True) -> tuple[FloatArray, int, int]:
    """The least of ``min(signed distance, envelope distance) - offset`` over ``points`` (N, dims), exactly, with
    the obstacle distance evaluated on every ``stride``-th point and only where the minimum can be.

    Every point's clearance is at least its nearest evaluated point's less the distance between them (the
    clearance is 1-Lipschitz), so only the points whose bound (less their ``offset``) is at most the least
    evaluated value (plus ``1e-9`` m for rounding) are evaluated too; the others cannot be the minimum. The
    result is the same as evaluating every point (ties: the first index).

    Parameters
    ----------
    world : World
    points : ndarray, shape (N, dims)
    stride : int
    offset : ndarray, shape (N,), optional
        Subtracted from each point's clearance before the minimum (e.g. a tube's radius); default 0.
    envelope : bool
        Include the distance to the envelope's faces (default); else the signed distance alone.

    Returns
    -------
    clear : ndarray, shape (N,)
        The clearance (without ``offset``), exact where evaluated, ``+inf`` elsewhere (never the minimum).
    k : int
        The index of the minimum of ``clear - offset``.
    obstacle : int
        The nearest obstacle there (-1: the envelope).
    """
    n = points.shape[0]
    coarse = np.arange(0, n, stride)
    if coarse[-1] != n - 1:
        coarse = np.append(coarse, n - 1)
    sd = np.full(n, np.inf)
    env = np.full(n, np.inf)
    idx = np.full(n, -1, dtype=np.intp)
    pc = points[coarse]
    sd[coarse], idx[coarse] = world.nearest_obstacle(pc)
    if envelope:
        env[coarse] = world.bounds_distance(pc)
    clear_c = np.minimum(sd[coarse], env[coarse])
    nearest = np.clip(np.rint(np.arange(n) / stride).astype(np.intp), 0, coarse.size - 1)
    d = points - points[coarse[nearest]]
    dist2 = d[:, 0] * d[:, 0]
    for i in range(1, d.shape[1]):  # by columns: no reduction over a 2- or 3-long axis
        dist2 = dist2 + d[:, i] * d[:, i]
    bound = clear_c[nearest] - np.sqrt(dist2)
    least = float(np.min(clear_c if offset is None else clear_c - offset[coarse]))
    if offset is not None:
        bound = bound - offset
    bound[coarse] = np.inf  # evaluated already
    todo = np.flatnonzero(bound <= least + _SLACK)
    if todo.size:
        pt = points[todo]
        sd[todo], idx[todo] = world.nearest_obstacle(pt)
        if envelope:
            env[todo] = world.bounds_distance(pt)
    clear = np.minimum(sd, env)  # +inf where not evaluated
    k = int(np.argmin(clear if offset is None else clear - offset))
    return clear, k, int(-1 if env[k] < sd[k] else idx[k])
