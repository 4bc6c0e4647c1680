"""The pieces of many local targets at once: :class:`LibraryPieces`' synthesis vectorized, and a table of it.

:func:`piece_arrays` computes for targets ``(a_k, b_k)`` (K,) what :meth:`LibraryPieces.spec` gives one at a time,
with elementwise array operations only (no product whose summation order could depend on the batch), so a target
gets the same numbers in a batch of one as in a batch of thousands:

* the barycentric coordinates of the target in every triangle of the goals (``lin @ p + off`` written out per
  coordinate), the triangle whose lowest coordinate is largest; outside the hull (lowest below ``-1e-12``) the
  nearest point on the hull's edges, as :meth:`aeroprim.library.Barycentric.weights`;
* weights up to ``1e-10`` dropped, the rest ordered by decreasing weight (ties by position) and renormalized;
* the combination ``sum alpha_i [s_i w_i, g_i, y0_i, range_i, tau_i]``, the duration (the primitives' common one,
  else the weighted one) rounded to the step, the spatial scale and the rollout's columns.

:class:`PieceTable` holds them for every target of a grid (the planner's 1 cm grid of local targets over the
library's reach), so that a piece the planner has not met before costs an index, not a synthesis: on the
2-D benchmark forests a plan met about 35 new targets, 80 us each to synthesize.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from aeroprim.planning._piece_kernel import PieceSpec  # (at import, not per piece: an import costs microseconds)

if TYPE_CHECKING:
    from aeroprim.planning._piece_kernel import LibraryPieces

__all__ = ["PieceArrays", "PieceTable", "piece_arrays"]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]
_DROP = 1e-10
_INSIDE = -1e-12


@dataclass(frozen=True, eq=False)
class PieceArrays:
    """The pieces of K targets (see the module docstring).

    Attributes
    ----------
    rows : ndarray of int, shape (K, 3)
        Primitives combined, by decreasing weight; ``count`` of them are used.
    alpha : ndarray, shape (K, 3)
        Their weights (0 past ``count``).
    count : ndarray of int, shape (K,)
    extrapolated : ndarray of bool, shape (K,)
    comb : ndarray, shape (K, n_dims n_basis + 3 n_dims + 1)
        ``sum alpha_i [s_i w_i (flat), g_i, y0_i, range_i, tau_i]``.
    goal : ndarray, shape (K, n_dims)
        ``(a, b, atan2(b, a))``.
    scale : ndarray, shape (K, n_dims)
        Spatial scale of the rollout from the origin to ``goal``.
    tau : ndarray, shape (K,)
        Duration (s), a multiple of the step.
    amplitude, demo_range : ndarray, shape (K, n_dims)
        The combination's spatial-scaling reference (:class:`PieceSpec`'s).
    cols : ndarray, shape (K, n_basis + 3, 2)
        The rollout's columns ``[s w, -g, 0, g]`` of ``x`` and ``y`` (:attr:`PieceSpec.cols`).
    """

    rows: IntArray
    alpha: FloatArray
    count: IntArray
    extrapolated: NDArray[np.bool_]
    comb: FloatArray
    goal: FloatArray
    scale: FloatArray
    tau: FloatArray
    amplitude: FloatArray
    demo_range: FloatArray
    cols: FloatArray


def piece_arrays(kernel: LibraryPieces, ahead: ArrayLike, side: ArrayLike, dt: float) -> PieceArrays:
    """The pieces to the local targets ``(ahead_k, side_k)`` (K,), durations multiples of ``dt``; see the module."""
    x = np.asarray(ahead, dtype=np.float64).reshape(-1)
    y = np.asarray(side, dtype=np.float64).reshape(-1)
    k_n = x.size
    bary = kernel.bary
    assert bary is not None
    lin3 = bary.lin.reshape(-1, 3, 2)  # (S, 3, 2)
    off2 = bary.off.reshape(-1, 3)
    coords = lin3[None, :, :, 0] * x[:, None, None] + lin3[None, :, :, 1] * y[:, None, None] + off2[None]  # (K, S, 3)
    worst = coords.min(axis=2)
    s = worst.argmax(axis=1)
    ar = np.arange(k_n)
    low = worst[ar, s]
    inside = low >= _INSIDE
    verts = bary.simplices[s].astype(np.intp)  # (K, 3)
    w = coords[ar, s]  # (K, 3)
    out = ~inside
    if np.any(out):  # the nearest point on the hull's edges
        pts = bary.points
        a0, a1 = pts[bary.facets[:, 0]], pts[bary.facets[:, 1]]
        d = a1 - a0  # (E, 2)
        xo, yo = x[out, None], y[out, None]
        t = ((xo - a0[:, 0]) * d[:, 0] + (yo - a0[:, 1]) * d[:, 1]) / (d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1])
        t = np.clip(t, 0.0, 1.0)
        ex, ey = a0[:, 0] + t * d[:, 0] - xo, a0[:, 1] + t * d[:, 1] - yo
        e = np.argmin(ex * ex + ey * ey, axis=1)
        te = t[np.arange(e.size), e]
        vo = np.zeros((e.size, 3), dtype=np.intp)
        vo[:, :2] = bary.facets[e]
        verts[out] = vo
        w[out] = np.stack([1.0 - te, te, np.zeros_like(te)], axis=1)
    kept = w > _DROP
    w = np.where(kept, w, 0.0)
    order = np.argsort(-w, axis=1, kind="stable")  # decreasing weight, ties by position; dropped ones last
    w = np.take_along_axis(w, order, axis=1)
    verts = np.take_along_axis(verts, order, axis=1)
    kept = np.take_along_axis(kept, order, axis=1)
    total = w[:, 0] + w[:, 1] + w[:, 2]
    alpha = w / total[:, None]
    verts = np.where(kept, verts, verts[:, :1])  # a dropped vertex: any row (weight 0)
    packed = kernel._packed
    comb = (alpha[:, 0, None] * packed[verts[:, 0]] + alpha[:, 1, None] * packed[verts[:, 1]]
            + alpha[:, 2, None] * packed[verts[:, 2]])
    nw, dims = kernel._nw, kernel.goals.shape[1]
    taus = kernel.durations[verts]  # (K, 3)
    same = np.all(~kept | (taus == taus[:, :1]), axis=1)
    tau = np.where(same, taus[:, 0], comb[:, -1])
    tau = np.maximum(1.0, np.rint(tau / dt)) * dt
    goal = np.empty((k_n, dims))
    goal[:, 0], goal[:, 1] = x, y
    if dims > 2:
        goal[:, 2] = np.arctan2(y, x)
        goal[:, 3:] = 0.0
    amp = comb[:, nw : nw + dims] - comb[:, nw + dims : nw + 2 * dims]
    rng = np.maximum(comb[:, nw + 2 * dims : nw + 3 * dims], np.abs(amp))
    p = kernel.params
    if p.spatial_scaling:
        usable = (np.abs(amp) >= p.min_amplitude_ratio * rng) & (np.abs(amp) > 1e-12)
        scale = np.where(usable, goal / np.where(usable, amp, 1.0), 1.0)
    else:
        scale = np.ones((k_n, dims))
    b = kernel.weights.shape[2]
    cols = np.empty((k_n, b + 3, 2))
    np.multiply(comb[:, :nw].reshape(k_n, dims, b)[:, :2].transpose(0, 2, 1), scale[:, None, :2], out=cols[:, :b])
    cols[:, b] = -goal[:, :2]  # rolled out from the origin
    cols[:, b + 1] = 0.0  # tau v0, set per rollout
    cols[:, b + 2] = goal[:, :2]
    return PieceArrays(rows=verts, alpha=alpha, count=kept.sum(axis=1).astype(np.intp), extrapolated=out,
                       comb=comb, goal=goal, scale=scale, tau=tau, amplitude=amp, demo_range=rng, cols=cols)


def spec_from(kernel: LibraryPieces, arrays: PieceArrays, i: int) -> PieceSpec:
    """The :class:`PieceSpec` of target ``i`` of ``arrays``, its arrays views of ``arrays``' rows (a table's rows
    are read-only)."""
    nw, dims, b = kernel._nw, kernel.goals.shape[1], kernel.weights.shape[2]
    comb = arrays.comb[i]
    n = int(arrays.count[i])
    names = kernel.names
    out = PieceSpec(weights=comb[:nw].reshape(dims, b), start=comb[nw + dims : nw + 2 * dims], goal=arrays.goal[i],
                    amplitude=arrays.amplitude[i], demo_range=arrays.demo_range[i], duration=float(arrays.tau[i]),
                    params=kernel.params, names=tuple([names[r] for r in arrays.rows[i, :n].tolist()]),
                    alpha=arrays.alpha[i, :n], extrapolated=bool(arrays.extrapolated[i]),
                    state_names=kernel.state_names, units=kernel.units, cols=arrays.cols[i])
    object.__setattr__(out, "scale", arrays.scale[i])  # the cached property, computed with the rest
    return out


@dataclass(frozen=True, eq=False)
class PieceTable:
    """:func:`piece_arrays` for the targets ``(i res, j res)``, ``1 <= i <= n_ahead``, ``|j| <= n_side``.

    Attributes
    ----------
    kernel : LibraryPieces
    resolution : float
        m.
    dt : float
        s.
    n_ahead, n_side : int
    arrays : PieceArrays
        Row ``(i - 1) (2 n_side + 1) + j + n_side`` for the target ``(i, j)``.
    """

    kernel: LibraryPieces
    resolution: float
    dt: float
    n_ahead: int
    n_side: int
    arrays: PieceArrays

    @classmethod
    def build(cls, kernel: LibraryPieces, resolution: float, dt: float, ahead: float, side: float) -> PieceTable:
        """The table over ``0 < a <= ahead``, ``|b| <= side`` (m) on the grid ``resolution``."""
        n_a = max(1, math.ceil(ahead / resolution))
        n_s = max(0, math.ceil(side / resolution))
        i = np.arange(1, n_a + 1)
        j = np.arange(-n_s, n_s + 1)
        ii, jj = np.meshgrid(i, j, indexing="ij")
        arrays = piece_arrays(kernel, ii.ravel() * resolution, jj.ravel() * resolution, dt)
        for a in (arrays.rows, arrays.alpha, arrays.count, arrays.extrapolated, arrays.comb, arrays.goal,
                  arrays.scale, arrays.tau, arrays.amplitude, arrays.demo_range, arrays.cols):
            a.setflags(write=False)
        return cls(kernel=kernel, resolution=resolution, dt=dt, n_ahead=n_a, n_side=n_s, arrays=arrays)

    def row(self, i: int, j: int) -> int:
        """Row of the target ``(i, j)`` (grid units), -1 outside the table."""
        if 1 <= i <= self.n_ahead and -self.n_side <= j <= self.n_side:
            return (i - 1) * (2 * self.n_side + 1) + j + self.n_side
        return -1

    def spec(self, i: int, j: int) -> PieceSpec | None:
        """The piece to ``(i res, j res)``, or None outside the table."""
        r = self.row(i, j)
        return None if r < 0 else spec_from(self.kernel, self.arrays, r)

    @property
    def nbytes(self) -> int:
        """Bytes held."""
        a = self.arrays
        return int(sum(v.nbytes for v in (a.rows, a.alpha, a.count, a.extrapolated, a.comb, a.goal, a.scale, a.tau,
                                          a.amplitude, a.demo_range, a.cols)))
