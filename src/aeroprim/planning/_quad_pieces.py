"""Quadrotor pieces: library primitives synthesized to a displacement, in the world frame, cached (the warm library).

A quadrotor's translational dynamics do not change under translations, and under SE3Control it flies in any
direction without turning, so a library of primitives from one start to goals that surround it (e.g. the 8
corners of a box of displacements, :func:`store_planning_pieces`) serves every piece: piece ``k`` starts where
piece ``k - 1`` handed over and is the primitive synthesized (:func:`aeroprim.library.synthesize`, convex weights
of the stored primitives, eq. 25) for the goal ``library start + displacement``, rolled out from the handed-over
velocity and translated. Minimum-snap rest-to-rest maneuvers of one duration are linear in their displacement, so
a convex combination of the corners is the minimum-snap maneuver to the combined goal.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from aeroprim._checks import check_array, check_positive
from aeroprim._errors import ValidationError
from aeroprim.library import synthesize
from aeroprim.primitives import DMP, rollout_flat

__all__ = ["PLANNING_PIECES_START", "QuadPieceSource", "store_planning_pieces"]

FloatArray = NDArray[np.float64]

#: Start (x, y, z in m, yaw in rad) of the planning pieces :func:`store_planning_pieces` makes.
PLANNING_PIECES_START = (0.0, 0.0, 1.0, 0.0)


def store_planning_pieces(library: Any, *, reach: ArrayLike = (1.0, 1.0, 0.5), duration: float = 3.0,
                          n_basis: int = 30, prefix: str = "plan-piece") -> list[str]:
    """Store 8 minimum-snap primitives (RotorPy's MinSnap, imitated) to the corners of a box of displacements.

    Parameters
    ----------
    library : Library
        Open for writing.
    reach : array_like, shape (3,)
        Half-sides of the box (m): the corners are ``start + (+-rx, +-ry, +-rz)``.
    duration : float
        Of every primitive (s), so that they combine without temporal scaling.
    n_basis : int
    prefix : str
        Names are ``{prefix}-0`` ... ``{prefix}-7``.

    Returns
    -------
    list of str
        The names stored.
    """
    from aeroprim.sim import minsnap_primitives, store_quadrotor_primitives

    r = check_array(reach, "reach", shape=(3,))
    if np.any(r <= 0):
        raise ValidationError(f"reach: expected positive half-sides, got {r.tolist()}")
    start = np.asarray(PLANNING_PIECES_START)
    corners = np.array([[start[0] + sx * r[0], start[1] + sy * r[1], start[2] + sz * r[2], start[3]]
                        for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    fits = minsnap_primitives(start, corners, v_avg=1.0, n_basis=n_basis, duration=check_positive(duration,
                                                                                                    "duration"))
    names = [f"{prefix}-{i}" for i in range(len(fits))]
    store_quadrotor_primitives(library, fits, names)
    return names


@dataclass
class QuadPieceSource:
    """Convex weights of the library's quadrotor primitives for a displacement, and their rollouts, cached.

    When the primitives' goals are the 8 corners of a box of displacements (:func:`store_planning_pieces`), the
    weights are the trilinear ones (convex, exact: the combined goal is the target); otherwise
    :func:`aeroprim.library.synthesize` finds them. The primitives' exact flat rollouts (position to snap, with
    the start subtracted) are computed once per temporal scaling and combined with the weights: the rollout
    of a parallel combination of primitives from one start is the weighted sum of their rollouts.

    Parameters
    ----------
    library : Library
        Open, with ``quadrotor`` primitives over (x, y, z, yaw) from one start and of one duration whose goals
        surround the start.
    dt : float
        Sample step of the rollouts (s).
    """

    library: Any
    dt: float = 0.01
    system: str = "quadrotor"
    _frame: tuple[FloatArray, FloatArray, FloatArray] | None = field(default=None, repr=False)
    _names: tuple[str, ...] = field(default=(), repr=False)
    _dmps: tuple[DMP, ...] = field(default=(), repr=False)
    _signs: FloatArray | None = field(default=None, repr=False)
    _tables: dict[float, FloatArray] = field(default_factory=dict, repr=False)
    _by_order: dict[float, FloatArray] = field(default_factory=dict, repr=False)
    _banded: dict[tuple[float, int], FloatArray] = field(default_factory=dict, repr=False)
    syntheses: int = 0

    def frame(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``(start, low, high)``: the primitives' common start (4,) and their displacements' box (3,), (3,)."""
        if self._frame is None:
            recs = [r for r in self.library.list(system=self.system) if r.dmp.n_dims == 4]
            if not recs:
                raise ValidationError(f"library: no 4-dimensional (x, y, z, yaw) {self.system!r} primitives in "
                                      f"{self.library.path}; store planning pieces with "
                                      "aeroprim.planning.store_planning_pieces(library)")
            dmps = [r.dmp for r in recs]
            starts = np.array([d.start for d in dmps])
            goals = np.array([d.goal for d in dmps])
            if np.ptp(starts, axis=0).max() > 1e-6 or np.ptp([d.duration for d in dmps]) > 1e-9:
                raise ValidationError("library: the quadrotor primitives must share one start and one duration "
                                      "to serve as planning pieces")
            d = goals[:, :3] - starts[0, :3]
            lo, hi = d.min(axis=0), d.max(axis=0)
            if np.any(lo >= 0) or np.any(hi <= 0):
                raise ValidationError(f"library: the quadrotor goals must surround their start in x, y and z to "
                                      f"make pieces in every direction; displacements span {lo.round(3).tolist()} "
                                      f"to {hi.round(3).tolist()} m")
            self._names = tuple(r.name for r in recs)
            self._dmps = tuple(dmps)
            signs = np.where(np.isclose(d, hi, atol=1e-9), 1.0, np.where(np.isclose(d, lo, atol=1e-9), -1.0, 0.0))
            box = len(recs) == 8 and not np.any(signs == 0) and len({tuple(s) for s in signs}) == 8
            self._signs = signs if box else None
            self._frame = (starts[0].copy(), lo, hi)
        return self._frame

    @property
    def duration(self) -> float:
        """The primitives' duration (s)."""
        self.frame()
        return float(self._dmps[0].duration)

    def weights(self, delta: FloatArray) -> tuple[tuple[str, ...], FloatArray]:
        """``(names, alpha)``: every stored primitive's convex weight for the displacement ``delta`` (3,)."""
        start, lo, hi = self.frame()
        if self._signs is not None:
            u = np.clip((np.asarray(delta, dtype=np.float64) - lo) / (hi - lo), 0.0, 1.0)  # (3,) in the box
            alpha = np.prod(np.where(self._signs > 0, u, 1.0 - u), axis=1)
            return self._names, alpha
        goal = start.copy()
        goal[:3] += delta
        res = synthesize(self.library, goal, system=self.system, dims=(0, 1, 2), rollout=False)
        self.syntheses += 1
        alpha = np.zeros(len(self._names))
        for name, a in zip(res.names, res.alpha, strict=True):
            alpha[self._names.index(name)] = a
        return self._names, alpha

    def weights_many(self, deltas: FloatArray) -> tuple[tuple[str, ...], FloatArray]:
        """``(names, alpha)`` for displacements (P, 3): alpha (P, n_primitives), as :meth:`weights` row by row."""
        _, lo, hi = self.frame()
        d = np.asarray(deltas, dtype=np.float64).reshape(-1, 3)
        if self._signs is None:
            return self._names, np.stack([self.weights(row)[1] for row in d]) if d.shape[0] else np.zeros(
                (0, len(self._names)))
        u = np.clip((d - lo) / (hi - lo), 0.0, 1.0)[:, None, :]  # (P, 1, 3)
        return self._names, np.prod(np.where(self._signs > 0, u, 1.0 - u), axis=2)

    def inside(self, delta: FloatArray) -> bool:
        """Whether the displacement is inside the library's box (reached without extrapolation)."""
        _, lo, hi = self.frame()
        return bool(np.all(delta >= lo - 1e-12) and np.all(delta <= hi + 1e-12))

    def tables(self, stretch: float) -> FloatArray:
        """Flat rollouts of every primitive at ``stretch`` times its duration, to 1.5 of it, start subtracted.

        Returns
        -------
        ndarray, shape (n_primitives, 5, N, 3)
            Position (m) to snap of (x, y, z), on the grid ``dt``.
        """
        key = round(float(stretch), 6)
        hit = self._tables.get(key)
        if hit is None:
            start, _, _ = self.frame()
            tau = key * self.duration
            rows = []
            for dmp in self._dmps:
                f = rollout_flat(dmp, self.dt, t_end=1.5 * tau, duration=tau)
                rows.append(np.stack([f.y[:, :3] - start[:3], f.yd[:, :3], f.ydd[:, :3], f.yddd[:, :3],
                                      f.ydddd[:, :3]]))
            hit = np.stack(rows)
            self._tables[key] = hit
        return hit

    def by_order(self, stretch: float) -> FloatArray:
        """:meth:`tables` laid out for a matrix product with the weights, cached.

        Returns
        -------
        ndarray, shape (5, n_primitives, N * 3)
            C-contiguous: ``by_order(s)[o, i]`` is primitive ``i``'s derivative ``o``, flattened.
        """
        key = round(float(stretch), 6)
        hit = self._by_order.get(key)
        if hit is None:
            tab = self.tables(stretch)
            hit = np.ascontiguousarray(tab.transpose(1, 0, 2, 3)).reshape(5, tab.shape[0], -1)
            self._by_order[key] = hit
        return hit

    def banded(self, stretch: float, shift: int) -> FloatArray:
        """:meth:`by_order` cut into blocks of ``shift`` samples stacked along the primitives' axis, for the
        overlap-add of pieces ``shift`` samples apart as one matrix product (:func:`build_quad_maneuver`), cached.

        Returns
        -------
        ndarray, shape (5, q * n_primitives, 3 * shift)
            ``q = ceil(N / shift)``; row ``j * n_primitives + i`` is block ``j`` of primitive ``i`` (zeros past
            its end): ``banded(s, shift)[o, j * n + i, c] = by_order(s)[o, i, 3 * shift * j + c]``.
        """
        key = (round(float(stretch), 6), int(shift))
        hit = self._banded.get(key)
        if hit is None:
            tab = self.by_order(stretch)
            n_ord, n_prim, width = tab.shape
            w = 3 * key[1]
            q = -(-width // w)
            padded = np.zeros((n_ord, n_prim, q * w))
            padded[:, :, :width] = tab
            hit = np.ascontiguousarray(padded.reshape(n_ord, n_prim, q, w).transpose(0, 2, 1, 3)).reshape(
                n_ord, q * n_prim, w)
            hit.flags.writeable = False
            self._banded[key] = hit
        return hit
