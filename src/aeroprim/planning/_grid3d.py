"""The 3-D free grid's boxes marked column by column, all boxes at once: the same nodes as one box at a time.

:func:`aeroprim.planning._route.free_bits` marks each obstacle's window (its bounding box widened by the
inflation ``r``) with the exact test of :func:`aeroprim.planning._route._clear`: a node is clear of a box when
``(sq_x + sq_y) + sq_z >= r2``, each ``sq`` the square of the node's distance outside the box along one axis.
In a 10 x 10 x 4 m RotorPy forest that is 40 windows of about 22 x 22 x 55 nodes, and the per-box Python and
numpy call overhead made a new world's grid take 2.3 ms.

Boxes with the same ``z`` window and the same ``z`` extent (a forest's trees: one group) have the same ``sq_z``
on every slab. Rounded addition is monotone, so a node of column ``(i, j)`` at slab ``k`` is blocked by some box
of the group (``~(xy_b + sq_z[k] >= r2)`` for a box ``b`` whose ``x``-``y`` window holds the column) exactly when
it is blocked for ``m``, the least ``xy_b`` over those boxes; and for one ``m`` the blocked slabs are those whose
``sq_z`` is among the first ``c`` of the group's distinct ``sq_z`` values (ascending), ``c`` the number of values
``v`` with ``~(m + v >= r2)``, found by one search among each level's least ``m`` that is not blocked
(:func:`_thresholds`; a group's thresholds and profiles depend on its z extent, the z axis and ``r`` only, and are
kept: :func:`_group_profiles`). A column is then one of a few profiles (a forest: 9, ``c = 0`` all free), and
:func:`mark_boxes_3d` finds each column's ``c`` from the boxes' ``x``-``y`` windows (padded to one size, a
padded node never used) and writes the grid's columns from the profiles in one ``take``; further groups are
and-ed into the columns they hold. The same floating-point operations on the same nodes as the box-by-box loop,
so the same grid (tested node for node).

With one group and nothing left to the loop (a RotorPy forest), every column is one of the group's profiles, so
the grid is kept as that: a :class:`ColumnGrid`, a code per column and the profiles (:func:`free_cells_3d`, what
OMPL's 3-D route looks up, :func:`aeroprim.planning._route.global_route`). A new forest then costs the codes
(0.9 ms CPU on the 2-core machine), not also the 1.7 MB grid's fill, profile copy and packing (1.5-1.7 ms in all).
"""

from __future__ import annotations

import math
import struct
import weakref
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from aeroprim.planning._world import Box, Cylinder, World

if TYPE_CHECKING:
    from aeroprim.planning._route import FreeBits

__all__ = ["ColumnGrid", "free_cells_3d", "mark_boxes_3d"]

FloatArray = NDArray[np.float64]
#: Largest ``x`` or ``y`` window (nodes) of a box marked here; larger ones are left to the loop.
_SMALL = 48
#: Most groups of boxes (one z window and one ``sq_z`` each) marked here; beyond, every box is left to the loop.
_MAX_GROUPS = 64
#: Groups' profiles kept (:func:`_group_profiles`), by z window, extent, z axis and ``r2``; cleared when full.
_PROFILES: dict[tuple[object, ...], tuple[FloatArray, NDArray[np.bool_]]] = {}
_MAX_PROFILES = 256
#: :func:`aeroprim.planning._route._at_least` of each inflation seen (:func:`free_cells_3d`).
_R2: dict[float, float] = {}


def _windows(lo: FloatArray, hi: FloatArray, axes: list[FloatArray], r: float,
             h: float) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """First and one-past-last node (K, 3) of each box's window (corners ``lo``, ``hi`` (K, 3)) along each
    axis, as free_bits computes them (the same operations, all axes at once)."""
    first = np.array([ax[0] for ax in axes])
    size = np.array([ax.size for ax in axes])
    a = np.maximum(np.floor((lo - r - first) / h).astype(np.intp), 0)
    b = np.minimum(np.ceil((hi + r - first) / h).astype(np.intp) + 1, size)
    return a, b


def _thresholds(levels: FloatArray, r2: float) -> FloatArray:
    """``t`` (L,), ascending: for each level ``v`` (``levels`` ascending, non-negative, (L,)), the least
    non-negative double with ``t_v + v >= r2`` in rounded addition. Rounded addition is monotone, so for ``m >= 0``
    ``~(m + v >= r2)`` exactly when ``m < t_v``, and the number of such levels is ``L - searchsorted(t, m,
    "right")``."""
    out = [_least_addend(v, r2) for v in levels.tolist()]
    return np.array(out[::-1])


def _least_addend(v: float, r2: float) -> float:
    """The least double ``t >= 0`` with ``t + v >= r2`` (``v >= 0``): near ``r2 - v`` by a few steps, else by
    bisection over the doubles' bit patterns (ordered as the values, for non-negative doubles)."""
    if 0.0 + v >= r2:
        return 0.0
    t = r2 - v  # > 0
    for _ in range(4):  # usually within a step or two
        below = math.nextafter(t, -math.inf)
        if t + v >= r2 and not (below >= 0.0 and below + v >= r2):
            return t
        t = below if t + v >= r2 else math.nextafter(t, math.inf)
    lo, hi = 0, struct.unpack("<q", struct.pack("<d", r2))[0]  # t = 0 fails, t = r2 holds (v >= 0)
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if struct.unpack("<d", struct.pack("<q", mid))[0] + v >= r2:
            hi = mid
        else:
            lo = mid
    return float(struct.unpack("<d", struct.pack("<q", hi))[0])


def _group_profiles(z: FloatArray, za: int, zb: int, cz: float, hz: float,
                    r2: float) -> tuple[FloatArray, NDArray[np.bool_]]:
    """``(thresholds, profile)`` of a group of boxes (z window ``za:zb`` of the axis ``z``, centre ``cz`` and
    half-height ``hz`` along it): the levels' :func:`_thresholds` (L,) and, by blocked-level count ``c``, the free
    slabs of a column (L + 1, nz). They depend on the group's z extent, the z axis and ``r2`` only (every RotorPy
    forest has the same: its trees share one height), so they are kept (:data:`_PROFILES`, read only)."""
    key = (za, zb, cz, hz, r2, z.size, z[za:zb].tobytes())
    hit = _PROFILES.get(key)
    if hit is None:
        sqz = np.square(np.maximum(np.abs(z[za:zb] - cz) - hz, 0.0))  # (Z,): each box's own sq_z
        levels = np.unique(sqz)  # ascending
        profile = np.ones((levels.size + 1, z.size), dtype=bool)  # by count: the column's free slabs
        profile[1:, za:zb] = ~(sqz[None, :] <= levels[:, None])
        thresholds = _thresholds(levels, r2)
        thresholds.flags.writeable = profile.flags.writeable = False
        if len(_PROFILES) >= _MAX_PROFILES:
            _PROFILES.clear()
        hit = _PROFILES[key] = (thresholds, profile)
    return hit


def _group_counts(world: World, axes: list[FloatArray], r: float, r2: float, h: float,
                  ) -> tuple[list[tuple[NDArray[np.integer], NDArray[np.bool_]]] | None,
                             tuple[Box | Cylinder, ...]]:
    """``(groups, rest)``: per group of the world's small boxes (the largest first), each column's (flat
    ``i * ny + j``) blocked-level count (0 outside the group's windows) and the group's profiles (by count, the
    column's free slabs); ``rest`` the obstacles left to the box-by-box loop. ``groups`` is None when every
    obstacle is left to it (see :func:`mark_boxes_3d`)."""
    rest: list[Box | Cylinder] = list(world.cylinders)
    if world.dims != 3 or r <= 0.0 or not world.boxes:
        return None, (*world.boxes, *world.cylinders)
    low = np.array([b.low for b in world.boxes], dtype=np.float64)  # (K, 3)
    high = np.array([b.high for b in world.boxes], dtype=np.float64)
    c, hw = world._box_c, world._box_h  # 0.5 (low + high), 0.5 (high - low): as _clear computes them
    wa, wb = _windows(low, high, axes, r, h)
    win = [(wa[:, i], wb[:, i]) for i in range(3)]
    span = [b - a for a, b in win]
    small = (span[0] <= _SMALL) & (span[1] <= _SMALL) & (span[0] > 0) & (span[1] > 0) & (span[2] > 0)
    empty = (span[0] <= 0) | (span[1] <= 0) | (span[2] <= 0)  # the loop skips these too
    big = ~small & ~empty
    keep = np.flatnonzero(small)
    left = (*(world.boxes[k] for k in np.flatnonzero(big)), *rest)
    if keep.size == 0:
        return [], left
    (a0, _), (a1, _), (a2, b2) = ((a[keep], b[keep]) for a, b in win)
    ck, hk = c[keep], hw[keep]
    groups: dict[tuple[int, int, float, float], list[int]] = {}  # boxes of one z window and one sq_z there
    for n, key in enumerate(zip(a2.tolist(), b2.tolist(), ck[:, 2].tolist(), hk[:, 2].tolist(), strict=True)):
        groups.setdefault(key, []).append(n)
    if len(groups) > _MAX_GROUPS:
        return None, (*world.boxes, *world.cylinders)
    n0, n1 = span[0][keep], span[1][keep]
    w0, w1 = int(n0.max()), int(n1.max())
    i0 = np.minimum(a0[:, None] + np.arange(w0), axes[0].size - 1)  # (K, W0), padded past each box's window
    i1 = np.minimum(a1[:, None] + np.arange(w1), axes[1].size - 1)
    sq0 = np.square(np.maximum(np.abs(axes[0][i0] - ck[:, 0:1]) - hk[:, 0:1], 0.0))  # (K, W0)
    sq1 = np.square(np.maximum(np.abs(axes[1][i1] - ck[:, 1:2]) - hk[:, 1:2], 0.0))
    xy = sq0[:, :, None] + sq1[:, None, :]  # (K, W0, W1): the first two axes summed, as _clear sums them
    inside = (np.arange(w0) < n0[:, None])[:, :, None] & (np.arange(w1) < n1[:, None])[:, None, :]
    nodes = i0[:, :, None] * axes[1].size + i1[:, None, :]
    least = np.empty(axes[0].size * axes[1].size, dtype=np.float64)
    out = []
    for (za, zb, cz, hz), members in sorted(groups.items(), key=lambda g: -len(g[1])):  # the largest first
        if len(members) == keep.size:  # a forest's trees: one group, no copies
            at, val = nodes[inside], xy[inside]
        else:
            sel = np.array(members)
            ins = inside[sel]
            at, val = nodes[sel][ins], xy[sel][ins]
        least.fill(np.inf)
        np.minimum.at(least, at, val)  # per column, the least xy of the group's boxes whose window holds it (inf: none)
        thresholds, profile = _group_profiles(axes[2], za, zb, cz, hz, r2)
        # ~(m + v >= r2) holds for a prefix of the levels, for the levels v whose threshold exceeds m: counted by
        # comparisons (a search over a few thresholds mispredicts its branches: 2-3 times as long)
        count: NDArray[np.integer] = np.zeros(least.size, dtype=np.uint8 if thresholds.size < 255 else np.intp)
        for t in thresholds.tolist():
            np.add(count, least < t, out=count)
        out.append((count, profile))
    return out, left


def mark_boxes_3d(free: NDArray[np.bool_], axes: list[FloatArray], world: World, r: float, r2: float,
                  h: float) -> tuple[Box | Cylinder, ...]:
    """Clear in the 3-D grid ``free`` (nx, ny, nz) the nodes closer than ``r`` to the world's small boxes;
    returns the obstacles left to the box-by-box loop (the cylinders, the boxes whose ``x`` or ``y`` window is
    longer than :data:`_SMALL` nodes, and every box for ``r <= 0`` or more than :data:`_MAX_GROUPS` groups).

    Parameters
    ----------
    free : ndarray of bool, shape (nx, ny, nz)
        The grid over ``axes``, C-contiguous and all True on entry (``free_bits``' filled buffer: the largest
        group writes every column), marked in place (``False``: blocked).
    axes : list of 3 ndarray
        The nodes' coordinates along each axis (:func:`aeroprim.planning._route.grid_axes`).
    world : World
        3-D.
    r, r2 : float
        The inflation and the least double whose square root is at least ``r``.
    h : float
        Grid spacing.

    Returns
    -------
    tuple of Box or Cylinder
    """
    groups, rest = _group_counts(world, axes, r, r2, h)
    if not groups:
        return rest
    if not free.flags.c_contiguous:
        raise ValueError("free: expected a C-contiguous grid (it is marked through a reshaped view)")
    columns = free.reshape(-1, axes[2].size)  # a view: node (i, j, k) is columns[i * ny + j, k]
    for g, (count, profile) in enumerate(groups):
        if g == 0:  # the grid is all True: each column written whole, from its profile (count 0: all True)
            np.take(profile, count, axis=0, out=columns, mode="clip")
        else:
            hit = np.flatnonzero(count)
            columns[hit] &= profile[count[hit]]
    return rest


@dataclass(frozen=True, eq=False)
class ColumnGrid:
    """The inflated free grid of a world whose obstacles are small boxes of one height (a RotorPy forest), by
    column: node ``(i, j, k)`` is free when ``profiles[codes[i * ny + j] * nz + k]`` is 1.

    The same nodes as :func:`aeroprim.planning._route.free_bits` (every column of such a grid is one of its
    group's profiles, :func:`mark_boxes_3d`), without writing, packing and keeping the whole grid (a RotorPy
    forest: 161 x 161 x 65 nodes, 1.7 MB as bools) for each new world: 26,000 codes and a few profiles.

    Attributes
    ----------
    h : float
        Spacing (m).
    shape : tuple of int
        ``(nx, ny, nz)``.
    codes : bytes
        ``nx * ny``: each column's profile.
    profiles : bytes
        ``n_profiles * nz``: 1 free, 0 blocked.
    """

    h: float
    shape: tuple[int, int, int]
    codes: bytes
    profiles: bytes

    def free_at(self, flat: NDArray[np.intp]) -> NDArray[np.bool_]:
        """Whether the nodes of flat (C-order) indices ``flat`` are free, vectorized."""
        nz = self.shape[2]
        codes = np.frombuffer(self.codes, dtype=np.uint8)
        prof = np.frombuffer(self.profiles, dtype=np.uint8)
        return np.asarray(prof[codes[flat // nz].astype(np.intp) * nz + flat % nz] == 1)

    def unpack(self) -> NDArray[np.bool_]:
        """The grid as booleans, shape :attr:`shape`."""
        prof = np.frombuffer(self.profiles, dtype=np.uint8).reshape(-1, self.shape[2]).astype(bool)
        return np.asarray(prof[np.frombuffer(self.codes, dtype=np.uint8)].reshape(self.shape))


_CELLS: weakref.WeakKeyDictionary[World, dict[float, FreeBits | ColumnGrid]] = weakref.WeakKeyDictionary()


def free_cells_3d(world: World, inflate: float) -> FreeBits | ColumnGrid:
    """The 3-D world's free grid inflated by ``inflate`` (the nodes of
    :func:`aeroprim.planning._route.free_bits`): a :class:`ColumnGrid` when the world's obstacles are small boxes
    of one z extent (:func:`mark_boxes_3d`'s one group, nothing left to the loop), else ``free_bits``'
    :class:`~aeroprim.planning._route.FreeBits`; cached per world and inflation."""
    from aeroprim.planning._route import _at_least, free_bits, grid_axes

    per_world = _CELLS.setdefault(world, {})
    key = round(float(inflate), 9)
    hit = per_world.get(key)
    if hit is None:
        r = float(inflate)
        h, axes = grid_axes(world)
        if r > 0.0 and r not in _R2:
            if len(_R2) >= _MAX_PROFILES:
                _R2.clear()
            _R2[r] = _at_least(r)  # (0.1 ms of NumPy scalar steps: kept, a planner routes at one or two r)
        groups, rest = (None, ()) if r <= 0.0 else _group_counts(world, axes, r, _R2[r], h)
        if groups is not None and len(groups) == 1 and not rest and groups[0][0].dtype == np.uint8:
            count, profile = groups[0]
            hit = ColumnGrid(h=h, shape=(axes[0].size, axes[1].size, axes[2].size), codes=count.tobytes(),
                             profiles=profile.astype(np.uint8).tobytes())
        else:
            hit = free_bits(world, r)
        per_world[key] = hit
    return hit
