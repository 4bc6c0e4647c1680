"""An index over the goals of a library, for synthesis in dense libraries (10^4 - 10^5 primitives).

Synthesis needs, for a requested goal, the groups of combinable primitives (equal DMP parameters) nearest first,
whether the goal lies in a group's convex hull, and the ``k`` nearest goals of a group. A scan answers each in
O(n); :class:`GoalIndex` answers them with one k-d tree per group (``scipy.spatial.cKDTree``, in the metric of
the synthesis ``scale``) and the group's hull facets (``scipy.spatial.ConvexHull`` in the group's affine span),
built once per state of the library: the index is cached with the library's :class:`GoalTable`, which is itself
rebuilt only when the database changes.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from aeroprim._barycentric import Barycentric, clamped
from aeroprim.library._queries import GoalTable

__all__ = ["GoalGroup", "GoalIndex", "goal_index", "table_bounds"]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]


@dataclass(eq=False)
class GoalGroup:
    """The primitives of one DMP signature.

    Attributes
    ----------
    signature : str
    rows : ndarray of int, shape (m,)
        Their rows in the :class:`GoalTable`, in table order.
    goals : ndarray, shape (m, n_dims)
    scale : ndarray, shape (n_dims,)
    low, high : ndarray, shape (n_dims,)
        Bounds of the goals.
    max_abs : float
        ``max |goals|`` (the scale of the rounding tolerance).
    """

    signature: str
    rows: IntArray
    goals: FloatArray
    scale: FloatArray
    _tree: object = field(default=None, repr=False)
    _facets: tuple[FloatArray, FloatArray, FloatArray, FloatArray] | None = field(default=None, repr=False)
    _delaunay: object = field(default=None, repr=False)

    unit: bool = field(init=False, repr=False)
    low: FloatArray = field(init=False, repr=False)
    high: FloatArray = field(init=False, repr=False)
    max_abs: float = field(init=False, repr=False)

    def __post_init__(self) -> None:
        self.unit = bool(np.all(self.scale == 1.0))  # the metric is the goals' own
        self.low, self.high = self.goals.min(axis=0), self.goals.max(axis=0)
        self.max_abs = float(max(np.max(np.abs(self.low)), np.max(np.abs(self.high))))

    @property
    def tree(self) -> object:
        """The k-d tree over ``goals / scale`` (built on first use)."""
        if self._tree is None:
            from scipy.spatial import cKDTree

            self._tree = cKDTree(self.goals / self.scale)
        return self._tree

    def nearest(self, goal: FloatArray, k: int) -> tuple[IntArray, FloatArray]:
        """The ``k`` nearest members (positions in the group, nearest first; ties in table order) and distances."""
        k = min(k, self.rows.size)
        dist, pos = self.tree.query(goal / self.scale, k=k)  # type: ignore[attr-defined]
        pos, dist = np.atleast_1d(pos).astype(np.intp), np.atleast_1d(dist)
        order = np.lexsort((pos, np.round(dist, 12)))
        return pos[order], dist[order]

    def _hull(self) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """``(centre, basis, normals, offsets)`` of the hull in the affine span of the goals."""
        if self._facets is None:
            p = self.goals
            centre = p.mean(axis=0)
            _, s, vt = np.linalg.svd(p - centre, full_matrices=False)
            rank = int(np.sum(s > 1e-10 * max(float(s[0]) if s.size else 0.0, 1e-300)))
            basis = vt[:rank]
            coords = (p - centre) @ basis.T
            if rank == 0:
                normals, offsets = np.zeros((0, 0)), np.zeros(0)
            elif rank == 1:
                normals = np.array([[1.0], [-1.0]])
                offsets = np.array([-coords[:, 0].max(), coords[:, 0].min()])
            else:
                from scipy.spatial import ConvexHull

                eq = ConvexHull(coords).equations
                normals, offsets = eq[:, :-1], eq[:, -1]
            self._facets = (centre, basis, normals, offsets)
        return self._facets

    def triangulation(self) -> Barycentric | None:
        """The goals' Delaunay triangulation over ``goals / scale`` (:class:`Barycentric`), or None.

        None when the goals do not span their ``d >= 2`` dimensions (a flat group) or are too few.
        """
        if self._delaunay is None:
            self._delaunay = Barycentric.build(self.goals / self.scale) or False
        return self._delaunay or None  # type: ignore[return-value]

    def simplex(self, goal: FloatArray, tol: float = 1e-9) -> tuple[IntArray, FloatArray] | None:
        """The Delaunay simplex of the goals holding ``goal``, and its barycentric coordinates.

        Parameters
        ----------
        goal : ndarray, shape (d,)
        tol : float
            How far below 0 a coordinate may be (rounding on a face); it is then set to 0.

        Returns
        -------
        (positions (d+1,), weights (d+1,)) or None
            Positions in the group; weights >= 0 summing to 1. None outside the triangulation (the hull) or
            when the group has none (:meth:`triangulation`).
        """
        found = self.triangulation()
        if found is None:
            return None
        s, row, low = found.find((goal if self.unit else goal / self.scale).tolist())
        if not low >= -tol:
            return None
        return found.simplices[s], np.array(clamped(row, low))

    def contains(self, goal: FloatArray, tol: float) -> bool:
        """Whether ``goal`` lies in the convex hull of the group's goals (to ``tol``)."""
        if np.any(goal < self.low - tol) or np.any(goal > self.high + tol):
            return False
        centre, basis, normals, offsets = self._hull()
        c = (goal - centre) @ basis.T
        if np.linalg.norm((goal - centre) - c @ basis) > tol:
            return False  # off the affine span of a flat group
        return bool(np.all(normals @ c + offsets <= tol)) if normals.size else True


class GoalIndex:
    """Groups of combinable primitives of a :class:`GoalTable` with their k-d trees and hulls.

    Parameters
    ----------
    table : GoalTable
    dims : tuple of int
        The goal dimensions indexed (synthesis' hull dimensions).
    scale : ndarray, shape (len(dims),)
        Length scales of the nearness metric.
    """

    def __init__(self, table: GoalTable, dims: tuple[int, ...], scale: FloatArray) -> None:
        self.table = table
        self.dims = dims
        self.scale = np.asarray(scale, dtype=np.float64)
        members: dict[str, list[int]] = {}
        for i, sig in enumerate(table.signatures):
            members.setdefault(sig, []).append(i)
        sel = np.asarray(dims, dtype=np.intp)
        self.groups = []
        for sig, rows in members.items():
            r = np.asarray(rows, dtype=np.intp)
            self.groups.append(GoalGroup(sig, r, table.goals[np.ix_(r, sel)], self.scale))

    def by_distance(self, goal: FloatArray) -> list[GoalGroup]:
        """The groups, the one with the goal nearest to ``goal`` first (ties: the earlier table row)."""
        if len(self.groups) == 1:
            return list(self.groups)
        keyed = []
        for grp in self.groups:
            pos, dist = grp.nearest(goal, 1)
            keyed.append((float(np.round(dist[0], 12)), int(grp.rows[pos[0]]), grp))
        keyed.sort(key=lambda t: (t[0], t[1]))
        return [t[2] for t in keyed]


_BOUNDS: weakref.WeakKeyDictionary[GoalTable, tuple[FloatArray, FloatArray]] = weakref.WeakKeyDictionary()


def table_bounds(table: GoalTable) -> tuple[FloatArray, FloatArray]:
    """``(low, high)`` of every goal of ``table`` per dimension (cached for as long as the table lives)."""
    hit = _BOUNDS.get(table)
    if hit is None:
        hit = _BOUNDS[table] = (table.goals.min(axis=0), table.goals.max(axis=0))
    return hit


_Key = tuple[tuple[int, ...], tuple[float, ...]]
_CACHE: weakref.WeakKeyDictionary[GoalTable, dict[_Key, GoalIndex]] = weakref.WeakKeyDictionary()


def goal_index(table: GoalTable, dims: tuple[int, ...], scale: FloatArray) -> GoalIndex:
    """The index of ``table`` over ``dims`` in the metric of ``scale`` (cached for as long as the table lives).

    Parameters
    ----------
    table : GoalTable
    dims : tuple of int
    scale : ndarray, shape (len(dims),)

    Returns
    -------
    GoalIndex
    """
    per_table = _CACHE.setdefault(table, {})
    key = (tuple(dims), tuple(np.asarray(scale, dtype=np.float64).tolist()))
    index = per_table.get(key)
    if index is None:
        index = per_table[key] = GoalIndex(table, key[0], np.asarray(scale, dtype=np.float64))
    return index
