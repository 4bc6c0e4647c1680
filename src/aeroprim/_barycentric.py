"""Barycentric weights of a point in the Delaunay triangulation of a set of points (goals), one implementation.

Synthesis by simplex (:func:`aeroprim.library.synthesize` with ``method="simplex"``) and the planner's pieces
(``aeroprim.planning``) both weight library primitives by the barycentric coordinates of the target in the
Delaunay simplex of the goals that holds it: the weights are unique, sum to 1 and change continuously with the
target. :class:`Barycentric` triangulates once and keeps, for every simplex, the affine map from a point to its
coordinates, so that locating a point among a few hundred simplices is one small product (Qhull's walk beyond
:data:`DIRECT_LIMIT` simplices). Outside the hull, :meth:`Barycentric.weights` gives those of the nearest point
of the hull (on a facet, an edge or a vertex). It sits with the package-wide helpers (the bottom layer) so that
``aeroprim.sim``'s :class:`~aeroprim.sim.QuadrotorSynthesizer` weights by it too; the public name is
:class:`aeroprim.library.Barycentric`.

:meth:`Barycentric.find` locates a point given as Python floats without a numpy call (a new maneuver to a new
goal costs a few microseconds; a numpy call costs one): in 2 and 3 dimensions, up to :data:`GRID_LIMIT`
simplices, a grid over the points' bounding box lists per cell the simplices that may hold a point of the
cell (every simplex except those with a barycentric coordinate below ``-1e-7`` on the whole cell; only the
simplex when one holds the whole cell), and the point's coordinates in those are computed in scalars, the
first simplex that holds the point answering.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["Barycentric", "clamped"]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]

#: Up to this many simplices, every simplex's coordinates are computed at once (one product beats the walk).
DIRECT_LIMIT = 1024
#: Up to this many simplices (in 2 and 3 dimensions), :meth:`Barycentric.find` looks the point up in a grid.
GRID_LIMIT = 256
#: Cells per dimension of that grid, by dimension.
GRID_CELLS = {2: 32, 3: 12}
#: A simplex is left out of a cell when one of its coordinates is below this on the whole cell.
_GRID_MARGIN = 1e-7


@dataclass(frozen=True, eq=False)
class Barycentric:
    """The Delaunay triangulation of ``points`` with each simplex's affine map to barycentric coordinates.

    Build it with :meth:`build`.

    Attributes
    ----------
    points : ndarray, shape (n, d)
        d >= 2.
    simplices : ndarray of int, shape (S, d + 1)
        Rows of ``points``.
    facets : ndarray of int, shape (F, d)
        The hull's facets (rows of ``points``).
    lin : ndarray, shape (S (d + 1), d)
    off : ndarray, shape (S (d + 1),)
        ``lin @ p + off`` are the barycentric coordinates of ``p`` in every simplex, ``d + 1`` per simplex.
    """

    points: FloatArray
    simplices: IntArray
    facets: IntArray
    lin: FloatArray
    off: FloatArray
    _delaunay: object = field(repr=False)
    _k: int = field(init=False, repr=False)
    _lin3: FloatArray = field(init=False, repr=False)
    _off2: FloatArray = field(init=False, repr=False)
    _grid: _Grid | bool | None = field(default=None, init=False, repr=False)

    def __post_init__(self) -> None:
        k = int(self.points.shape[1]) + 1
        object.__setattr__(self, "_k", k)
        object.__setattr__(self, "_lin3", self.lin.reshape(-1, k, k - 1))  # (S, d + 1, d): views of lin, off
        object.__setattr__(self, "_off2", self.off.reshape(-1, k))

    @classmethod
    def build(cls, points: ArrayLike) -> Barycentric | None:
        """The triangulation of ``points`` (n, d), or None when they are too few or do not span d >= 2 dims."""
        p = np.ascontiguousarray(points, dtype=np.float64)
        if p.ndim != 2:
            return None
        n, d = p.shape
        if d < 2 or n < d + 1:
            return None
        from scipy.spatial import Delaunay, QhullError

        try:
            tri = Delaunay(p)
        except QhullError:
            return None
        if tri.simplices.shape[0] == 0:
            return None
        transform = np.asarray(tri.transform)
        inv = transform[:, :d, :]  # (S, d, d): the first d coordinates of p - r
        origin = transform[:, d, :]  # (S, d)
        lin = np.concatenate([inv, -inv.sum(axis=1, keepdims=True)], axis=1)  # (S, d + 1, d)
        last = np.zeros((lin.shape[0], d + 1))
        last[:, d] = 1.0
        off = last - np.einsum("sij,sj->si", lin, origin)
        flat = ~np.all(np.isfinite(lin), axis=(1, 2)) | ~np.all(np.isfinite(off), axis=1)
        lin[flat], off[flat] = 0.0, -1.0  # a zero-volume simplex (Qhull's triangulated output): never chosen
        return cls(points=p, simplices=np.asarray(tri.simplices, dtype=np.intp),
                   facets=np.asarray(tri.convex_hull, dtype=np.intp), lin=np.ascontiguousarray(lin.reshape(-1, d)),
                   off=off.reshape(-1), _delaunay=tri)

    @property
    def dim(self) -> int:
        """d."""
        return int(self.points.shape[1])

    def locate(self, point: FloatArray) -> tuple[int, FloatArray, float]:
        """``(simplex, coordinates (d + 1,), lowest coordinate)`` of the simplex whose lowest coordinate is largest.

        The point lies in that simplex when the lowest coordinate is >= 0 (to rounding); beyond
        :data:`DIRECT_LIMIT` simplices a point outside the hull gives ``(-1, NaN..., -inf)``.
        """
        k = self._k
        if self.simplices.shape[0] <= DIRECT_LIMIT:
            coords = self._lin3 @ point  # (S, d + 1)
            coords += self._off2
            worst = coords.min(axis=1)
            s = int(worst.argmax())
            return s, coords[s], float(worst[s])
        s = int(self._delaunay.find_simplex(point))  # type: ignore[attr-defined]
        if s < 0:
            return -1, np.full(k, np.nan), -np.inf
        row = self.lin[s * k:(s + 1) * k] @ point + self.off[s * k:(s + 1) * k]
        return s, row, float(row.min())

    def find(self, point: list[float]) -> tuple[int, list[float], float]:
        """:meth:`locate` for a point given as ``d`` Python floats, its coordinates as floats.

        ``(simplex, coordinates (d + 1 floats), lowest coordinate)``: the point lies in that simplex when the
        lowest coordinate is >= 0 (to rounding); ``(-1, [nan, ...], -inf)`` or a simplex with a negative lowest
        coordinate outside the hull. The coordinates are the simplex's affine map evaluated in scalars, so they
        are the same whichever way the simplex was found (the grid, or :meth:`locate` for a point the grid does
        not settle: outside it, or on a face to rounding).
        """
        grid = self._grid
        if grid is None:
            grid = _Grid.build(self) or False
            object.__setattr__(self, "_grid", grid)
        if grid:
            found = grid.find(point)  # type: ignore[union-attr]
            if found is not None:
                return found
        s, _, low = self.locate(np.array(point, dtype=np.float64))
        if s < 0:
            return s, [math.nan] * self._k, low
        row = _coordinates(grid.affine[s] if grid else self._affine(s), point)  # type: ignore[union-attr]
        return s, row, min(row)

    def _affine(self, s: int) -> tuple[tuple[float, ...], ...]:
        """Simplex ``s``'s affine map as ``d + 1`` rows ``(lin..., off)`` of Python floats."""
        k = self._k
        rows = np.column_stack([self.lin[s * k:(s + 1) * k], self.off[s * k:(s + 1) * k]]).tolist()
        return tuple(tuple(r) for r in rows)

    def inside(self, point: FloatArray, tol: float = 1e-9) -> tuple[IntArray, FloatArray] | None:
        """The simplex holding ``point`` (d,): ``(vertices (d + 1,), weights (d + 1,))``, or None outside.

        A coordinate down to ``-tol`` (rounding on a face) is set to 0 and the weights renormalised; the weights
        are >= 0 and sum to 1.
        """
        s, row, low = self.locate(point)
        if not low >= -tol:
            return None
        if low < 0.0:
            row = np.maximum(row, 0.0)
            row /= row.sum()
        return self.simplices[s], row

    def weights(self, point: ArrayLike, tol: float = 1e-12) -> tuple[IntArray, FloatArray, bool]:
        """``(vertices, weights, outside)``: the simplex's coordinates, or outside the hull its nearest point's.

        Parameters
        ----------
        point : array_like, shape (d,)
        tol : float
            How far below 0 a coordinate may be and the point still count as inside (coordinates kept as they are).

        Returns
        -------
        vertices : ndarray of int, shape (m,)
            Rows of ``points`` (``d + 1`` inside; a facet's ``d`` outside).
        weights : ndarray, shape (m,)
            Sum to 1; ``weights @ points[vertices]`` is ``point`` inside, its nearest hull point outside (some
            weights then 0).
        outside : bool
        """
        p = np.asarray(point, dtype=np.float64)
        s, row, low = self.locate(p)
        if low >= -tol:
            return self.simplices[s], row, False
        if self.dim == 2:  # the hull's edges, all at once
            a0, a1 = self.points[self.facets[:, 0]], self.points[self.facets[:, 1]]
            d = a1 - a0
            t = np.clip(np.sum((p - a0) * d, axis=1) / np.sum(d * d, axis=1), 0.0, 1.0)
            e = int(np.argmin(np.sum((a0 + t[:, None] * d - p) ** 2, axis=1)))
            return self.facets[e], np.array([1.0 - float(t[e]), float(t[e])]), True
        best: tuple[float, IntArray, FloatArray] | None = None
        for facet in self.facets:
            w = _nearest_on_simplex(self.points[facet], p)
            dist = float(np.sum((w @ self.points[facet] - p) ** 2))
            if best is None or dist < best[0]:
                best = (dist, facet, w)
        assert best is not None
        return best[1], best[2], True


def _nearest_on_simplex(v: FloatArray, p: FloatArray) -> FloatArray:
    """Barycentric weights (k,) of the point of the simplex with vertices ``v`` (k, d) nearest to ``p`` (d,)."""
    k = v.shape[0]
    if k == 1:
        return np.ones(1)
    e = (v[1:] - v[0]).T  # (d, k - 1)
    c, *_ = np.linalg.lstsq(e, p - v[0], rcond=None)
    w = np.concatenate([[1.0 - c.sum()], c])
    if np.all(w >= 0.0):
        return w
    best: tuple[float, FloatArray] | None = None
    for drop in np.flatnonzero(w < 0.0).tolist():  # the nearest point lies on a face without a negative vertex
        keep = [i for i in range(k) if i != drop]
        sub = _nearest_on_simplex(v[keep], p)
        dist = float(np.sum((sub @ v[keep] - p) ** 2))
        if best is None or dist < best[0]:
            full = np.zeros(k)
            full[keep] = sub
            best = (dist, full)
    assert best is not None
    return best[1]


def clamped(row: list[float], low: float) -> list[float]:
    """Coordinates ``row`` of a point on a face to rounding (lowest ``low < 0``) set to 0 there and renormalised.

    Parameters
    ----------
    row : list of float, length d + 1
        Barycentric coordinates (:meth:`Barycentric.find`).
    low : float
        ``min(row)``.

    Returns
    -------
    list of float
        ``row`` itself when ``low >= 0``; else >= 0 and summing to 1.
    """
    if low >= 0.0:
        return row
    row = [v if v > 0.0 else 0.0 for v in row]
    total = math.fsum(row)
    return [v / total for v in row]


def _coordinates(affine: tuple[tuple[float, ...], ...], p: list[float]) -> list[float]:
    """The barycentric coordinates ``lin @ p + off`` in scalars (``affine``: rows ``(lin..., off)``)."""
    if len(p) == 3:
        x, y, z = p
        return [a * x + b * y + c * z + o for a, b, c, o in affine]
    if len(p) == 2:
        x, y = p
        return [a * x + b * y + o for a, b, o in affine]
    return [math.fsum(a * v for a, v in zip(r, p, strict=False)) + r[-1] for r in affine]


@dataclass(frozen=True, eq=False)
class _Grid:
    """Per cell of a grid over the points' bounding box, the simplices that may hold a point of the cell."""

    low: tuple[float, ...]
    high: tuple[float, ...]
    inv: tuple[float, ...]
    m: int
    cells: tuple[tuple[int, ...], ...]
    affine: tuple[tuple[tuple[float, ...], ...], ...]

    @classmethod
    def build(cls, bary: Barycentric) -> _Grid | None:
        """The grid of ``bary``, or None beyond :data:`GRID_LIMIT` simplices or outside 2 and 3 dimensions."""
        d, n_s = bary.dim, int(bary.simplices.shape[0])
        if d not in GRID_CELLS or n_s > GRID_LIMIT:
            return None
        m = GRID_CELLS[d]
        low, high = bary.points.min(axis=0), bary.points.max(axis=0)
        width = high - low
        if not np.all(width > 0):
            return None
        axes = [low[j] + width[j] * np.arange(m + 1) / m for j in range(d)]
        nodes = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1)  # (m + 1, ..., d)
        coords = nodes.reshape(-1, d) @ bary.lin.T + bary.off  # (nodes, S (d + 1))
        coords = coords.reshape((m + 1,) * d + (n_s * (d + 1),))
        # the largest and smallest value of each coordinate over a cell's corners (an affine function has its
        # extremes over a box at corners)
        peak, trough = coords, coords
        for j in range(d):
            lo_side, hi_side = np.arange(m), np.arange(1, m + 1)
            peak = np.maximum(np.take(peak, lo_side, axis=j), np.take(peak, hi_side, axis=j))
            trough = np.minimum(np.take(trough, lo_side, axis=j), np.take(trough, hi_side, axis=j))
        peak = peak.reshape(m**d, n_s, d + 1)
        trough = trough.reshape(m**d, n_s, d + 1)
        keep = ~np.any(peak < -_GRID_MARGIN, axis=2)  # (cells, S): may hold a point of the cell
        holds = np.all(trough >= 0.0, axis=2)  # holds the whole cell: no other simplex holds an inner point
        share = trough.min(axis=2) + peak.min(axis=2)  # the likelier simplices first
        cells = []
        for c in range(m**d):
            whole = np.flatnonzero(holds[c])
            if whole.size:
                cells.append((int(whole[0]),))
                continue
            members = np.flatnonzero(keep[c])
            cells.append(tuple(members[np.argsort(-share[c, members], kind="stable")].tolist()))
        k = d + 1
        rows = np.column_stack([bary.lin, bary.off]).reshape(n_s, k, d + 1).tolist()
        affine = tuple(tuple(tuple(r) for r in simplex) for simplex in rows)
        return cls(low=tuple(low.tolist()), high=tuple(high.tolist()), inv=tuple((m / width).tolist()), m=m,
                   cells=tuple(cells), affine=affine)

    def find(self, p: list[float]) -> tuple[int, list[float], float] | None:
        """``(simplex, coordinates, lowest)`` of the first of the cell's simplices that holds ``p`` (all coordinates
        >= 0); ``(-1, ...)`` in a cell no simplex reaches; None when the grid does not settle it."""
        m, idx = self.m, 0
        for v, lo, hi, inv in zip(p, self.low, self.high, self.inv, strict=True):
            if not lo <= v <= hi:  # outside the box (or NaN): locate decides
                return None
            c = int((v - lo) * inv)
            idx = idx * m + (c if c < m else m - 1)
        candidates = self.cells[idx]
        if not candidates:
            return -1, [math.nan] * (len(p) + 1), -math.inf
        affine = self.affine
        for s in candidates:
            row = _coordinates(affine[s], p)
            low = min(row)
            if low >= 0.0:
                return s, row, low
        return None
