"""A 2-D route pulled taut with the free grid's motion check, in place of OMPL's ``PathSimplifier``.

OMPL's simplifier asks the Python motion check about 200 times a 2-D route (reducing vertices, shortcutting between
points of segments, B-spline smoothing; about 1.5 ms of a route's 4 ms). :func:`pull_taut` asks it about 38 times
(the same check, :func:`aeroprim.planning._motion.motion_check`), in three passes over RRT-Connect's path:

1. vertices: from each kept vertex straight to the farthest later vertex the check accepts;
2. forward, along that polyline sampled every ``spacing`` (its vertices kept exactly): from each kept point to the
   last point if the check accepts it, else to a point found by bisection (one the check accepts, the one after it
   refused);
3. backward, the same from the goal along the result of 2 (the forward pass leaves its corners where the path
   first sees past an obstacle; the backward pass moves them to where the goal's side does too).

Every segment of the result passed the check (or is a piece of one that did), so the route keeps the inflation
up to the grid and motion resolution as OMPL's simplified one does; :func:`aeroprim.planning.global_route`
re-checks it exactly along its segments. On the 90 OMPL routes of the 100 benchmark forests: 38 checks a route
against OMPL's 215, routes 0.8 % shorter (14.58 m mean against 14.70 m), corners sharper (median turn 23 deg
against 18 deg: the pulled route has fewer, larger turns).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

__all__ = ["pull_taut"]

FloatArray = NDArray[np.float64]
Check = Callable[[float, float, float, float], bool]
Points = list[tuple[float, float]]


def _farthest(pts: Points, check: Check) -> Points:
    """From each kept vertex (the first, then each one chosen), the farthest later vertex ``check`` accepts the
    motion to (the next vertex when none: the path's own edge)."""
    keep = [pts[0]]
    i, n = 0, len(pts)
    while i < n - 1:
        (x0, y0), j = pts[i], i + 1
        for c in range(n - 1, i + 1, -1):
            if check(x0, y0, pts[c][0], pts[c][1]):
                j = c
                break
        keep.append(pts[j])
        i = j
    return keep


def _bisect(pts: Points, check: Check) -> Points:
    """From each kept point, the last point when ``check`` accepts the motion to it, else a point found by
    bisection between the next point (taken as seen: the segment to it is part of one the check accepted) and
    the last: a point the check accepts with the one after it refused."""
    keep = [pts[0]]
    i, n = 0, len(pts)
    while i < n - 1:
        x0, y0 = pts[i]
        ok, bad = i + 1, n
        if ok < n - 1 and check(x0, y0, pts[-1][0], pts[-1][1]):
            ok = n - 1
        while bad - ok > 1:
            c = (ok + bad) // 2
            if check(x0, y0, pts[c][0], pts[c][1]):
                ok = c
            else:
                bad = c
        keep.append(pts[ok])
        i = ok
    return keep


def _sampled(pts: Points, spacing: float) -> Points:
    """The polyline ``pts`` with ``m - 1`` points inserted evenly on each segment (``m = ceil(length / spacing)``,
    at least 1), its vertices kept exactly."""
    out = [pts[0]]
    for (ax, ay), (bx, by) in itertools.pairwise(pts):
        dx, dy = bx - ax, by - ay
        m = max(1, math.ceil(math.sqrt(dx * dx + dy * dy) / spacing))
        out.extend((ax + dx * (k / m), ay + dy * (k / m)) for k in range(1, m))
        out.append((bx, by))
    return out


def pull_taut(points: FloatArray, check: Check, spacing: float = 0.25) -> FloatArray:
    """The polyline ``points`` pulled taut: the three passes of the module docstring.

    Parameters
    ----------
    points : ndarray, shape (K, 2)
        A path whose segments ``check`` accepts (OMPL's solution), start first, goal last.
    check : callable
        ``check(x0, y0, x1, y1) -> bool``: whether the motion ``(x0, y0) -> (x1, y1)`` is free.
    spacing : float
        Of the points the passes 2 and 3 may cut at (m).

    Returns
    -------
    ndarray, shape (K', 2)
        The same first and last points, exactly.
    """
    pts: Points = [(float(x), float(y)) for x, y in np.asarray(points, dtype=np.float64).tolist()]
    if len(pts) < 3:
        return np.array(pts, dtype=np.float64)
    pts = _farthest(pts, check)
    pts = _bisect(_sampled(pts, spacing), check)
    pts = _bisect(_sampled(pts, spacing)[::-1], check)[::-1]
    return np.array(pts, dtype=np.float64)
