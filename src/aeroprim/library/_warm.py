"""What a warm library keeps for synthesis: decoded primitives, their exact flat outputs, and per simplex what
a maneuver needs, per library state.

:func:`aeroprim.library.synthesize` reads a few stored primitives per request. Decoding them from SQLite costs
far more than the convex weights themselves, and so does rolling a combination out with jerk and snap. A
:class:`WarmParts` is attached to the library's :class:`~aeroprim.library._queries.GoalTable` (rebuilt only
when the database changes, so nothing here can go stale) and keeps, for the rows synthesis has used, the
decoded :class:`~aeroprim.primitives.DMP` and its flat table on the simulator's grid
(:func:`aeroprim.sim.flat_table`): a new maneuver is then one small solve for the weights and one weighted sum
of table rows per ``update(t)`` (:class:`aeroprim.sim.LazyManeuver`).

Within one Delaunay simplex of the goals the weights are affine in the goal, and everything else a maneuver
needs does not depend on the goal: the simplex's rows, names, revisions, primitives, goals and their starts,
goals and ranges. :meth:`WarmParts.simplex` keeps that per simplex (:class:`SimplexParts`), so a request that
falls in a simplex met before costs the coordinates and a few reorderings.

The caches are :class:`aeroprim._lru.ByteLRU` (least recently used out first, bounded in entries and bytes), so
a large library queried all over does not fill the memory.
"""

from __future__ import annotations

import weakref
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from aeroprim._lru import ByteLRU
from aeroprim.library._queries import GoalTable
from aeroprim.primitives import DMP

if TYPE_CHECKING:
    from aeroprim._barycentric import Barycentric
    from aeroprim.library._goal_index import GoalGroup
    from aeroprim.library._library import Library

__all__ = ["Ordered", "SimplexParts", "WarmParts", "warm_parts"]

FloatArray = NDArray[np.float64]

#: Decoded primitives kept per library state (a few kB each).
MAX_PRIMITIVES = 4096
MAX_PRIMITIVE_BYTES = 64 * 2**20
#: Flat tables kept per library state (n_steps x 5 x n_dims floats: ~60 kB for 3.75 s at 100 Hz in 4-D).
MAX_TABLES = 512
MAX_TABLE_BYTES = 256 * 2**20
#: Simplices kept per library state (a few hundred bytes each, besides the primitives they share).
MAX_SIMPLICES = 8192


def _dmp_bytes(d: DMP) -> int:
    return int(np.asarray(d.weights).nbytes) + 512


@dataclass(frozen=True, eq=False)
class SimplexParts:
    """What a maneuver from one simplex needs that does not depend on the goal.

    Attributes
    ----------
    rows : list of int, length k
        The simplex's rows of the goal table (its vertices' order).
    names : tuple of str
    revisions : tuple of int
    dmps : tuple of DMP
    goals : ndarray, shape (k, n_dims)
        The rows' goals (all dimensions).
    info : ndarray, shape (k, 3, n_dims)
        The primitives' starts, goals and demonstration ranges.
    same_duration : bool
        Whether the primitives share their duration (else the combination retimes them).
    """

    rows: list[int]
    names: tuple[str, ...]
    revisions: tuple[int, ...]
    dmps: tuple[DMP, ...]
    goals: FloatArray
    info: FloatArray
    same_duration: bool
    _orders: dict[tuple[int, ...], Ordered] = field(default_factory=dict, repr=False)

    def ordered(self, order: tuple[int, ...]) -> Ordered:
        """The vertices ``order`` (positions in :attr:`rows`, e.g. by decreasing weight), arrays in that order."""
        hit = self._orders.get(order)
        if hit is None:
            idx = list(order)
            goals, info = self.goals[idx], self.info[idx]
            goals.setflags(write=False)
            info.setflags(write=False)
            hit = self._orders[order] = Ordered(
                rows=np.array([self.rows[i] for i in idx], dtype=np.intp), names=tuple(self.names[i] for i in idx),
                revisions=tuple(self.revisions[i] for i in idx), dmps=tuple(self.dmps[i] for i in idx),
                goals=goals, info=info)
        return hit


@dataclass(frozen=True, eq=False)
class Ordered:
    """Some vertices of a :class:`SimplexParts` in one order: what a result carries."""

    rows: NDArray[np.intp]
    names: tuple[str, ...]
    revisions: tuple[int, ...]
    dmps: tuple[DMP, ...]
    goals: FloatArray
    info: FloatArray


class WarmParts:
    """Decoded primitives, flat tables and simplices of one library state, by row of its goal table."""

    def __init__(self, table: GoalTable) -> None:
        self._table = weakref.ref(table)
        self._names, self._revisions = table.names, table.revisions
        #: the revisions as Python ints (what a result carries)
        self.revisions: list[int] = table.revisions.tolist()
        n, d = table.goals.shape
        #: per row, the decoded primitive's start, goal and demonstration range (NaN until decoded)
        self.info = np.full((n, 3, d), np.nan)
        self._dmps: ByteLRU[DMP] = ByteLRU(MAX_PRIMITIVE_BYTES, MAX_PRIMITIVES, _dmp_bytes)
        self._tables: ByteLRU[FloatArray] = ByteLRU(MAX_TABLE_BYTES, MAX_TABLES, lambda t: int(t.nbytes))
        #: per ``(system, n_dims, method)``, what synthesis with the default options prepared (or False)
        self.plans: dict[tuple[str, int, str], object] = {}
        self._simplices: ByteLRU[SimplexParts] = ByteLRU(MAX_PRIMITIVE_BYTES, MAX_SIMPLICES,
                                                         lambda p: int(p.goals.nbytes + p.info.nbytes) + 256)

    def _decode(self, library: Library, r: int) -> DMP:
        d = library.get(self._names[r], int(self._revisions[r])).dmp
        self.info[r] = (d.start, d.goal, d.demo_range)
        return d

    def dmps(self, library: Library, rows: list[int]) -> list[DMP]:
        """The stored primitives of ``rows`` (decoded once; the library must be open for the first read)."""
        get = self._dmps.get
        return [get(r, lambda r=r: self._decode(library, r)) for r in rows]  # type: ignore[misc]

    def simplex(self, library: Library, group: GoalGroup, tri: Barycentric, s: int) -> SimplexParts:
        """The :class:`SimplexParts` of simplex ``s`` of ``group``'s triangulation ``tri``."""
        return self._simplices.get((group, s), lambda: self._simplex(library, group, tri.simplices[s]))

    def _simplex(self, library: Library, group: GoalGroup, positions: NDArray[np.intp]) -> SimplexParts:
        table = self._table()
        assert table is not None  # alive: it is what found this WarmParts
        rows = group.rows[positions].tolist()
        dmps = tuple(self.dmps(library, rows))
        goals, info = table.goals[rows], self.info[rows]
        goals.setflags(write=False)
        info.setflags(write=False)
        return SimplexParts(rows=rows, names=tuple(self._names[r] for r in rows),
                            revisions=tuple(self.revisions[r] for r in rows), dmps=dmps, goals=goals, info=info,
                            same_duration=all(d.duration == dmps[0].duration for d in dmps))

    def tables(self, rows: NDArray[np.intp], dmps: Sequence[DMP], dt: float) -> list[FloatArray]:
        """Flat tables (n_steps, 5, D) of ``rows`` on ``dt`` up to 1.25 x each duration (rolled out once)."""
        from aeroprim.sim import flat_table

        get, dt = self._tables.get, float(dt)
        return [get((r, dt), lambda d=d: flat_table(d, dt, 1.25 * d.duration))  # type: ignore[misc]
                for r, d in zip(rows.tolist(), dmps, strict=True)]


_WARM: weakref.WeakKeyDictionary[GoalTable, WarmParts] = weakref.WeakKeyDictionary()


def warm_parts(table: GoalTable) -> WarmParts:
    """The :class:`WarmParts` of ``table`` (created on first use, alive as long as the table)."""
    hit = _WARM.get(table)
    if hit is None:
        hit = _WARM[table] = WarmParts(table)
    return hit
