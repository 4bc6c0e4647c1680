"""OMPL's 3-D motion check on the packed free grid in one Python call a motion: the states OMPL's own check looks at.

OMPL's ``DiscreteMotionValidator`` checks a motion ``s1 -> s2`` at ``s2`` and at the states
``s1 + (s2 - s1) j / nd`` for ``j = 1 .. nd - 1``, ``nd = ceil(|s2 - s1| / L)`` with ``L`` the space's longest
valid segment (``maximum extent x resolution fraction``), each through the Python validity callback: about 700
callbacks a route in a RotorPy forest, each paying OMPL's call into Python (about 1.1 us) for a look-up of one
bit (:class:`aeroprim.planning._route.FreeBits`). :func:`quad_motion_validator` makes one Python call a motion
and looks the same states up (``s2`` first, then every 8th state, then the rest: a motion into a tree usually
fails early; in 37 RotorPy forests a route's ~50 motions were 35 refused after 106 look-ups in all and 15
accepted with 553 states), the rest of a motion of :data:`_VECTOR` states or more in one numpy pass, with the
same floating-point operations as OMPL (``from + (to - from) t``, the distance as ``sqrt`` of the summed
squares, ``(double) j / nd``) and the nearest node as the callback finds it (``(x - low) / h``'s product with
``1 / h``, plus a half, truncated). It accepts exactly the motions OMPL's check accepts, so OMPL's random choices
and the route are the same (tested against OMPL's ``validSegmentCount`` and ``interpolate``, and on RotorPy
forests).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from aeroprim.planning._grid3d import ColumnGrid

if TYPE_CHECKING:
    from aeroprim.planning._route import FreeBits

__all__ = ["quad_motion_validator", "shortcut_3d", "state_validity"]

_CLASS: list[Any] = []
_PAIRS: dict[int, Any] = {}  # np.triu_indices(k, 2) by k
_REST: dict[int, Any] = {}  # by nd (_rest)
_MASK = np.array([128, 64, 32, 16, 8, 4, 2, 1], dtype=np.uint8)  # node n's bit in its byte: _MASK[n & 7]
#: Motions of at least this many states have the states after the coarse pass looked up at once (numpy: about
#: 30 us, the Python loop about 1.2 us a state on the 2-core machine).
_VECTOR = 32


def _rest(nd: int) -> Any:
    """``j / nd`` (M, 1) for the states ``j = 1 .. nd - 1`` not on the coarse pass (``j % 8 != 4``), as OMPL
    computes ``(double) j / nd``; cached by ``nd``, read only."""
    hit = _REST.get(nd)
    if hit is None:
        j = np.arange(1, nd)
        j = j[(j & 7) != 4]
        hit = _REST[nd] = j[:, None] / nd
        hit.flags.writeable = False
    return hit


def _checker(grid: FreeBits | ColumnGrid, low: tuple[float, float, float], segment: float) -> Any:
    """``check(x0, y0, z0, x1, y1, z1) -> bool``: whether the motion's states all have a free nearest node."""
    if isinstance(grid, ColumnGrid):
        return _column_checker(grid, low, segment)
    free = grid.bits
    packed = np.frombuffer(free, dtype=np.uint8)
    lx, ly, lz = low
    low3 = np.array(low)
    inv = 1.0 / grid.h
    _, ny, nz = grid.shape
    mult = np.array([ny * nz, nz, 1], dtype=np.intp)

    def check(x0: float, y0: float, z0: float, x1: float, y1: float, z1: float) -> bool:
        n = (int((x1 - lx) * inv + 0.5) * ny + int((y1 - ly) * inv + 0.5)) * nz + int((z1 - lz) * inv + 0.5)
        if not free[n >> 3] >> (~n & 7) & 1:
            return False
        ex, ey, ez = x0 - x1, y0 - y1, z0 - z1  # OMPL's distance: s1 - s2, squares summed in order
        nd = math.ceil(math.sqrt(ex * ex + ey * ey + ez * ez) / segment)
        if nd < 2:
            return True
        dx, dy, dz = x1 - x0, y1 - y0, z1 - z0  # OMPL's interpolate: from + (to - from) * t
        for j in range(4, nd, 8):
            t = j / nd
            n = ((int((x0 + dx * t - lx) * inv + 0.5) * ny + int((y0 + dy * t - ly) * inv + 0.5)) * nz
                 + int((z0 + dz * t - lz) * inv + 0.5))
            if not free[n >> 3] >> (~n & 7) & 1:
                return False
        if nd >= _VECTOR:  # the rest at once: the same products, sums and truncations, elementwise
            p = _rest(nd) * (dx, dy, dz)  # (M, 3)
            p += (x0, y0, z0)
            p -= low3
            p *= inv
            p += 0.5
            n = p.astype(np.intp) @ mult
            return bool((packed[n >> 3] & _MASK[n & 7]).all())
        for j in range(1, nd):
            if j & 7 == 4:
                continue
            t = j / nd
            n = ((int((x0 + dx * t - lx) * inv + 0.5) * ny + int((y0 + dy * t - ly) * inv + 0.5)) * nz
                 + int((z0 + dz * t - lz) * inv + 0.5))
            if not free[n >> 3] >> (~n & 7) & 1:
                return False
        return True

    return check


def _column_checker(grid: ColumnGrid, low: tuple[float, float, float], segment: float) -> Any:
    """:func:`_checker` on a :class:`ColumnGrid`: the same states and nodes, node ``(i, j, k)`` looked up as
    ``profiles[codes[i * ny + j] * nz + k]``."""
    codes, prof = grid.codes, grid.profiles
    code_a = np.frombuffer(codes, dtype=np.uint8)
    prof_a = np.frombuffer(prof, dtype=np.uint8).reshape(-1, grid.shape[2])
    lx, ly, lz = low
    low3 = np.array(low)
    inv = 1.0 / grid.h
    _, ny, nz = grid.shape
    col = np.array([ny, 1, 0], dtype=np.intp)

    def check(x0: float, y0: float, z0: float, x1: float, y1: float, z1: float) -> bool:
        if not prof[codes[int((x1 - lx) * inv + 0.5) * ny + int((y1 - ly) * inv + 0.5)] * nz
                    + int((z1 - lz) * inv + 0.5)]:
            return False
        ex, ey, ez = x0 - x1, y0 - y1, z0 - z1  # OMPL's distance: s1 - s2, squares summed in order
        nd = math.ceil(math.sqrt(ex * ex + ey * ey + ez * ez) / segment)
        if nd < 2:
            return True
        dx, dy, dz = x1 - x0, y1 - y0, z1 - z0  # OMPL's interpolate: from + (to - from) * t
        for j in range(4, nd, 8):
            t = j / nd
            if not prof[codes[int((x0 + dx * t - lx) * inv + 0.5) * ny + int((y0 + dy * t - ly) * inv + 0.5)] * nz
                        + int((z0 + dz * t - lz) * inv + 0.5)]:
                return False
        if nd >= _VECTOR:  # the rest at once: the same products, sums and truncations, elementwise
            p = _rest(nd) * (dx, dy, dz)  # (M, 3)
            p += (x0, y0, z0)
            p -= low3
            p *= inv
            p += 0.5
            ijk = p.astype(np.intp)
            return bool(prof_a[code_a[ijk @ col], ijk[:, 2]].all())
        for j in range(1, nd):
            if j & 7 == 4:
                continue
            t = j / nd
            if not prof[codes[int((x0 + dx * t - lx) * inv + 0.5) * ny + int((y0 + dy * t - ly) * inv + 0.5)] * nz
                        + int((z0 + dz * t - lz) * inv + 0.5)]:
                return False
        return True

    return check


def state_validity(grid: FreeBits | ColumnGrid, low: Any) -> Any:
    """OMPL's 3-D state validity callback on ``grid`` (first node ``low``): ``valid(state) -> bool``, whether the
    state's nearest node (``(x - low) * (1 / h) + 0.5``, truncated) is free."""
    x0, y0, z0 = (float(v) for v in low)
    inv = 1.0 / grid.h
    _, ny, nz = grid.shape
    if isinstance(grid, ColumnGrid):
        codes, prof = grid.codes, grid.profiles

        def valid_column(state: Any) -> bool:
            c = codes[int((state[0] - x0) * inv + 0.5) * ny + int((state[1] - y0) * inv + 0.5)]
            return prof[c * nz + int((state[2] - z0) * inv + 0.5)] == 1

        return valid_column
    free = grid.bits

    def valid(state: Any) -> bool:
        n = ((int((state[0] - x0) * inv + 0.5) * ny + int((state[1] - y0) * inv + 0.5)) * nz
             + int((state[2] - z0) * inv + 0.5))
        return free[n >> 3] >> (~n & 7) & 1 == 1  # node n: bit 7 - n % 8 of byte n >> 3 (FreeBits)

    return valid


def quad_motion_validator(grid: FreeBits | ColumnGrid, low: Any, segment: float) -> Any:
    """An ``ompl.base.MotionValidator`` checking 3-D motions on ``grid`` (see the module docstring).

    Parameters
    ----------
    grid : FreeBits or ColumnGrid
        The inflated free grid (3-D) whose first node is ``low``.
    low : array_like, shape (3,)
        The world's lower corner (m).
    segment : float
        The state space's longest valid segment (m): ``getMaximumExtent() * fraction`` as OMPL's ``setup``
        computes it from the validity-checking resolution ``fraction``.

    Made over a space information of its own, not the route's (the validator keeps the one it is made with
    alive and the route's keeps the validator: made over the route's, neither would ever be freed).
    """
    if not _CLASS:
        from ompl import base as ob

        from aeroprim.planning._motion import own_space_information

        owner, space = own_space_information(3)

        class _QuadMotionValidator(ob.MotionValidator):
            def __init__(self, check: Any) -> None:
                super().__init__(owner)
                self._check = check

            def checkMotion(self, s1: Any, s2: Any, *rest: Any) -> bool:  # OMPL names it
                if rest:  # the variant reporting the last valid state: not used by RRT-Connect or the simplifier
                    raise NotImplementedError("checkMotion with lastValid")
                return bool(self._check(s1[0], s1[1], s1[2], s2[0], s2[1], s2[2]))

        _CLASS.append((_QuadMotionValidator, owner, space))
    lo = (float(low[0]), float(low[1]), float(low[2]))
    return _CLASS[0][0](_checker(grid, lo, float(segment)))


def shortcut_3d(points: Any, grid: FreeBits | ColumnGrid, low: Any, h: float, resolution: float) -> Any:
    """:func:`aeroprim.planning._route.shortcut` with every pair of vertices checked in one pass: the same vertices.

    The vectorized shortcut checks, from each kept vertex, all later ones (a few numpy calls per kept vertex);
    here the segments between every pair ``i < j - 1`` of the polyline's vertices are sampled at once (the
    same points ``p_i + d s / m``, ``d = p_j - p_i``, ``m = max(1, ceil(|d| / resolution))``, ``s = 1 .. m``, and
    the same nearest nodes, ``floor((p - low) / h + 0.5)`` clipped to the grid), and the greedy walk (from each
    kept vertex to the farthest later one whose segment is free, else the next) reads the table. OMPL's
    polylines in a RotorPy forest have about 8 vertices (28 pairs).

    Parameters
    ----------
    points : ndarray, shape (K, dims)
    grid : FreeBits or ColumnGrid
    low : ndarray, shape (dims,)
    h, resolution : float

    Returns
    -------
    ndarray, shape (K', dims)
    """
    pts = np.asarray(points, dtype=np.float64)
    k = pts.shape[0]
    pairs = _PAIRS.get(k)
    if pairs is None:
        pairs = _PAIRS[k] = np.triu_indices(k, 2)  # pairs i < j - 1 (the polyline's own edges are kept)
    a, b = pairs
    ok = np.zeros((k, k), dtype=bool)
    if a.size:
        d = pts[b] - pts[a]
        m = np.maximum(1, np.ceil(np.linalg.norm(d, axis=1) / resolution).astype(np.intp))
        first = np.zeros(a.size, dtype=np.intp)
        np.cumsum(m[:-1], out=first[1:])
        frac = (np.arange(int(first[-1] + m[-1])) - np.repeat(first - 1, m)) / np.repeat(m, m)  # s / m
        nodes = []
        for axis, size in enumerate(grid.shape):  # axis by axis: the same products and sums, 1-D arrays
            x = np.repeat(pts[a, axis], m) + np.repeat(d[:, axis], m) * frac
            node = np.floor((x - low[axis]) / h + 0.5).astype(np.intp)
            np.clip(node, 0, size - 1, out=node)
            nodes.append(node)
        col = nodes[0] * grid.shape[1] + nodes[1]
        if isinstance(grid, ColumnGrid):  # node (i, j, k): column i ny + j's profile at k
            codes = np.frombuffer(grid.codes, dtype=np.uint8)
            prof = np.frombuffer(grid.profiles, dtype=np.uint8).reshape(-1, grid.shape[2])
            free = prof[codes[col], nodes[2]] != 0
        else:
            free = grid.free_at(col * grid.shape[2] + nodes[2])
        ok[a, b] = np.logical_and.reduceat(free, first)
    keep = [0]
    i = 0
    rows = ok.tolist()
    while i < k - 1:  # to the farthest later vertex whose segment is free, else the next
        row = rows[i]
        j = k - 1
        while j > i + 1 and not row[j]:
            j -= 1
        i = j
        keep.append(i)
    return pts[keep]
