"""A quadrotor maneuver through 3-D waypoints from library pieces, by superposition, and its RotorPy trajectory.

Route segments are cut into equal pieces whose displacements lie inside the library's box
(:class:`QuadPieceSource`). Piece ``k`` is the library's convex combination for its displacement ``d_k``: the
weighted sum of the stored primitives' exact flat rollouts (jerk and snap included), started from rest at
``t_k``. Primitives from rest of one duration combine linearly, so the maneuver is their sum,
``y(t) = start + sum_k D_k(t - t_k)`` (``D_k`` zero before ``t_k``, its settled displacement after ``1.5``
durations): a serial combination that is smooth to the snap, with ``t_{k+1} = t_k + overlap * duration``.
``overlap = 1`` stops at every vertex (the reference keeps to the route's segments); less overlaps the pieces
and rounds the route's corners. All pieces are slowed by one exact temporal scaling (``stretch``, from a fixed
ladder so that the rollouts are cached) until the sum keeps a speed and an acceleration limit. The yaw is held
at the library's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from aeroprim._checks import check_positive, check_range
from aeroprim._errors import ValidationError
from aeroprim.planning._quad_pieces import QuadPieceSource

__all__ = ["STRETCHES", "QuadManeuver", "QuadPiece", "SampledTrajectory", "build_quad_maneuver", "max_norm"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class QuadPiece:
    """One library piece of a quadrotor maneuver.

    Attributes
    ----------
    names : tuple of str
        The library primitives combined.
    alpha : ndarray, shape (n_primitives,)
        Their convex weights (zeros included).
    delta : ndarray, shape (3,)
        The piece's displacement (m).
    origin : ndarray, shape (3,)
        The route vertex it starts from (m).
    t_start, t_end : float
        When it moves (s).
    """

    names: tuple[str, ...]
    alpha: FloatArray
    delta: FloatArray
    origin: FloatArray
    t_start: float
    t_end: float


@dataclass(frozen=True, eq=False)
class QuadManeuver:
    """A quadrotor reference stitched from pieces, on a uniform grid.

    Attributes
    ----------
    t : ndarray, shape (N,)
        From 0 (s), step ``dt``.
    y, yd, ydd, yddd, ydddd : ndarray, shape (N, 3)
        Position (m, world ENU) and its derivatives up to snap.
    yaw : float
        Held (rad).
    parts : tuple of QuadPiece
    stretch : float
        The pieces' temporal scaling (their duration over the library's).
    overlap : float
    """

    t: FloatArray
    y: FloatArray
    yd: FloatArray
    ydd: FloatArray
    yddd: FloatArray
    ydddd: FloatArray
    yaw: float
    parts: tuple[QuadPiece, ...]
    stretch: float
    overlap: float

    @property
    def duration(self) -> float:
        """s."""
        return float(self.t[-1])

    @property
    def dt(self) -> float:
        """s."""
        return float(self.t[1] - self.t[0]) if self.t.size > 1 else 0.0

    def trajectory(self) -> SampledTrajectory:
        """The RotorPy trajectory of this maneuver."""
        return SampledTrajectory(self)


class SampledTrajectory:
    """A :class:`QuadManeuver` as RotorPy's trajectory (duck-typed ``update(t) -> dict`` of flat outputs).

    At a grid time ``update`` is a look-up; between grid times the values are interpolated linearly; after the
    end (and at ``t = inf``) it is the last position at rest. ``t_end`` is the maneuver's end: up to ``t_end``
    plus ``1e-9`` of it (a clock that sums its steps reads a little past ``t_end`` at the last sample) it is the
    table's last row.
    """

    def __init__(self, maneuver: QuadManeuver) -> None:
        self.maneuver = maneuver
        self.t_end = maneuver.duration
        self._last = self.t_end + 1e-9 * max(1.0, self.t_end)  # the clock's rounding at the end: still the table
        self._dt = maneuver.dt
        self._cols = (maneuver.y, maneuver.yd, maneuver.ydd, maneuver.yddd, maneuver.ydddd)
        self._rest = {"x": maneuver.y[-1].copy(), "x_dot": np.zeros(3), "x_ddot": np.zeros(3),
                      "x_dddot": np.zeros(3), "x_ddddot": np.zeros(3), "yaw": maneuver.yaw, "yaw_dot": 0.0,
                      "yaw_ddot": 0.0}

    def update(self, t: float) -> dict[str, Any]:
        """Flat outputs at ``t`` (s): ``x``, ``x_dot``, ..., ``x_ddddot`` (3,), ``yaw``, ``yaw_dot``, ``yaw_ddot``."""
        if not t <= self._last:
            return {k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in self._rest.items()}
        s = max(float(t), 0.0) / self._dt
        k = int(s)
        f = s - k
        keys = ("x", "x_dot", "x_ddot", "x_dddot", "x_ddddot")
        n = self._cols[0].shape[0]
        if f < 1e-9 or k >= n - 1:
            k = min(k, n - 1)
            out = {name: col[k].copy() for name, col in zip(keys, self._cols, strict=True)}
        else:
            out = {name: (1.0 - f) * col[k] + f * col[k + 1] for name, col in zip(keys, self._cols, strict=True)}
        out.update(yaw=self.maneuver.yaw, yaw_dot=0.0, yaw_ddot=0.0)
        return out

    def table(self, times: ArrayLike) -> dict[str, FloatArray]:
        """:meth:`update` at every time of ``times`` (N,) at once, the same numbers (the same floating-point
        operations, elementwise): (N, 3) for ``x`` ... ``x_ddddot``, (N,) for ``yaw``, ``yaw_dot``, ``yaw_ddot``."""
        t = np.asarray(times, dtype=np.float64).ravel()
        moving = t <= self._last
        s = np.maximum(t[moving], 0.0) / self._dt
        k = s.astype(np.intp)  # int(): s >= 0
        f = s - k
        n = self._cols[0].shape[0]
        exact = (f < 1e-9) | (k >= n - 1)
        k = np.minimum(k, n - 1)
        k1 = np.minimum(k + 1, n - 1)  # read only where not exact (then k + 1 < N)
        keys = ("x", "x_dot", "x_ddot", "x_dddot", "x_ddddot")
        out: dict[str, FloatArray] = {}
        for name, col in zip(keys, self._cols, strict=True):
            tab = np.empty((t.size, 3))
            tab[~moving] = self._rest[name]
            a = col[k]
            v = (1.0 - f)[:, None] * a + f[:, None] * col[k1]
            v[exact] = a[exact]
            tab[moving] = v
            out[name] = tab
        out["yaw"] = np.full(t.size, float(self.maneuver.yaw))
        out["yaw_dot"] = np.zeros(t.size)
        out["yaw_ddot"] = np.zeros(t.size)
        return out


def max_norm(v: FloatArray) -> float:
    """``max_i ||v_i||`` of vectors ``v`` (N, 3): the same value as ``np.max(np.linalg.norm(v, axis=1))`` (the
    squares summed in the same order, ``sqrt`` monotone and correctly rounded), without a reduction over a
    3-long axis (most of that call's time)."""
    x, y, z = v[:, 0], v[:, 1], v[:, 2]
    return float(np.sqrt(np.max(x * x + y * y + z * z)))


#: Temporal scalings tried, in order (the rollouts of each are cached by the piece source).
STRETCHES = (1.0, 1.25, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0)


def piece_shift(source: QuadPieceSource, overlap: float, stretch: float) -> int:
    """Samples from one piece's start to the next's: ``overlap`` of a piece's duration at ``stretch``."""
    return round(overlap * stretch * source.duration / source.dt)


def build_quad_maneuver(
    source: QuadPieceSource,
    waypoints: FloatArray,
    *,
    overlap: float = 0.6,
    speed_limit: float = 1.0,
    accel_limit: float = 1.5,
) -> QuadManeuver:
    """Superpose library pieces along ``waypoints`` (K, 3), from rest to rest; see the module docstring.

    Parameters
    ----------
    source : QuadPieceSource
        Its ``dt`` is the maneuver's step.
    waypoints : ndarray, shape (K, 3)
        Start first, goal last (e.g. an OMPL route).
    overlap : float
        In (0, 1]: the next piece starts this fraction of a piece's duration after the previous one.
    speed_limit, accel_limit : float
        m/s, m/s^2.

    Returns
    -------
    QuadManeuver

    Raises
    ------
    ValidationError
        If no stretch on the ladder keeps the limits.
    """
    overlap = check_range(overlap, "overlap", 0.0, 1.0)
    if overlap <= 0.0:
        raise ValidationError("overlap: expected a value in (0, 1]")
    check_positive(speed_limit, "speed_limit")
    check_positive(accel_limit, "accel_limit")
    start4, lo, hi = source.frame()
    wp = np.asarray(waypoints, dtype=np.float64)
    # each segment cut into the fewest equal pieces inside the box, all segments at once (segment s: its start
    # plus d_s k / n_s for k = 1..n_s, the same operations as segment by segment)
    seg_d = np.diff(wp, axis=0)
    n_cut = np.maximum(1, np.ceil(np.max(np.where(seg_d >= 0, seg_d / hi, seg_d / lo), axis=1) - 1e-9)).astype(np.intp)
    seg = np.repeat(np.arange(seg_d.shape[0]), n_cut)
    k_cut = np.arange(seg.size) - np.repeat(np.cumsum(n_cut) - n_cut, n_cut) + 1
    verts = np.concatenate([wp[:1], wp[:-1][seg] + seg_d[seg] * (k_cut / n_cut[seg])[:, None]])
    deltas = np.diff(verts, axis=0)
    keep = np.linalg.norm(deltas, axis=1) > 1e-9
    deltas, origins = deltas[keep], verts[:-1][keep]
    if deltas.shape[0] == 0:
        raise ValidationError("waypoints: expected a route with a positive length")
    names, alpha = source.weights_many(deltas)  # (P, n_prim)
    dt = source.dt
    n_pieces = deltas.shape[0]

    def superpose(stretch: float, orders: slice) -> tuple[FloatArray, int, int]:
        tab = source.by_order(stretch)[orders]  # (orders, n_prim, M * 3)
        m = tab.shape[2] // 3
        shift = piece_shift(source, overlap, stretch)
        n_total = shift * (n_pieces - 1) + m
        # overlap-add in blocks of ``shift`` samples: piece k's block j lands on block k + j of the sum, so block
        # b of the sum is sum_j alpha_{b - j} block_j: one product of the banded weights (P + q - 1, q n_prim)
        # with the rollouts' blocks stacked (source.banded: q n_prim, 3 shift), the sum laid out block by block
        band = source.banded(stretch, shift)[orders]  # (orders, q * n_prim, 3 * shift)
        n_prim = alpha.shape[1]
        q = band.shape[1] // n_prim
        weights = np.zeros((n_pieces + q - 1, q * n_prim))
        for j in range(q):
            weights[j : j + n_pieces, j * n_prim : (j + 1) * n_prim] = alpha
        out = np.matmul(weights, band).reshape(band.shape[0], -1, 3)[:, :n_total]
        if orders.start == 0:  # settled: a piece's displacement stays after it ends
            steps = np.zeros((n_total + 1, 3))
            np.add.at(steps, np.arange(n_pieces) * shift + m, np.matmul(alpha, tab[0, :, -3:]))  # pieces' ends
            out[0] += np.cumsum(steps, axis=0)[:n_total]
        return out, shift, m

    # The sum at stretch s is the sum at 1 slowed down s times (up to rounding of the shift): speed ~ 1/s,
    # acceleration ~ 1/s^2; the ladder is walked from one step below that estimate, each step checked exactly.
    fast, shift1, m1 = superpose(STRETCHES[0], slice(0, 5))  # all orders: often the answer
    v1 = max_norm(fast[1])
    a1 = max_norm(fast[2])
    guess = max(1.0, v1 / speed_limit, math.sqrt(a1 / accel_limit))
    first = max(0, int(np.searchsorted(STRETCHES, guess * (1 - 1e-9))) - 1)
    speed, accel = v1, a1
    for stretch in STRETCHES[first:]:
        if stretch == STRETCHES[0]:
            if v1 <= speed_limit and a1 <= accel_limit:
                out, shift, m = fast, shift1, m1
                break
            continue  # checked already
        full = stretch >= guess * (1 - 1e-9)  # expected to pass: all orders at once
        out, shift, m = superpose(stretch, slice(0, 5) if full else slice(1, 3))
        va = out[1:3] if full else out
        speed = max_norm(va[0])
        accel = max_norm(va[1])
        if speed <= speed_limit and accel <= accel_limit:
            if not full:
                out, shift, m = superpose(stretch, slice(0, 5))
            break
    else:
        raise ValidationError(f"speed_limit, accel_limit: no temporal scaling up to {STRETCHES[-1]:g} keeps "
                              f"{speed_limit:g} m/s and {accel_limit:g} m/s^2 (reached {speed:.3g} m/s, "
                              f"{accel:.3g} m/s^2)")
    n_total = out.shape[1]
    out[0] += wp[0]
    t = dt * np.arange(n_total, dtype=np.float64)
    parts = tuple(QuadPiece(names=names, alpha=alpha[k], delta=deltas[k], origin=origins[k],
                            t_start=k * shift * dt, t_end=k * shift * dt + (m - 1) * dt) for k in range(len(deltas)))
    return QuadManeuver(t=t, y=out[0], yd=out[1], ydd=out[2], yddd=out[3], ydddd=out[4], yaw=float(start4[3]),
                        parts=parts, stretch=stretch, overlap=overlap)
