"""A convex combination of primitives as a RotorPy trajectory, evaluated only when ``update(t)`` asks (exact).

Rolled out from the combined start, the parallel combination of primitives with weights alpha is the
alpha-weighted sum of their own rollouts, with every derivative (the transformation system is linear in goal,
start and weights; :func:`~aeroprim.primitives.combine_parallel`). A :class:`LazyManeuver` keeps the parts'
exact flat outputs on the simulator's grid (:func:`flat_table`, position to snap, computed once per part and
shared by every maneuver that uses it) and sums only the row RotorPy asks for. A goal change of the combination
(``combined.with_(goal=g)``) is, for the spatially scaled DMP, the motion from the start scaled per dimension
by ``(g - y0) / (g_comb - y0)`` (:func:`goal_change_scale`); where that does not hold (an amplitude too small
to scale by, temporal retiming) the maneuver is the exact primitive (:meth:`LazyManeuver.dmp` through
:class:`~aeroprim.sim.PrimitiveTrajectory`), still built only when first asked.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from aeroprim._errors import ValidationError
from aeroprim.primitives import DMP, rollout_flat

__all__ = ["LazyManeuver", "flat_table", "goal_change_scale"]

FloatArray = NDArray[np.float64]
_KEYS = ("x", "x_dot", "x_ddot", "x_dddot", "x_ddddot")


@functools.cache
def _columns(state_names: tuple[str, ...]) -> tuple[Any, int | None]:
    """x, y, z (a slice when they are adjacent) and yaw columns of a primitive's dimensions."""
    from aeroprim.sim._trajectory import position_yaw_indices

    pos, yaw_idx = position_yaw_indices(state_names)
    p0 = pos[0]
    return (slice(p0, p0 + 3) if pos == [p0, p0 + 1, p0 + 2] else pos), yaw_idx  # the list is never changed


def flat_table(dmp: DMP, dt: float, t_end: float) -> FloatArray:
    """The primitive's exact flat outputs on ``dt * arange(...)`` up to ``t_end`` (read-only).

    Parameters
    ----------
    dmp : DMP
    dt : float
        Step of the grid, s.
    t_end : float
        Last time of the grid, s.

    Returns
    -------
    ndarray, shape (n_steps, 5, n_dims)
        Position, velocity, acceleration, jerk and snap (:func:`~aeroprim.primitives.rollout_flat`).
    """
    f = rollout_flat(dmp, dt, t_end=t_end)
    out = np.ascontiguousarray(np.stack([f.y, f.yd, f.ydd, f.yddd, f.ydddd], axis=1))
    out.setflags(write=False)
    return out


def goal_change_scale(start: FloatArray, combined_goal: FloatArray, demo_range: FloatArray, goal: FloatArray, *,
                      spatial_scaling: bool, min_amplitude_ratio: float) -> FloatArray | None:
    """Per dimension, the factor by which ``combined.with_(goal=goal)`` scales the motion from the start.

    Parameters
    ----------
    start, combined_goal : ndarray, shape (D,)
        The combination's (alpha-weighted) start and goal.
    demo_range : ndarray, shape (D,)
        The alpha-weighted demonstration ranges of the parts.
    goal : ndarray, shape (D,)
        Where the maneuver is sent.
    spatial_scaling : bool
    min_amplitude_ratio : float
        The parts' :class:`~aeroprim.primitives.DMPParams`.

    Returns
    -------
    ndarray, shape (D,), or None
        1 where the goal does not move (to rounding); None where a goal change is not a scaling (the exact
        primitive must be rolled out).
    """
    g, gc, y0, dr = goal.tolist(), combined_goal.tolist(), start.tolist(), demo_range.tolist()  # a few dims:
    tol = 1e-9 * max(1.0, *(abs(v) for v in g))  # scalar arithmetic is faster than array calls here
    out = []
    for gi, ci, si, ri in zip(g, gc, y0, dr, strict=True):
        if abs(gi - ci) <= tol:
            out.append(1.0)
            continue
        amp = ci - si
        if not (spatial_scaling and abs(amp) >= min_amplitude_ratio * max(ri, abs(amp)) and abs(amp) > 1e-12):
            return None
        out.append((gi - si) / amp)
    return np.array(out)


class LazyManeuver:
    """A synthesized maneuver as a RotorPy trajectory (duck-typed: ``update(t) -> dict``), exact.

    Parameters
    ----------
    parts : sequence of DMP
        The primitives combined (same duration and basis).
    alpha : ndarray, shape (k,)
        Their weights (> 0, summing to 1).
    goal : ndarray, shape (D,)
        Where the maneuver goes.
    dt : float
        The simulator's step, s: ``update(t)`` at ``t = i dt`` is one weighted sum of table rows.
    tables : sequence of ndarray, shape (n_steps, 5, D), or a callable returning them, optional
        The parts' :func:`flat_table` on ``dt`` up to ``1.25 x`` their duration (a callable is asked on the first
        update); without them (or when the goal change is not a scaling) the maneuver is the exact primitive,
        rolled out when first asked.
    exact : callable, optional
        Makes the primitive this maneuver flies (default ``combine_parallel(parts, alpha).with_(goal=goal)``).
    yaw : float
        Heading of a primitive without a yaw dimension, rad.
    pos_idx, yaw_idx : optional
        Columns of x, y, z (a slice or 3 indices) and of the yaw (None: none) in the parts' dimensions
        (default from their state names, :func:`~aeroprim.sim.position_yaw_indices`).
    info : ndarray, shape (k, 3, D), optional
        The parts' starts, goals and demonstration ranges, when the caller keeps them (else read from the parts).

    Attributes
    ----------
    alpha : ndarray, shape (k,)
    indices : ndarray of int, shape (k,)
        Which primitives of the source were combined (set by the source; else ``arange(k)``).
    goal : ndarray, shape (D,)
    t_end : float
        s; after it the goal at rest.

    Notes
    -----
    Making one costs nothing but bookkeeping: the combination's start and goal change, and the parts' tables,
    are looked at on the first ``update(t)`` (or :attr:`lazy`, :meth:`table`).
    """

    def __init__(self, parts: Sequence[DMP], alpha: FloatArray, goal: FloatArray, dt: float, *,
                 tables: Sequence[FloatArray] | Callable[[], Sequence[FloatArray]] | None = None,
                 exact: Callable[[], DMP] | None = None, yaw: float = 0.0, pos_idx: Any = None,
                 yaw_idx: int | None = None, info: FloatArray | None = None) -> None:
        self.parts, self.alpha, self.goal, self.dt = parts, alpha, goal, dt
        first = parts[0]
        if pos_idx is None:
            pos_idx, yaw_idx = _columns(first.state_names)
        self._pos, self._yaw_idx, self._yaw = pos_idx, yaw_idx, float(yaw)
        self.t_end = 1.25 * first.duration
        self._make, self._source, self._info = exact, tables, info
        self._exact: Any = None
        self._tables: tuple[FloatArray, ...] | None = None
        self._stack: FloatArray | None = None
        self._start: FloatArray | None = None
        self._scale: FloatArray | None = None
        self._ready = False

    @property
    def indices(self) -> NDArray[np.intp]:
        """Which primitives of the source were combined (``arange(k)`` unless the source says)."""
        got = getattr(self, "_indices", None)
        return np.arange(self.alpha.size) if got is None else got

    @indices.setter
    def indices(self, value: NDArray[np.intp]) -> None:
        self._indices = value

    def _prepare(self) -> None:
        """The combination's start and goal change, and the parts' tables (once)."""
        self._ready = True
        if self._source is None:
            return
        info = self._info
        if info is None:
            info = np.stack([np.stack([np.asarray(d.start), np.asarray(d.goal), np.asarray(d.demo_range)])
                             for d in self.parts])
        k = self.alpha.size
        start, goal, demo_range = (self.alpha @ np.asarray(info).reshape(k, -1)).reshape(3, -1)
        p = self.parts[0].params
        scale = goal_change_scale(start, goal, demo_range, self.goal, spatial_scaling=p.spatial_scaling,
                                  min_amplitude_ratio=p.min_amplitude_ratio)
        if scale is None:
            return
        src = self._source
        self._tables = tuple(src() if callable(src) else src)
        self._start, self._scale = start, scale

    @property
    def lazy(self) -> bool:
        """Whether ``update(t)`` sums the parts' tables (else the exact primitive answers)."""
        if not self._ready:
            self._prepare()
        return self._tables is not None

    def dmp(self) -> DMP:
        """The primitive this maneuver flies: ``combine_parallel`` of the parts, sent to the goal."""
        if self._make is not None:
            return self._make()
        from aeroprim.primitives import combine_parallel

        return combine_parallel(self.parts, self.alpha).with_(goal=np.asarray(self.goal))

    def _trajectory(self) -> Any:
        if self._exact is None:
            from aeroprim.sim._trajectory import PrimitiveTrajectory

            self._exact = PrimitiveTrajectory(self.dmp(), self.dt, yaw=self._yaw)
        return self._exact

    def _rows(self) -> FloatArray:
        """(n_steps, k, 5 D): the parts' tables side by side (built on the first update)."""
        if self._stack is None:
            assert self._tables is not None
            n, five, d = self._tables[0].shape
            self._stack = np.stack(self._tables, axis=1).reshape(n, len(self._tables), five * d)
        return self._stack

    def _scaled(self, rows: FloatArray) -> FloatArray:
        """Weighted sum of part rows (..., 5, D) -> the maneuver's, goal change applied."""
        assert self._start is not None and self._scale is not None
        rows[..., 0, :] -= self._start
        rows *= self._scale
        rows[..., 0, :] += self._start
        return rows

    def update(self, t: float) -> dict[str, Any]:
        """RotorPy's flat outputs at ``t`` (s): arrays (3,) and floats (world ENU, m, rad)."""
        if not self._ready:
            self._prepare()
        if self._tables is None:
            return dict(self._trajectory().update(t))
        t = float(t)
        if t != t:
            raise ValidationError("t: expected a time, got nan")
        if not t <= self.t_end + 1e-9 * max(1.0, self.t_end):  # the clock's rounding at the end: still the table
            g, z = self.goal, np.zeros(3)
            return {"x": np.array(g[self._pos], dtype=np.float64), "x_dot": z, "x_ddot": z.copy(),
                    "x_dddot": z.copy(), "x_ddddot": z.copy(), "yaw": self._yaw_at(g), "yaw_dot": 0.0,
                    "yaw_ddot": 0.0}
        t = max(t, 0.0)
        i = round(t / self.dt)
        stack = self._rows()
        if not (i < stack.shape[0] and abs(t - i * self.dt) <= 1e-9 * max(1.0, t)):
            return dict(self._trajectory().update(t))
        rows = self._scaled((self.alpha @ stack[i]).reshape(5, -1))
        p = self._pos
        out: dict[str, Any] = {key: rows[j, p] for j, key in enumerate(_KEYS)}
        k = self._yaw_idx
        if k is None:
            out |= {"yaw": self._yaw, "yaw_dot": 0.0, "yaw_ddot": 0.0}
        else:
            out |= {"yaw": float(rows[0, k]), "yaw_dot": float(rows[1, k]), "yaw_ddot": float(rows[2, k])}
        return out

    def _yaw_at(self, g: FloatArray) -> float:
        return self._yaw if self._yaw_idx is None else float(g[self._yaw_idx])

    def columns(self) -> tuple[FloatArray, dict[str, FloatArray]]:
        """The whole maneuver as RotorPy's flat outputs on its grid: ``(t (n,), {"x": (n, 3), ..., "yaw": (n,)})``
        (the keys of :meth:`update`)."""
        t, flat = self.table()
        p, k = self._pos, self._yaw_idx
        cols = {key: flat[:, j, p] for j, key in enumerate(_KEYS)}
        if k is None:
            cols |= {"yaw": np.full(t.size, self._yaw), "yaw_dot": np.zeros(t.size), "yaw_ddot": np.zeros(t.size)}
        else:
            cols |= {"yaw": flat[:, 0, k], "yaw_dot": flat[:, 1, k], "yaw_ddot": flat[:, 2, k]}
        return t, cols

    def table(self) -> tuple[FloatArray, FloatArray]:
        """The whole maneuver on its grid: ``(t (n,), flat (n, 5, D))`` (position to snap), as flown.

        Returns
        -------
        t : ndarray, shape (n_steps,)
        flat : ndarray, shape (n_steps, 5, D)
        """
        if not self._ready:
            self._prepare()
        if self._tables is None:
            f = self._trajectory().rollout
            return np.asarray(f.t), np.stack([f.y, f.yd, f.ydd, f.yddd, f.ydddd], axis=1)
        stack = self._rows()
        n = stack.shape[0]
        flat = self._scaled(np.einsum("k,nkj->nj", self.alpha, stack).reshape(n, 5, -1))
        return np.arange(n, dtype=np.float64) * self.dt, flat
