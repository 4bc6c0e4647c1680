"""Barycentric weights of a point in the Delaunay triangulation of a set of points (goals), one implementation.

Synthesis by simplex (:func:`aeroprim.library.synthesize` with ``method="simplex"``) and the planner's pieces
(``aeroprim.planning``) both weight library primitives by the barycentric coordinates of the target in the
Delaunay simplex of the goals that holds it: the weights are unique, sum to 1 and change continuously with the
target. :class:`Barycentric` triangulates once and keeps, for every simplex, the affine map from a point to its
coordinates, so that locating a point among a few hundred simplices is one small product (Qhull's walk beyond
:data:`DIRECT_LIMIT` simplices). Outside the hull, :meth:`Barycentric.weights` gives those of the nearest point
of the hull (on a facet, an edge or a vertex).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["Barycentric"]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]

#: Up to this many simplices, every simplex's coordinates are computed at once (one product beats the walk).
DIRECT_LIMIT = 1024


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
