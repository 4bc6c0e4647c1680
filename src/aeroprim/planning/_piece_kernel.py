"""Straight pieces from the library without a library read per piece: its primitives held as arrays.

A piece is a primitive synthesized for a local target ``(a, b)`` (heading towards it): convex weights
``alpha`` of the library's goals reproducing the target (eq. 25), the primitives combined in parallel
(:func:`aeroprim.primitives.combine_parallel`: weights ``sum alpha_i s_i w_i``, goal ``sum alpha_i g_i``, the
alpha-weighted duration) and sent to the target by a goal change. :class:`LibraryPieces` reads the library's
latest ``uav2d`` primitives once and does all of it with small array products:

* ``alpha`` are the barycentric coordinates of the target in the triangle of the goals' Delaunay triangulation
  that contains it (:class:`aeroprim.library.Barycentric`, shared with synthesis by simplex; unique, and
  continuous in the target), over ``(x, y)`` as :func:`aeroprim.library.synthesize` tests its hull; a target
  outside the hull takes those of its nearest point on the hull (an edge or a vertex) and is reached by the
  goal change (``extrapolated``), as ``synthesize(..., extrapolate=True)`` does;
* the combined duration is rounded to the planner's step (the maneuver's samples fall on the piece's grid, and
  the operators are shared by every piece of that duration);
* a rollout is ``stacked @ [s w, -g, tau v0, g]`` with the cached rollout operator of its duration
  (:func:`aeroprim.primitives.rollout_operator`), for the ``x`` and ``y`` dimensions only.

The :class:`PieceSpec` it returns gives the same :class:`~aeroprim.primitives.DMP` as the combination would
(``tests/planning/test_piece_kernel.py`` checks the rollouts against :meth:`DMP.rollout`). A library whose
primitives do not share their DMP parameters, or whose goals do not span a triangle, is not held
(:meth:`LibraryPieces.from_library` returns None) and the caller synthesizes each piece with
:func:`aeroprim.library.synthesize`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import NDArray

from aeroprim.library import Barycentric
from aeroprim.primitives import DMP, DMPParams, rollout_operator

__all__ = ["LibraryPieces", "OperatorCache", "PieceSpec"]

FloatArray = NDArray[np.float64]
_DROP = 1e-10


@dataclass(frozen=True, eq=False)
class PieceSpec:
    """A synthesized piece: the combined primitive's arrays (before temporal scaling and weight offsets).

    Attributes
    ----------
    weights : ndarray, shape (n_dims, n_basis)
    start, goal : ndarray, shape (n_dims,)
        ``goal`` the local target ``(a, b, atan2(b, a))``.
    amplitude, demo_range : ndarray, shape (n_dims,)
        The combination's spatial-scaling reference (``DMP.demo_amplitude``, ``DMP.demo_range``).
    duration : float
        s.
    params : DMPParams
    names : tuple of str
        The primitives combined, by decreasing weight.
    alpha : ndarray, shape (n_used,)
    extrapolated : bool
    state_names, units : tuple of str
    cols : ndarray, shape (n_basis + 3, 2)
        The rollout's parameters ``[s w, -g, tau v0, g]`` of ``x`` and ``y`` (``tau v0`` zero, set per rollout);
        computed from the fields above when not given.
    """

    weights: FloatArray
    start: FloatArray
    goal: FloatArray
    amplitude: FloatArray
    demo_range: FloatArray
    duration: float
    params: DMPParams
    names: tuple[str, ...]
    alpha: FloatArray
    extrapolated: bool
    state_names: tuple[str, ...] = ()
    units: tuple[str, ...] = ()
    cols: FloatArray = field(default=None, repr=False)  # type: ignore[arg-type]  # set in __post_init__ when not given

    def __post_init__(self) -> None:
        if self.cols is not None:  # given by LibraryPieces.spec (with its scale)
            return
        b = self.weights.shape[1]
        cols = np.zeros((b + 3, 2))  # the rollout's parameters [s w, y0 - g, z0, g] of x and y, z0 set per rollout
        cols[:b] = (self.weights[:2] * self.scale[:2, None]).T
        cols[b] = -self.goal[:2]  # rolled out from the origin
        cols[b + 2] = self.goal[:2]
        object.__setattr__(self, "cols", cols)

    @classmethod
    def from_dmp(cls, dmp: DMP, names: tuple[str, ...], alpha: FloatArray, extrapolated: bool) -> PieceSpec:
        """The spec of a primitive already combined (e.g. by :func:`aeroprim.library.synthesize`)."""
        assert dmp.demo_amplitude is not None and dmp.demo_range is not None
        return cls(weights=np.asarray(dmp.weights), start=np.asarray(dmp.start), goal=np.asarray(dmp.goal),
                   amplitude=np.asarray(dmp.demo_amplitude), demo_range=np.asarray(dmp.demo_range),
                   duration=dmp.duration, params=dmp.params, names=names, alpha=np.asarray(alpha),
                   extrapolated=extrapolated, state_names=dmp.state_names, units=dmp.units)

    @cached_property
    def scale(self) -> FloatArray:
        """Spatial scale of a rollout from the origin to ``goal``, shape (n_dims,) (as :meth:`DMP.spatial_scale`)."""
        p = self.params
        if not p.spatial_scaling:
            return np.ones_like(self.goal)
        out = []
        for g, a, r in zip(self.goal.tolist(), self.amplitude.tolist(), self.demo_range.tolist(), strict=True):
            usable = abs(a) >= p.min_amplitude_ratio * r and abs(a) > 1e-12
            out.append(g / a if usable else 1.0)
        return np.array(out)

    def dmp(self, offset: FloatArray | None = None, duration: float | None = None) -> DMP:
        """The primitive, with a weight offset (n_dims, n_basis) and another duration if given."""
        w = self.weights if offset is None else self.weights + offset
        return DMP(weights=w, start=self.start, goal=self.goal, duration=self.duration if duration is None
                   else duration, params=self.params, demo_amplitude=self.amplitude, demo_range=self.demo_range,
                   state_names=self.state_names, units=self.units)


@dataclass
class OperatorCache:
    """Rollout rows of ``y``, ``yd``, ``ydd`` per duration on one uniform grid, kept for every duration met.

    Parameters
    ----------
    params : DMPParams
    dt : float
        s.
    """

    params: DMPParams
    dt: float
    _rows: dict[int, FloatArray] = field(default_factory=dict, repr=False)
    _heads: dict[tuple[int, int, int], tuple[FloatArray, FloatArray, int]] = field(default_factory=dict, repr=False)

    def samples(self, tau: float) -> FloatArray:
        """``(3 n, n_basis + 3)`` rows sample by sample for the grid ``dt * arange(n)``, ``n = round(tau / dt) + 1``:
        row ``3 k`` gives ``y``, ``3 k + 1`` ``yd`` and ``3 k + 2`` ``ydd`` at sample ``k`` (so the first ``m``
        samples are the first ``3 m`` rows). Kept per duration (``_rows``, keyed by ``round(tau * 1e9)``)."""
        key = round(tau * 1e9)
        hit = self._rows.get(key)
        if hit is None:
            n = round(tau / self.dt) + 1
            op = rollout_operator(float(tau), self.params, dt=self.dt, n_steps=n)
            stacked = op.stacked[: 3 * n]
            hit = np.ascontiguousarray(stacked.reshape(3, n, -1).transpose(1, 0, 2).reshape(3 * n, -1))
            self._rows[key] = hit
        return hit

    def head(self, tau: float, fixed: int, part: int) -> tuple[FloatArray, FloatArray, int]:
        """``(samples, head, n)``: :meth:`samples`' rows, the first ``m = min(n, fixed + n // part)`` samples'
        rows transposed, ``(n_basis + 3, 3 m)`` (contiguous: a product with them costs less than with the rows),
        and ``n``. Kept per duration."""
        key = (round(tau * 1e9), fixed, part)
        hit = self._heads.get(key)
        if hit is None:
            rows = self.samples(tau)
            n = rows.shape[0] // 3
            hit = self._heads[key] = (rows, np.ascontiguousarray(rows[: 3 * min(n, fixed + n // part)].T), n)
        return hit

    def rows(self, tau: float) -> FloatArray:
        """``(3 n, n_basis + 3)`` rows stacked: the ``y`` rows of the grid ``dt * arange(n)``, then ``yd``, then ``ydd``
        (:meth:`samples` reordered; a new array)."""
        sm = self.samples(tau)
        n = sm.shape[0] // 3
        return np.ascontiguousarray(sm.reshape(n, 3, -1).transpose(1, 0, 2).reshape(3 * n, -1))

    def rollout(self, spec: PieceSpec, tau: float, velocity: tuple[float, float] | FloatArray,
                offset: FloatArray | None = None) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``y, yd, ydd`` (n, 2) of the piece's ``x`` and ``y`` from the origin with the start ``velocity`` (2,).

        Parameters
        ----------
        spec : PieceSpec
        tau : float
            Duration (temporal scaling), s.
        velocity : tuple of float or ndarray, shape (2,)
            Start velocity of ``x``, ``y`` (the heading's is zero).
        offset : ndarray, shape (n_dims, n_basis), optional
            Added to the weights.
        """
        out = self.product(spec, tau, velocity, offset)
        n = out.shape[0] // 3
        return out[:n], out[n : 2 * n], out[2 * n :]

    def product(self, spec: PieceSpec, tau: float, velocity: tuple[float, float] | FloatArray,
                offset: FloatArray | None = None) -> FloatArray:
        """:meth:`rollout`'s ``y``, ``yd``, ``ydd`` stacked, shape (3 n, 2)."""
        rows = self.samples(tau)
        cols = spec.cols.copy()
        b = cols.shape[0] - 3
        if offset is not None:
            cols[:b] += (offset[:2] * spec.scale[:2, None]).T
        cols[b + 1, 0], cols[b + 1, 1] = tau * float(velocity[0]), tau * float(velocity[1])
        n = rows.shape[0] // 3
        return np.ascontiguousarray((rows @ cols).reshape(n, 3, 2).transpose(1, 0, 2).reshape(3 * n, 2))


@dataclass(frozen=True, eq=False)
class LibraryPieces:
    """The latest ``uav2d`` primitives of a library as arrays; see the module docstring.

    Attributes
    ----------
    names : tuple of str
    goals : ndarray, shape (P, n_dims)
    weights : ndarray, shape (P, n_dims, n_basis)
        ``s_i w_i``: each primitive's weights times its own spatial scale.
    starts, ranges : ndarray, shape (P, n_dims)
    durations : ndarray, shape (P,)
    params : DMPParams
    triangles : ndarray of int, shape (T, 3)
        Of the goals' ``(x, y)``.
    edges : ndarray of int, shape (E, 2)
        Of their convex hull.
    table : object
        The library's goal table it was read from (a new one means the library changed).
    bary : Barycentric
        The goals' ``(x, y)`` triangulated (:class:`aeroprim.library.Barycentric`, the one barycentric weighting
        synthesis by simplex uses too); ``triangles`` and ``edges`` are its simplices and facets. Built from
        ``goals`` when not given.
    """

    names: tuple[str, ...]
    goals: FloatArray
    weights: FloatArray
    starts: FloatArray
    ranges: FloatArray
    durations: FloatArray
    params: DMPParams
    triangles: NDArray[np.intp]
    edges: NDArray[np.intp]
    table: Any
    state_names: tuple[str, ...] = ()
    units: tuple[str, ...] = ()
    bary: Barycentric | None = field(default=None, repr=False)
    _taus: list[float] = field(init=False, repr=False)
    _nw: int = field(init=False, repr=False)
    _packed: FloatArray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if self.bary is None:
            object.__setattr__(self, "bary", Barycentric.build(self.goals[:, :2]))
        object.__setattr__(self, "_taus", self.durations.tolist())
        object.__setattr__(self, "_nw", int(self.weights.shape[1] * self.weights.shape[2]))
        p = self.goals.shape[0]
        # one row per primitive: [s w (flat), goal, start, range, duration], combined by one product with alpha
        object.__setattr__(self, "_packed", np.hstack([self.weights.reshape(p, -1), self.goals, self.starts,
                                                       self.ranges, self.durations[:, None]]))

    @classmethod
    def from_library(cls, library: Any, system: str = "uav2d") -> LibraryPieces | None:
        """Read ``library``'s latest 3-dimensional ``system`` primitives; None if they cannot be held."""
        table = library.goal_table(system, n_dims=3)
        if len(table.names) < 3 or len(set(table.signatures)) != 1:
            return None
        dmps = [library.get(n, int(r)).dmp for n, r in zip(table.names, table.revisions, strict=True)]
        goals = np.array([d.goal for d in dmps], dtype=np.float64)
        bary = Barycentric.build(goals[:, :2])
        if bary is None:
            return None
        simplices = bary.simplices
        m = np.concatenate([np.swapaxes(goals[simplices][:, :, :2], 1, 2), np.ones((simplices.shape[0], 1, 3))],
                           axis=1)
        if np.min(np.abs(np.linalg.det(m))) < 1e-12:
            return None
        ref = dmps[0]
        return cls(names=tuple(table.names), goals=goals,
                   weights=np.array([d.spatial_scale()[:, None] * d.weights for d in dmps]),
                   starts=np.array([d.start for d in dmps]), ranges=np.array([d.demo_range for d in dmps]),
                   durations=np.array([d.duration for d in dmps]), params=ref.params, triangles=simplices,
                   edges=bary.facets, table=table, state_names=ref.state_names, units=ref.units, bary=bary)

    def alpha(self, target: tuple[float, float] | FloatArray) -> tuple[list[int], list[float], bool]:
        """``(rows, alpha, extrapolated)``: convex weights (> 0, sum 1, largest first) for ``(x, y)`` (2,)."""
        assert self.bary is not None
        vertices, w, extrapolated = self.bary.weights((float(target[0]), float(target[1])), tol=1e-12)
        idx, a = vertices.tolist(), w.tolist()  # outside the hull: its nearest point's, on an edge
        kept = sorted(((-ai, i, r) for i, (ai, r) in enumerate(zip(a, idx, strict=True)) if ai > _DROP))
        total = -sum(k[0] for k in kept)
        return [r for _, _, r in kept], [-ai / total for ai, _, _ in kept], extrapolated

    def spec(self, ahead: float, side: float, dt: float) -> PieceSpec:
        """The piece to the local target ``(ahead, side)``, heading towards it; its duration a multiple of ``dt``.

        Computed as one target of :func:`aeroprim.planning._piece_table.piece_arrays` (the same numbers as in a
        batch of targets: elementwise arithmetic only)."""
        from aeroprim.planning._piece_table import piece_arrays, spec_from

        return spec_from(self, piece_arrays(self, np.array([float(ahead)]), np.array([float(side)]), dt), 0)
