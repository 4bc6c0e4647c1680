"""Rounding a route's sharp corners inside the inflated free space, so that pieces that fly forward can follow it.

OMPL's simplified route is a shortest polyline; its corners can turn by more than a vehicle that cannot fly
backwards takes in one piece (the 2-D UAV: a target behind its direction of flight is refused). A corner
``v`` between the unit directions ``u_in`` and ``u_out`` that turns by more than ``max_turn`` is cut: it is
replaced by ``v - d u_in`` and ``v + d u_out`` (``d`` a fraction of the shorter adjacent segment), which splits
the turn into two of half the angle, when the new segment keeps the inflation (in 2-D every point of it,
exactly: :func:`aeroprim.planning._clearance.segment_keeps`; in 3-D densely checked against the exact signed
distance and the envelope). Passes repeat until no corner is sharper or none can be cut.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
from numpy.typing import NDArray

from aeroprim._checks import check_int, check_positive
from aeroprim.planning._clearance import segment_keeps
from aeroprim.planning._world import World

__all__ = ["round_corners", "turn_angles"]

FloatArray = NDArray[np.float64]


def turn_angles(waypoints: FloatArray) -> FloatArray:
    """Turn (rad, in [0, pi]) at each interior vertex of a polyline (K, dims), shape (K - 2,)."""
    d = np.diff(waypoints, axis=0)
    u = d / np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-12)
    return np.asarray(np.arccos(np.clip(np.sum(u[:-1] * u[1:], axis=1), -1.0, 1.0)))


def _clear(world: World, a: FloatArray, b: FloatArray, inflate: float, spacing: float) -> bool:
    """Whether ``a -> b`` keeps ``inflate`` from the obstacles and the envelope's faces: in 2-D every point of it
    (:func:`aeroprim.planning._clearance.segment_keeps`, exact), in 3-D every sample (those of
    :func:`aeroprim.planning._route.densify`, at most ``spacing`` apart). Each coordinate of the samples is
    monotone along the segment, so the distance to the faces is least at the first or the last sample: only
    those two are measured for it."""
    if world.dims == 2:
        return segment_keeps(world, a, b, inflate)
    d = b - a
    m = max(1, int(np.ceil(np.linalg.norm(d) / spacing)))
    pts = np.empty((m + 1, a.size))
    pts[0] = a
    pts[1:] = a + d * (np.arange(1, m + 1) / m)[:, None]  # densify's samples
    if float(np.min(world.bounds_distance(pts[[0, -1]]))) < inflate:
        return False
    if not world.n_obstacles:
        return True
    # the least over the samples and the obstacles of their distances: signed_distance's least, without the
    # nearest obstacle's index it finds per sample
    return bool(float(world._per_obstacle(pts).min()) >= inflate)


def round_corners(world: World, waypoints: FloatArray, inflate: float, *, max_turn: float = math.radians(60.0),
                  fraction: float = 0.35, passes: int = 4, spacing: float = 0.02) -> FloatArray:
    """Cut the corners sharper than ``max_turn`` where the cut keeps ``inflate``; see the module docstring.

    Parameters
    ----------
    world : World
    waypoints : ndarray, shape (K, dims)
        Start first, goal last; both are kept.
    inflate : float
        Clearance (m) every new segment keeps.
    max_turn : float
        rad.
    fraction : float
        ``d`` as a fraction of the shorter adjacent segment (of its part left by earlier cuts), in (0, 0.5].
    passes : int
    spacing : float
        Of the dense check (m).

    Returns
    -------
    ndarray, shape (K', dims)
    """
    r = check_positive(inflate, "inflate", allow_zero=True)
    check_positive(max_turn, "max_turn")
    check_int(passes, "passes", minimum=0)
    if not 0.0 < fraction <= 0.5:
        raise ValueError(f"fraction: expected a value in (0, 0.5], got {fraction}")
    pts = np.asarray(waypoints, dtype=np.float64)
    if pts.ndim == 2 and pts.shape[1] == 2:
        return _round_2d(world, pts, r, max_turn, fraction, passes)
    for _ in range(passes):
        if pts.shape[0] < 3:
            break
        turns = turn_angles(pts)
        if not np.any(turns > max_turn):
            break
        out = [pts[0]]
        changed = False
        for k in range(1, pts.shape[0] - 1):
            v = pts[k]
            if turns[k - 1] <= max_turn:
                out.append(v)
                continue
            a, b = out[-1], pts[k + 1]
            la, lb = float(np.linalg.norm(v - a)), float(np.linalg.norm(b - v))
            d = fraction * min(la, lb)
            p1 = v + (a - v) * (d / la)
            p2 = v + (b - v) * (d / lb)
            if d > 1e-3 and _clear(world, p1, p2, r, spacing):
                out.extend([p1, p2])
                changed = True
            else:
                out.append(v)
        out.append(pts[-1])
        pts = np.array(out)
        if not changed:
            break
    return pts


def _turns_2d(pts: list[list[float]]) -> list[float]:
    """:func:`turn_angles` of a 2-D polyline given as ``[x, y]`` lists, on Python floats (the same operations)."""
    units = []
    for (x0, y0), (x1, y1) in itertools.pairwise(pts):
        dx, dy = x1 - x0, y1 - y0
        n = max(math.sqrt(dx * dx + dy * dy), 1e-12)
        units.append((dx / n, dy / n))
    return [math.acos(min(max(ux * vx + uy * vy, -1.0), 1.0))
            for (ux, uy), (vx, vy) in itertools.pairwise(units)]


def _round_2d(world: World, pts: FloatArray, r: float, max_turn: float, fraction: float,
              passes: int) -> FloatArray:
    """:func:`round_corners` of a 2-D polyline on Python floats (the same operations as the N-D loop; a cut is
    decided exactly, :func:`aeroprim.planning._clearance.segment_keeps`); ``pts`` itself when nothing is cut."""
    cur = pts.tolist()
    changed_any = False
    for _ in range(passes):
        if len(cur) < 3:
            break
        turns = _turns_2d(cur)
        if not any(t > max_turn for t in turns):
            break
        out = [cur[0]]
        changed = False
        for k in range(1, len(cur) - 1):
            v = cur[k]
            if turns[k - 1] <= max_turn:
                out.append(v)
                continue
            (ax, ay), (bx, by), (vx, vy) = out[-1], cur[k + 1], v
            la = math.sqrt((vx - ax) * (vx - ax) + (vy - ay) * (vy - ay))
            lb = math.sqrt((bx - vx) * (bx - vx) + (by - vy) * (by - vy))
            d = fraction * min(la, lb)
            if d > 1e-3:
                fa, fb = d / la, d / lb
                p1 = [vx + (ax - vx) * fa, vy + (ay - vy) * fa]
                p2 = [vx + (bx - vx) * fb, vy + (by - vy) * fb]
                if segment_keeps(world, p1, p2, r):  # type: ignore[arg-type]
                    out.extend([p1, p2])
                    changed = True
                    continue
            out.append(v)
        out.append(cur[-1])
        cur = out
        changed_any = changed_any or changed
        if not changed:
            break
    return np.array(cur, dtype=np.float64) if changed_any else pts
