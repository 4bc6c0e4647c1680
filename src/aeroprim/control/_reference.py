"""A sampled reference trajectory with derivatives, to be tracked by a controller.

Build it from a DMP rollout (``Reference.from_rollout``) or from any samples (``Reference.from_samples``,
derivatives by finite differences when not given). Between samples the reference is interpolated linearly;
after its last sample it holds the final position with zero velocity and acceleration (a DMP has converged
to its goal by then).

A reference may be a batch: ``y``, ``yd``, ``ydd`` of shape (*B, N, D) on one time grid (N,), e.g. the K rollouts
(K, N, D) of a batched DMP rollout. :meth:`Reference.at` then gives one reference row per batch element, (*B, D),
which the controllers broadcast against a batch of states (..., n) exactly like the states' own leading axes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from aeroprim._checks import check_array, check_increasing, check_scalar
from aeroprim._errors import ShapeError, ValidationError
from aeroprim.systems import Trajectories

__all__ = ["Reference"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Reference(Trajectories):
    """Desired positions, velocities and accelerations of named coordinates: a :class:`Trajectories` to track.

    It adds to the shared trajectory type what tracking needs: validation, the derivatives always present,
    interpolation between samples (:meth:`at`) and the lookup of its names in a model's states.

    Attributes
    ----------
    t : ndarray, shape (N,)
        Strictly increasing times, s.
    y, yd, ydd : ndarray, shape (N, D) or (*B, N, D)
        One trajectory, or a batch of ``B`` trajectories on the same times.
    names : tuple of str, length D
        The state names the columns refer to (e.g. ``("alpha", "gamma")`` or ``("x", "y")``).
    units : tuple of str, optional
        Their units (empty when not given).
    """

    yd: FloatArray
    ydd: FloatArray
    names: tuple[str, ...]

    def __post_init__(self) -> None:
        t = check_increasing(self.t, "t")
        y = check_array(self.y, "y")
        if y.ndim < 2 or y.shape[-2] != t.size:
            raise ShapeError(
                f"y: expected shape (N, D) or (*B, N, D) with N = {t.size} (one row per time), got {y.shape}"
            )
        yd = check_array(self.yd, "yd", shape=y.shape)
        ydd = check_array(self.ydd, "ydd", shape=y.shape)
        names = tuple(self.names)
        if len(names) != y.shape[-1] or len(set(names)) != len(names):
            raise ShapeError(f"names: expected {y.shape[-1]} distinct names (one per column of y), got {names}")
        for key, val in (("t", t), ("y", y), ("yd", yd), ("ydd", ydd), ("names", names)):
            object.__setattr__(self, key, val)

    @classmethod
    def from_samples(
        cls,
        t: ArrayLike,
        y: ArrayLike,
        yd: ArrayLike | None = None,
        ydd: ArrayLike | None = None,
        *,
        names: tuple[str, ...] | list[str],
    ) -> Reference:
        """Reference from samples; missing derivatives by second-order finite differences.

        Parameters
        ----------
        t : array_like, shape (N,)
        y : array_like, shape (N,), (N, D) or a batch (*B, N, D)
        yd, ydd : array_like, optional, same shape as ``y``
        names : sequence of str, length D
        """
        tt = check_increasing(t, "t", min_size=3)
        ya = check_array(y, "y")
        if ya.ndim == 0:
            raise ShapeError(f"y: expected shape (N,), (N, D) or (*B, N, D) with N = {tt.size}, got a scalar")
        if ya.ndim == 1:
            ya = ya[:, None]
        if ya.shape[-2] != tt.size:
            raise ShapeError(f"y: expected {tt.size} rows (one per time), got {ya.shape}")
        yda = np.gradient(ya, tt, axis=-2, edge_order=2) if yd is None else check_array(yd, "yd").reshape(ya.shape)
        ydda = np.gradient(yda, tt, axis=-2, edge_order=2) if ydd is None else check_array(ydd, "ydd").reshape(ya.shape)
        return cls(t=tt, y=ya, yd=yda, ydd=ydda, names=tuple(names))

    @classmethod
    def from_rollout(
        cls, rollout: Any, *, names: tuple[str, ...] | list[str] | None = None, t0: float = 0.0
    ) -> Reference:
        """Reference from a DMP :class:`~aeroprim.primitives.Rollout` (any :class:`Trajectories`, or an object with
        ``t``, ``y``, ``yd``, ``ydd``): arrays (n_steps, D), or (R, n_steps, D).

        ``names`` defaults to nothing usable, so pass the state names the DMP dimensions refer to. ``t0``
        shifts the rollout's time axis.
        """
        y = getattr(rollout, "y", None)
        if y is None or getattr(rollout, "yd", None) is None or getattr(rollout, "ydd", None) is None:
            raise ValidationError("rollout: expected a Rollout with y, yd and ydd (ask the rollout for derivatives)")
        if np.ndim(y) < 2:
            raise ShapeError(f"rollout: expected y of shape (n_steps, D) or (R, n_steps, D), got {np.shape(y)}")
        if names is None:
            raise ValidationError("names: expected the state names of the rollout's dimensions, got None")
        shift = check_scalar(t0, "t0")
        same = tuple(names) == tuple(getattr(rollout, "names", ()))
        units = tuple(getattr(rollout, "units", ())) if same else ()
        return cls(t=np.asarray(rollout.t) + shift, y=rollout.y, yd=rollout.yd, ydd=rollout.ydd, names=tuple(names),
                   units=units)

    @property
    def n_dims(self) -> int:
        """Number of referenced coordinates ``D``."""
        return int(self.y.shape[-1])

    @property
    def batch_shape(self) -> tuple[int, ...]:
        """Leading batch axes ``B`` of ``y`` (``()`` for a single trajectory)."""
        return tuple(self.y.shape[:-2])

    @property
    def t_end(self) -> float:
        """Time of the last sample, s."""
        return float(self.t[-1])

    def __getitem__(self, index: Any) -> Reference:
        """The trajectories of batch element(s) ``index``; it indexes the batch axes ``B`` only."""
        if not self.batch_shape:
            raise ShapeError("reference: expected a batch of references to index, got a single one")
        sel = np.arange(math.prod(self.batch_shape)).reshape(self.batch_shape)[index]
        n, d = self.y.shape[-2:]

        def pick(a: FloatArray) -> FloatArray:
            return a.reshape(-1, n, d)[sel]

        return Reference(t=self.t, y=pick(self.y), yd=pick(self.yd), ydd=pick(self.ydd), names=self.names,
                         units=self.units)

    def at(self, t: float | ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Desired ``(y, yd, ydd)`` at time(s) ``t``.

        Each of shape (*B, D) for a scalar ``t``, else (*B, *t.shape, D) (``B`` empty for a single trajectory).
        Linear between samples, bit for bit as :func:`numpy.interp`; before the first sample the first sample is
        held; after the last, the last position with zero derivatives.
        """
        tq = np.asarray(t, dtype=np.float64)
        if tq.ndim == 0:
            return self._at_scalar(float(tq))
        flat = tq.reshape(-1)
        out = []
        for arr, hold in ((self.y, True), (self.yd, False), (self.ydd, False)):
            vals = _interp(self.t, flat, arr)
            if not hold:
                vals[..., flat > self.t[-1], :] = 0.0
            out.append(vals.reshape(*self.batch_shape, *tq.shape, self.n_dims))
        return out[0], out[1], out[2]

    def _at_scalar(self, tq: float) -> tuple[FloatArray, FloatArray, FloatArray]:
        """:meth:`at` for one time (the closed loops' per-step call): the same arithmetic on basic-indexed rows."""
        t, arrs = self.t, (self.y, self.yd, self.ydd)
        j = int(np.searchsorted(t, tq, side="right")) - 1
        if math.isnan(tq):
            rows = [np.full(a.shape[:-2] + a.shape[-1:], np.nan) for a in arrs]
        elif j < 0 or j >= t.size - 1 or tq == t[j]:  # held ends and knots: the sample itself
            rows = [a[..., max(j, 0), :].copy() for a in arrs]
        else:
            t0, t1 = float(t[j]), float(t[j + 1])
            rows = [_between(a[..., j, :], a[..., j + 1, :], t0, t1, tq) for a in arrs]
        if tq > t[-1]:
            rows[1][...] = 0.0
            rows[2][...] = 0.0
        return rows[0], rows[1], rows[2]

    def index_in(self, state_names: tuple[str, ...]) -> list[int]:
        """Indices of this reference's names among ``state_names``; a clear error for a missing one."""
        missing = [n for n in self.names if n not in state_names]
        if missing:
            raise ValidationError(
                f"reference names: expected names among the states {state_names}, got unknown {tuple(missing)}"
            )
        return [state_names.index(n) for n in self.names]


def _between(f0: FloatArray, f1: FloatArray, t0: float, t1: float, tq: float) -> FloatArray:
    """NumPy's interpolation between two sample rows for ``t0 < tq < t1`` (see :func:`_interp`)."""
    with np.errstate(all="ignore"):
        slope = (f1 - f0) / (t1 - t0)
        out = slope * (tq - t0) + f0
        nan = np.isnan(out)
        if nan.any():
            other = slope * (tq - t1) + f1
            out = np.where(nan, np.where(np.isnan(other) & (f0 == f1), f0, other), out)
    return np.asarray(out)


def _interp(t: FloatArray, tq: FloatArray, a: FloatArray) -> FloatArray:
    """:func:`numpy.interp` of every column of ``a`` (*B, N, D) on ``t`` (N,) at ``tq`` (M,): (*B, M, D).

    The same operations in the same order as NumPy's implementation (slope times offset plus the left sample;
    exactly the sample at a knot; the ends held; the other side where the first gives NaN), vectorized over the
    batch and the columns.
    """
    j = np.searchsorted(t, tq, side="right") - 1  # t[j] <= tq < t[j + 1]; -1 before, N - 1 from the last on
    jl = np.clip(j, 0, t.size - 2)
    t0, t1 = t[jl][:, None], t[jl + 1][:, None]
    f0, f1 = a[..., jl, :], a[..., jl + 1, :]
    with np.errstate(all="ignore"):
        slope = (f1 - f0) / (t1 - t0)
        out = slope * (tq[:, None] - t0) + f0
        nan = np.isnan(out)
        if nan.any():
            other = slope * (tq[:, None] - t1) + f1
            out = np.where(nan, np.where(np.isnan(other) & (f0 == f1), f0, other), out)
    out = np.where(((j < 0) | (tq == t0[:, 0]))[:, None], f0, out)
    out = np.where((j >= t.size - 1)[:, None], f1, out)
    if np.isnan(tq).any():
        out = np.where(np.isnan(tq)[:, None], np.nan, out)
    return out
