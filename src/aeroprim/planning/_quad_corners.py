"""Routes with at most two corners around a world's boxes, kept clear on every point: tried before OMPL.

In a forest (boxes standing on the ground, the route below their tops) the shortest route usually bends around one
or two trees, and finding it takes well under a millisecond where OMPL's route takes a few (its free grid, its
search, the shortcut and the dense re-check, :func:`aeroprim.planning._route.global_route`).

* **Kept clear, exactly.** Each box's footprint ``[c - h, c + h]`` (x, y) widened by the inflation ``R`` on each
  side (plus ``1e-9`` m against rounding) is a rectangle the route's xy shadow must not meet. A point outside it is
  more than ``R`` from the footprint along x or along y, so more than ``R`` from the box in 3-D (the z gap only
  adds to the distance). A segment is tested on every point (the slab test, not samples). The route's corners
  lie inside the envelope shrunk by ``R`` (as its ends must), so all of it does (each coordinate is linear along
  a segment).
* **Which route.** Candidate corners are the widened rectangles' corners moved out by :data:`_EPS` (inside the
  envelope's xy box shrunk by ``R``, outside every widened rectangle). The route is the shortest in xy of
  ``start -> c -> goal`` and ``start -> a -> b -> goal`` whose segments meet no widened rectangle (two-corner
  routes tried in order of length, at most :data:`_MAX_PAIRS` of them); its heights go linearly with the xy
  length from the start's to the goal's. None when there is none (or the world has cylinders):
  the caller routes with OMPL.
* **Clearance.** :attr:`Route.clearance` is the least distance of the route's xy shadow from the boxes'
  footprints, exactly (:func:`aeroprim.planning._clearance._box_segment`): a lower bound of the route's 3-D
  clearance, equal to it where the route is below the boxes' tops and above their bottoms (a forest's trees).

A 2-D world is its own shadow: the same routes, the test and the clearance exact.
"""

from __future__ import annotations

import math
import time

import numpy as np
from numpy.typing import NDArray

from aeroprim.planning._clearance import _box_segment, _to_discs
from aeroprim.planning._route import Route
from aeroprim.planning._world import World

__all__ = ["corner_route"]

FloatArray = NDArray[np.float64]
#: How far (m) a candidate corner lies outside its widened rectangle, along x and along y.
_EPS = 1e-3
#: Added to the widened rectangles' half-widths against rounding in the slab test (m).
_PAD = 1e-9
#: Two-corner routes tested at most (the shortest first); beyond, OMPL routes.
_MAX_PAIRS = 128
_CHUNK = 32
_SIGNS = np.array([[-1.0, -1.0], [-1.0, 1.0], [1.0, -1.0], [1.0, 1.0]])


def meets(p: FloatArray, q: FloatArray, lo: FloatArray, hi: FloatArray) -> NDArray[np.bool_]:
    """Whether each segment ``p_s -> q_s`` (``p``, ``q``: (S, 2)) meets some closed rectangle ``[lo_k, hi_k]``
    (``lo``, ``hi``: (K, 2)), on every point of the segment (the slab test); (S,) bool.

    A direction below ``1e-200`` along an axis (zero) is taken as ``1e-200``: the slab's parameters are then huge
    or 0, so a segment along a rectangle's side line counts as meeting it (never the other way); the ends moved by
    less than ``1e-200`` m."""
    d = q - p
    d[np.abs(d) < 1e-200] = 1e-200
    inv = 1.0 / d  # (S, 2)
    t0 = np.zeros((p.shape[0], lo.shape[0]))
    t1 = np.ones((p.shape[0], lo.shape[0]))
    for i in range(2):
        u = (lo[None, :, i] - p[:, i, None]) * inv[:, i, None]  # (S, K)
        v = (hi[None, :, i] - p[:, i, None]) * inv[:, i, None]
        np.maximum(t0, np.minimum(u, v), out=t0)
        np.minimum(t1, np.maximum(u, v), out=t1)
    return np.asarray((t0 <= t1).any(axis=1))


def _shadow_clearance(world: World, pts: FloatArray) -> float:
    """The least distance of the polyline ``pts`` (M, 3)'s xy shadow from the boxes' footprints, exactly: boxes in
    the order of their circumscribed disc's distance (a lower bound), until that bound is no less than the least
    found (as :func:`aeroprim.planning._clearance.segment_clearance` does in 2-D)."""
    a, b = pts[:-1, :2], pts[1:, :2]
    c, h = world._box_c[:, :2], world._box_h[:, :2]
    ax, ay = a[:, 0:1], a[:, 1:2]
    dx, dy = b[:, 0:1] - ax, b[:, 1:2] - ay
    bound = _to_discs(ax, ay, dx, dy, c[:, 0], c[:, 1], np.hypot(h[:, 0], h[:, 1]))  # (S, K)
    s_idx, k_idx = np.unravel_index(np.argsort(bound, axis=None, kind="stable"), bound.shape)
    least = math.inf
    al, dl, cl, hl = a.tolist(), (b - a).tolist(), c.tolist(), h.tolist()
    for s, k, lb in zip(s_idx.tolist(), k_idx.tolist(), bound[s_idx, k_idx].tolist(), strict=True):
        if lb >= least:  # sorted: no later box can be nearer
            break
        (px, py), (qx, qy), (cx, cy), (hx, hy) = al[s], dl[s], cl[k], hl[k]
        least = min(least, _box_segment(px, py, qx, qy, cx, cy, hx, hy))
    return least


def corner_route(
    world: World, start: FloatArray, goal: FloatArray, inflate: float, *, max_turn: float = math.pi
) -> Route | None:
    """The shortest route from ``start`` to ``goal`` (dims,) with one or two corners keeping ``inflate`` (m) from the
    world's boxes and the envelope's faces on every point, or None; see the module docstring.

    Parameters
    ----------
    world : World
        Boxes only (else None); in 2-D the shadow is the world itself (the test and the clearance exact).
    start, goal : ndarray, shape (dims,)
    inflate : float
        m.
    max_turn : float
        The largest turn (rad, between a segment's direction and the next's) the route may make; a route turning
        more is not returned (None: the caller routes with OMPL). Default: any.

    Returns
    -------
    Route or None
        ``planner="corners"``, waypoints (3, dims) or (4, dims).
    """
    t_start = time.perf_counter()
    if world.dims not in (2, 3) or world.cylinders or not world.boxes:
        return None
    r = float(inflate)
    s, g = np.asarray(start, dtype=np.float64), np.asarray(goal, dtype=np.float64)
    lo_env, hi_env = world.low + r, world.high - r
    if np.any(np.minimum(s, g) < lo_env) or np.any(np.maximum(s, g) > hi_env):
        return None
    c, h = world._box_c[:, :2], world._box_h[:, :2]
    lo, hi = c - (h + (r + _PAD)), c + (h + (r + _PAD))  # (K, 2): the widened rectangles
    cand = (c[None] + (h + (r + _EPS))[None] * _SIGNS[:, None, :]).reshape(-1, 2)  # (4K, 2)
    inside = np.all((cand >= lo_env[:2]) & (cand <= hi_env[:2]), axis=1)  # (one in a widened rectangle: never seen)
    cand = cand[inside]
    s2, g2 = s[:2], g[:2]
    n = cand.shape[0]
    ends = np.empty((2 * n, 2))
    ends[:n], ends[n:] = s2, g2
    seen = ~meets(ends, np.concatenate([cand, cand]), lo, hi)  # from the start, to the goal
    first, last = np.flatnonzero(seen[:n]), np.flatnonzero(seen[n:])
    if not (first.size and last.size):
        return None
    ds, dg = np.hypot(*(cand - s2).T), np.hypot(*(cand - g2).T)
    best, corners = math.inf, np.empty(0, dtype=np.intp)
    one = np.intersect1d(first, last, assume_unique=True)
    if one.size:
        k = int(one[np.argmin(ds[one] + dg[one])])
        best, corners = float(ds[k] + dg[k]), np.array([k])
    a = np.repeat(first, last.size)
    b = np.tile(last, first.size)
    ab = cand[b] - cand[a]
    length = ds[a] + np.hypot(ab[:, 0], ab[:, 1]) + dg[b]
    ok = (length < best) & (a != b)
    order = np.flatnonzero(ok)[np.argsort(length[ok], kind="stable")][:_MAX_PAIRS]
    for i in range(0, order.size, _CHUNK):
        part = order[i : i + _CHUNK]
        seen_ab = np.flatnonzero(~meets(cand[a[part]], cand[b[part]], lo, hi))
        if seen_ab.size:  # the first in order of length
            j = int(part[seen_ab[0]])
            corners = np.array([a[j], b[j]])
            break
    if corners.size == 0:
        return None
    xy = np.vstack([s2, cand[corners], g2])
    run = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))])
    if run[-1] <= 0.0:
        return None
    pts = xy if world.dims == 2 else np.column_stack([xy, s[2] + (run / run[-1]) * (g[2] - s[2])])
    pts[-1] = g
    seg = np.diff(pts, axis=0)
    norms = np.linalg.norm(seg, axis=1)
    if max_turn < math.pi:
        cos = np.einsum("ij,ij->i", seg[:-1], seg[1:]) / (norms[:-1] * norms[1:])
        if float(np.arccos(np.clip(cos, -1.0, 1.0)).max()) > max_turn:
            return None
    length = float(np.sum(norms))
    return Route(
        waypoints=pts,
        length=length,
        inflate=r,
        clearance=_shadow_clearance(world, pts),
        planner="corners",
        iterations=0,
        seconds=time.perf_counter() - t_start,
    )
