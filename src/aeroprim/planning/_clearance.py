"""The least clearance of many points from a world's obstacles and envelope, exactly, evaluated where it can be least.

The clearance ``min(signed distance, envelope distance)`` is 1-Lipschitz, so a point's clearance is at least a
nearby evaluated point's less the distance between them: :func:`least_clearance` evaluates every
``stride``-th point, then only the points whose bound does not exceed the least value found. The quadrotor's
tube check (:func:`aeroprim.planning._quad_planner.tube_clearance`) and the straight route's check
(:func:`aeroprim.planning._route_plan.straight_route`, 3-D) use it.

In 2-D, :func:`segment_clearance` finds the least clearance over every point of a polyline's segments exactly
(discs by the nearest point, boxes by their vertices or, where a segment enters one, by the kinks of the signed
distance inside), and :func:`segment_keeps` decides whether a segment keeps a clearance from the few boxes near
it: the straight route, the corner cuts and OMPL's route's final check are decided on every point, not on
samples.
"""

from __future__ import annotations

import math
import weakref
from typing import Any

import numpy as np
from numpy.typing import NDArray

from aeroprim._errors import ShapeError
from aeroprim.planning._world import World

__all__ = ["least_clearance", "point_keeps", "segment_clearance", "segment_keeps"]

FloatArray = NDArray[np.float64]


#: Slack (m) of the bound test: a point is evaluated when its bound is within this of the least value found,
#: so that rounding in the bound never leaves out a point that could be the minimum.
_SLACK = 1e-9


def _nearest(world: World, p: FloatArray) -> tuple[FloatArray, NDArray[np.intp]]:
    """:meth:`World.nearest_obstacle` of the points ``p`` (P, dims), with the same floating-point operations (so
    the same distances and indices, ties to the first obstacle) in fewer numpy calls: the per-obstacle
    distances written into one (P, n_obstacles) array, the per-axis terms updated in place."""
    n_p, dims = p.shape
    nb, nc = len(world.boxes), len(world.cylinders)
    per = np.empty((n_p, nb + nc))
    if nb:
        c, h = world._box_c, world._box_h
        outside = deepest = None
        for i in range(dims):  # q = |p_i - c_i| - h_i; World sums max(q, 0)^2 from 0 and keeps the largest q
            q = np.subtract(p[:, i, None], c[:, i])
            np.abs(q, out=q)
            q -= h[:, i]
            if deepest is None:
                deepest = q.copy()
            else:
                np.maximum(deepest, q, out=deepest)
            np.maximum(q, 0.0, out=q)
            np.square(q, out=q)
            if outside is None:
                outside = q
            else:
                outside += q
        assert outside is not None and deepest is not None
        box = per[:, :nb]
        np.sqrt(outside, out=box)
        np.minimum(deepest, 0.0, out=deepest)
        box += deepest
    if nc:
        cyl = world._cyl
        dr = np.hypot(p[:, None, 0] - cyl[:, 0], p[:, None, 1] - cyl[:, 1]) - cyl[:, 2]  # (P, C)
        if dims == 2:
            per[:, nb:] = dr
        else:
            dz = np.abs(p[:, None, 2] - cyl[:, 3]) - cyl[:, 4]
            per[:, nb:] = np.hypot(np.maximum(dr, 0.0), np.maximum(dz, 0.0)) + np.minimum(np.maximum(dr, dz), 0.0)
    k = per.argmin(axis=1)
    return per[np.arange(n_p), k], k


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
        coarse = np.concatenate((coarse, (n - 1,)))
    sd = np.full(n, np.inf)
    idx = np.full(n, -1, dtype=np.intp)
    env = np.full(n, np.inf) if envelope else None
    pc = points[coarse]
    obstacles = world.n_obstacles > 0
    if obstacles:
        sd_c, idx[coarse] = _nearest(world, pc)
        sd[coarse] = sd_c
    else:
        sd_c = sd[coarse]
    if env is not None:  # World.bounds_distance's operations
        env_c = np.minimum(pc - world.low, world.high - pc).min(axis=1)
        env[coarse] = env_c
        clear_c = np.minimum(sd_c, env_c)
    else:
        clear_c = sd_c
    nearest = np.rint(np.arange(n) / stride).astype(np.intp)
    np.minimum(nearest, coarse.size - 1, out=nearest)
    d = points - points[coarse[nearest]]
    dist2 = d[:, 0] * d[:, 0]
    for i in range(1, d.shape[1]):  # by columns: no reduction over a 2- or 3-long axis
        dist2 = dist2 + d[:, i] * d[:, i]
    bound = clear_c[nearest]
    bound -= np.sqrt(dist2)
    if offset is None:
        least = float(clear_c.min())
    else:
        least = float((clear_c - offset[coarse]).min())
        bound -= offset
    bound[coarse] = np.inf  # evaluated already
    todo = (bound <= least + _SLACK).nonzero()[0]
    if todo.size:
        pt = points[todo]
        if obstacles:
            sd[todo], idx[todo] = _nearest(world, pt)
        if env is not None:
            env[todo] = np.minimum(pt - world.low, world.high - pt).min(axis=1)
    clear = sd if env is None else np.minimum(sd, env)  # +inf where not evaluated
    k = int((clear if offset is None else clear - offset).argmin())
    return clear, k, int(-1 if env is not None and env[k] < sd[k] else idx[k])


def _box_segment(ax: float, ay: float, dx: float, dy: float, cx: float, cy: float, hx: float, hy: float) -> float:
    """The least signed distance to the box (centre ``c``, half-widths ``h``) over the segment ``a -> a + d``.

    Apart from the box: the least distance between two disjoint convex polygons is from a vertex of one to the
    other, so it is the least of the ends' distances to the box and the corners' distances to the segment.
    Meeting it: inside, the signed distance ``max(|x - cx| - hx, |y - cy| - hy)`` is convex and piecewise linear
    along the segment, so its least is at an end or a kink (``x = cx``, ``y = cy``, or the two terms equal)."""

    def sd(x: float, y: float) -> float:  # World.signed_distance's operations
        q0, q1 = abs(x - cx) - hx, abs(y - cy) - hy
        o0, o1 = max(q0, 0.0), max(q1, 0.0)
        return math.sqrt(o0 * o0 + o1 * o1) + min(max(q0, q1), 0.0)

    bx, by = ax + dx, ay + dy
    least = min(sd(ax, ay), sd(bx, by))
    lo_x, hi_x, lo_y, hi_y = cx - hx, cx + hx, cy - hy, cy + hy
    t0, t1 = 0.0, 1.0  # the part of the segment in the closed box (slabs)
    for p, d, lo, hi in ((ax, dx, lo_x, hi_x), (ay, dy, lo_y, hi_y)):
        if d == 0.0:
            if p < lo or p > hi:
                t0, t1 = 1.0, 0.0
        else:
            u, v = (lo - p) / d, (hi - p) / d
            t0, t1 = max(t0, min(u, v)), min(t1, max(u, v))
    if t0 > t1:  # apart: the corners' distances to the segment
        dd = dx * dx + dy * dy
        for qx, qy in ((lo_x, lo_y), (lo_x, hi_y), (hi_x, lo_y), (hi_x, hi_y)):
            t = 0.0 if dd <= 0.0 else min(max(((qx - ax) * dx + (qy - ay) * dy) / dd, 0.0), 1.0)
            ex, ey = ax + t * dx - qx, ay + t * dy - qy
            least = min(least, math.sqrt(ex * ex + ey * ey))
        return least
    kinks = []
    if dx != 0.0:
        kinks.append((cx - ax) / dx)
    if dy != 0.0:
        kinks.append((cy - ay) / dy)
    for sx in (1.0, -1.0):  # sx (x - cx) - hx = sy (y - cy) - hy
        for sy in (1.0, -1.0):
            den = sx * dx - sy * dy
            if den != 0.0:
                kinks.append((sy * (ay - cy) - hy - sx * (ax - cx) + hx) / den)
    for t in kinks:
        if 0.0 < t < 1.0:
            least = min(least, sd(ax + t * dx, ay + t * dy))
    return least


def _to_discs(ax: Any, ay: Any, dx: Any, dy: Any, cx: FloatArray, cy: FloatArray, r: FloatArray) -> FloatArray:
    """Signed distance of the discs (centres ``cx, cy``, radii ``r``, (K,)) to the segments ``a -> a + d``
    (floats, or (S, 1) columns): ``|c - p*| - r`` with ``p*`` the segment's point nearest the centre, (K,) or
    (S, K)."""
    dd = dx * dx + dy * dy
    inv = np.divide(1.0, dd, out=np.zeros_like(dd), where=dd > 0.0) if isinstance(dd, np.ndarray) else (
        1.0 / dd if dd > 0.0 else 0.0)  # a point: t = 0
    t = np.minimum(np.maximum(((cx - ax) * dx + (cy - ay) * dy) * inv, 0.0), 1.0)
    ex, ey = ax + t * dx - cx, ay + t * dy - cy
    return np.asarray(np.sqrt(ex * ex + ey * ey) - r)


_Rect = tuple[float, float, float, float]
_BOXES: weakref.WeakKeyDictionary[World, tuple[list[_Rect], list[list[float]], list[list[float]]]] = (
    weakref.WeakKeyDictionary())


def _boxes(world: World) -> tuple[list[_Rect], list[list[float]], list[list[float]]]:
    """``(rects, centres, half_widths)`` of the world's boxes as Python floats: ``(x_low, x_high, y_low, y_high)``
    from the centres -+ the half-widths, and the centres and half-widths (World's own) as lists; cached per
    world."""
    hit = _BOXES.get(world)
    if hit is None:
        c, h = world._box_c, world._box_h
        lo, hi = (c - h).tolist(), (c + h).tolist()
        rects = [(a[0], b[0], a[1], b[1]) for a, b in zip(lo, hi, strict=True)]
        hit = _BOXES[world] = (rects, c.tolist(), h.tolist())
    return hit


def point_keeps(world: World, p: FloatArray, inflate: float) -> bool:
    """Whether the point ``p`` (dims,) is at least ``inflate`` from every obstacle: ``World.signed_distance(p) >=
    inflate``, decided on Python floats with the same operations for the boxes (those with a per-axis gap
    ``|p_i - c_i| - h_i`` already at least ``inflate`` skipped: their distance is at least that gap), the
    cylinders by :meth:`World.signed_distance`. The envelope is not looked at."""
    if world.cylinders and float(np.min(world._per_obstacle(np.asarray(p, dtype=np.float64).reshape(1, -1))
                                         [:, len(world.boxes):])) < inflate:
        return False
    if not world.boxes:
        return True
    _, cl, hl = _boxes(world)
    q = [float(v) for v in p]
    if len(q) == 2:  # the same, unrolled
        x, y = q
        for (cx, cy), (hx, hy) in zip(cl, hl, strict=True):
            gx = abs(x - cx) - hx
            if gx >= inflate:
                continue
            gy = abs(y - cy) - hy
            if gy >= inflate:
                continue
            ox, oy = max(gx, 0.0), max(gy, 0.0)
            if math.sqrt(0.0 + ox * ox + oy * oy) + min(max(gx, gy), 0.0) < inflate:
                return False
        return True
    if len(q) == 3:
        x, y, z = q
        for (cx, cy, cz), (hx, hy, hz) in zip(cl, hl, strict=True):
            gx = abs(x - cx) - hx
            if gx >= inflate:
                continue
            gy = abs(y - cy) - hy
            if gy >= inflate:
                continue
            gz = abs(z - cz) - hz
            if gz >= inflate:
                continue
            ox, oy, oz = max(gx, 0.0), max(gy, 0.0), max(gz, 0.0)
            if math.sqrt(0.0 + ox * ox + oy * oy + oz * oz) + min(max(gx, gy, gz), 0.0) < inflate:
                return False
        return True
    raise ShapeError(f"p: expected 2 or 3 coordinates, got {len(q)}")


def segment_clearance(world: World, a: FloatArray, b: FloatArray, *, envelope: bool = True) -> float:
    """The least clearance ``min(signed distance, envelope distance)`` over every point of the segments
    ``a_k -> b_k`` (2-D), exactly (not sampled).

    * A disc: ``|c - p*| - R``, ``p*`` the segment's point nearest the centre (vectorized over all).
    * A box: where its circumscribed disc's distance (a lower bound of the box's: the box lies in the disc) is
      below the least found so far, in the order of those bounds, exactly (:func:`_box_segment`).
    * The envelope's faces: each coordinate is linear along a segment, so the least is at an end.

    Parameters
    ----------
    world : World
        2-D.
    a, b : ndarray, shape (S, 2)
        The segments' ends.
    envelope : bool
        Include the distance to the envelope's faces (default).

    Returns
    -------
    float
        ``+inf`` with nothing to be near (no obstacle, ``envelope=False``).
    """
    if world.dims != 2:
        raise ShapeError(f"world: expected a 2-D world, got {world.dims}-D")
    a = np.asarray(a, dtype=np.float64).reshape(-1, 2)
    b = np.asarray(b, dtype=np.float64).reshape(-1, 2)
    least = math.inf
    if envelope:
        least = float(min(np.min(a - world.low), np.min(world.high - a), np.min(b - world.low),
                          np.min(world.high - b)))
    if not world.n_obstacles:
        return least
    ax, ay = a[:, 0:1], a[:, 1:2]  # (S, 1) against the obstacles (K,)
    dx, dy = b[:, 0:1] - ax, b[:, 1:2] - ay
    if world.cylinders:
        cyl = world._cyl
        least = min(least, float(np.min(_to_discs(ax, ay, dx, dy, cyl[:, 0], cyl[:, 1], cyl[:, 2]))))
    if world.boxes:
        c, h = world._box_c, world._box_h
        bound = _to_discs(ax, ay, dx, dy, c[:, 0], c[:, 1], np.hypot(h[:, 0], h[:, 1]))  # (S, B): at most the box's
        s_idx, k_idx = np.nonzero(bound < least)
        if s_idx.size:
            low = bound[s_idx, k_idx]
            order = np.argsort(low, kind="stable")
            al, dl, cl, hl = a.tolist(), (b - a).tolist(), c.tolist(), h.tolist()
            for s, k, lb in zip(s_idx[order].tolist(), k_idx[order].tolist(), low[order].tolist(), strict=True):
                if lb >= least:  # sorted: no later box can be nearer
                    break
                (px, py), (qx, qy), (cx, cy), (hx, hy) = al[s], dl[s], cl[k], hl[k]
                least = min(least, _box_segment(px, py, qx, qy, cx, cy, hx, hy))
    return least


def segment_keeps(world: World, a: FloatArray, b: FloatArray, inflate: float) -> bool:
    """Whether every point of the segment ``a -> b`` (2-D) keeps ``inflate`` from the obstacles and the
    envelope's faces: :func:`segment_clearance` ``>= inflate``, decided from the boxes whose bounding box widened
    by ``inflate`` (and ``1e-9`` m for rounding) meets the segment's (the others are at least ``inflate`` away),
    those with their centres nearest the segment first, stopping at the first one closer."""
    if world.dims != 2:
        raise ShapeError(f"world: expected a 2-D world, got {world.dims}-D")
    ax, ay = float(a[0]), float(a[1])
    bx, by = float(b[0]), float(b[1])
    (lx, ly), (hx_, hy_) = world.low.tolist(), world.high.tolist()
    if min(ax - lx, ay - ly, hx_ - ax, hy_ - ay, bx - lx, by - ly, hx_ - bx, hy_ - by) < inflate:
        return False
    if world.cylinders:
        cyl = world._cyl
        if float(np.min(_to_discs(ax, ay, bx - ax, by - ay, cyl[:, 0], cyl[:, 1], cyl[:, 2]))) < inflate:
            return False
    if not world.boxes:
        return True
    rects, cl, hl = _boxes(world)
    w = inflate + _SLACK  # (the corners are the centres -+ the half-widths: a rounding from World's)
    x0, x1 = min(ax, bx) - w, max(ax, bx) + w
    y0, y1 = min(ay, by) - w, max(ay, by) + w
    near = [k for k, (l0, h0, l1, h1) in enumerate(rects) if l0 <= x1 and h0 >= x0 and l1 <= y1 and h1 >= y0]
    if not near:
        return True
    dx, dy = bx - ax, by - ay
    if len(near) > 4:  # the centres nearest the segment first (a violation is found sooner; any order decides)
        dd = dx * dx + dy * dy
        key = []
        for k in near:
            cx, cy = cl[k]
            t = 0.0 if dd <= 0.0 else min(max(((cx - ax) * dx + (cy - ay) * dy) / dd, 0.0), 1.0)
            ex, ey = ax + t * dx - cx, ay + t * dy - cy
            key.append(ex * ex + ey * ey)
        near = [k for _, k in sorted(zip(key, near, strict=True))]
    for k in near:
        (cx, cy), (hx, hy) = cl[k], hl[k]
        if _box_segment(ax, ay, dx, dy, cx, cy, hx, hy) < inflate:
            return False
    return True
