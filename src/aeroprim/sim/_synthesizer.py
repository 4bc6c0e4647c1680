"""New quadrotor maneuvers to new goals in microseconds: convex weights and a lazy, exact maneuver.

A :class:`QuadrotorSynthesizer` holds a library's primitives that share a start and a duration (e.g. the
minimum-snap library of :func:`~aeroprim.sim.minsnap_primitives`) with their exact flat outputs on the
simulator's grid, and the Delaunay triangulation of their goals over x, y, z. A new goal costs one small solve
(the barycentric weights alpha of the simplex holding it) and returns a :class:`LazyManeuver`: nothing is
rolled out. Its ``update(t)`` is the alpha-weighted sum of the primitives' flat outputs at ``t`` (exact: the
combination's rollout from the shared start *is* that sum, see :func:`~aeroprim.primitives.combine_parallel`),
with the dimensions outside the hull (the yaw) sent to their goal by the DMP's goal change, which scales the
motion from the start by ``(g - y0) / (g_comb - y0)`` (exact for the spatially scaled formulation). The
maneuver is the same as :meth:`LazyManeuver.dmp` (``combine_parallel(...).with_(goal=g)``) flown through
:class:`~aeroprim.sim.PrimitiveTrajectory`; the tests check it to rounding.

The weights are the barycentric coordinates of the goal's Delaunay simplex (:class:`aeroprim.library.Barycentric`,
the one weighting, as :func:`aeroprim.library.synthesize`'s default for the quadrotor: the same primitives in the
same order give the same weights, bit for bit).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from aeroprim._barycentric import Barycentric, clamped
from aeroprim._checks import check_array, check_positive
from aeroprim._errors import IncompatibleError, ValidationError
from aeroprim.primitives import DMP
from aeroprim.sim._lazy import LazyManeuver, flat_table
from aeroprim.sim._trajectory import position_yaw_indices

__all__ = ["QuadrotorSynthesizer"]

FloatArray = NDArray[np.float64]


class QuadrotorSynthesizer:
    """Primitives sharing a start and a duration, ready to make maneuvers to goals inside their goals' hull.

    Parameters
    ----------
    dmps : sequence of DMP
        Over x, y, z, yaw (:data:`~aeroprim.sim.QUADROTOR_STATE_NAMES`); the same start, duration and basis.
    dt : float
        The simulator's step, s: ``update(t)`` answers at ``t = k dt`` from the tables, elsewhere exactly.
    """

    def __init__(self, dmps: Sequence[DMP], dt: float = 0.01) -> None:
        if len(dmps) < 4:
            raise ValidationError(f"dmps: expected at least 4 primitives (a 3-D hull), got {len(dmps)}")
        self.dmps = tuple(dmps)
        self.dt = check_positive(dt, "dt")
        first = self.dmps[0]
        for d in self.dmps:
            if d.duration != first.duration or not np.allclose(d.start, first.start, rtol=0, atol=1e-9) \
                    or d.n_dims != 4:
                raise IncompatibleError("dmps: expected 4-D primitives sharing one start and one duration")
        pos, yaw = position_yaw_indices(first.state_names)
        self.pos_idx = slice(pos[0], pos[0] + 3) if pos == list(range(pos[0], pos[0] + 3)) else pos
        if yaw is None:
            raise IncompatibleError("dmps: expected a yaw dimension")
        self.yaw_idx = yaw
        self.starts = np.stack([np.asarray(d.start, dtype=np.float64) for d in self.dmps])
        self.goals = np.stack([np.asarray(d.goal, dtype=np.float64) for d in self.dmps])
        self.demo_ranges = np.stack([np.asarray(d.demo_range, dtype=np.float64) for d in self.dmps])
        self.min_amplitude_ratio = float(first.params.min_amplitude_ratio)
        self.spatial_scaling = bool(first.params.spatial_scaling)
        self.t_end = 1.25 * float(first.duration)
        # (P, N, 5, 4): position, velocity, acceleration, jerk, snap of every primitive on the grid
        self.tables = np.stack([flat_table(d, self.dt, self.t_end) for d in self.dmps])
        tri = Barycentric.build(self.goals[:, self.pos_idx])  # the one barycentric weighting, as the library's
        if tri is None:
            raise ValidationError("dmps: expected goals whose positions span 3-D (a hull to synthesize inside)")
        self._tri = tri
        simp = tri.simplices  # per simplex, what a maneuver needs of its 4 primitives (basic indexing later)
        self._s_info = np.stack([self.starts[simp], self.goals[simp], self.demo_ranges[simp]], axis=2)  # (S, 4, 3, 4)
        self._s_parts = [(tuple(self.dmps[i] for i in v), [self.tables[i] for i in v]) for v in simp.tolist()]

    @classmethod
    def from_library(cls, library: Any, names: Sequence[str] | None = None, *, dt: float = 0.01
                     ) -> QuadrotorSynthesizer:
        """The library's quadrotor primitives (``names``, default all of system ``"quadrotor"``)."""
        chosen = names if names is not None else [r.name for r in library.list(system="quadrotor")]
        return cls([library.get(n).dmp for n in chosen], dt)

    def maneuver(self, goal: ArrayLike) -> LazyManeuver:
        """A maneuver to ``goal`` = x, y, z (m), yaw (rad); x, y, z inside the hull of the goals.

        Raises
        ------
        ValidationError
            When the goal's position lies outside the hull.
        """
        g = np.asarray(goal, dtype=np.float64)
        if g.shape != (4,):
            g = check_array(goal, "goal", shape=(4,))
        gl = g.tolist()
        if not all(map(math.isfinite, gl)):
            g = check_array(goal, "goal", shape=(4,))  # says which value is not finite
        g = g.copy()  # the caller's array may change after
        pos = self.pos_idx
        p = gl[pos] if type(pos) is slice else [gl[i] for i in pos]
        s, row, low = self._tri.find(p)
        if not low >= -1e-9:
            raise ValidationError(f"goal: position {p} m is outside the hull of the primitives' goals")
        w = clamped(row, low)
        total = math.fsum(w)
        alpha = np.array(w if abs(total - 1.0) <= 1e-15 else [v / total for v in w])
        parts, tables = self._s_parts[s]
        m = LazyManeuver(parts, alpha, g, self.dt, tables=tables, pos_idx=pos, yaw_idx=self.yaw_idx,
                         info=self._s_info[s])
        m.indices = self._tri.simplices[s]
        return m
