"""What a warm library keeps for synthesis: decoded primitives and their exact flat outputs, per library state.

:func:`aeroprim.library.synthesize` reads a few stored primitives per request. Decoding them from SQLite costs
far more than the convex weights themselves, and so does rolling a combination out with jerk and snap. A
:class:`WarmParts` is attached to the library's :class:`~aeroprim.library._queries.GoalTable` (rebuilt only
when the database changes, so nothing here can go stale) and keeps, for the rows synthesis has used, the
decoded :class:`~aeroprim.primitives.DMP` and its flat table on the simulator's grid
(:func:`aeroprim.sim.flat_table`): a new maneuver is then one small solve for the weights and one weighted sum
of table rows per ``update(t)`` (:class:`aeroprim.sim.LazyManeuver`). Both caches are bounded (least recently
used out first), so a large library queried all over does not fill the memory.
"""

from __future__ import annotations

import weakref
from collections import OrderedDict
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from aeroprim.library._queries import GoalTable
from aeroprim.primitives import DMP

if TYPE_CHECKING:
    from aeroprim.library._library import Library

__all__ = ["WarmParts", "warm_parts"]

FloatArray = NDArray[np.float64]

#: Decoded primitives kept per library state (a few kB each).
MAX_PRIMITIVES = 4096
#: Flat tables kept per library state (n_steps x 5 x n_dims floats: ~60 kB for 3.75 s at 100 Hz in 4-D).
MAX_TABLES = 512


class WarmParts:
    """Decoded primitives and flat tables of one library state, by row of its goal table."""

    def __init__(self, table: GoalTable) -> None:
        self._names, self._revisions = table.names, table.revisions
        #: the revisions as Python ints (what a result carries)
        self.revisions: list[int] = table.revisions.tolist()
        self._dmps: OrderedDict[int, DMP] = OrderedDict()
        n, d = table.goals.shape
        #: per row, the decoded primitive's start, goal and demonstration range (NaN until decoded)
        self.info = np.full((n, 3, d), np.nan)
        self._tables: OrderedDict[tuple[int, float], FloatArray] = OrderedDict()

    def dmps(self, library: Library, rows: list[int]) -> list[DMP]:
        """The stored primitives of ``rows`` (decoded once; the library must be open for the first read)."""
        out = []
        for r in rows:
            d = self._dmps.get(r)
            if d is None:
                d = library.get(self._names[r], int(self._revisions[r])).dmp
                self._dmps[r] = d
                self.info[r] = (d.start, d.goal, d.demo_range)
                if len(self._dmps) > MAX_PRIMITIVES:
                    self._dmps.popitem(last=False)
            else:
                self._dmps.move_to_end(r)
            out.append(d)
        return out

    def tables(self, rows: NDArray[np.intp], dmps: Sequence[DMP], dt: float) -> list[FloatArray]:
        """Flat tables (n_steps, 5, D) of ``rows`` on ``dt`` up to 1.25 x each duration (rolled out once)."""
        from aeroprim.sim import flat_table

        out = []
        for r, d in zip(rows.tolist(), dmps, strict=True):
            key = (r, float(dt))
            t = self._tables.get(key)
            if t is None:
                t = flat_table(d, dt, 1.25 * d.duration)
                self._tables[key] = t
                if len(self._tables) > MAX_TABLES:
                    self._tables.popitem(last=False)
            else:
                self._tables.move_to_end(key)
            out.append(t)
        return out


_WARM: weakref.WeakKeyDictionary[GoalTable, WarmParts] = weakref.WeakKeyDictionary()


def warm_parts(table: GoalTable) -> WarmParts:
    """The :class:`WarmParts` of ``table`` (created on first use, alive as long as the table)."""
    hit = _WARM.get(table)
    if hit is None:
        hit = _WARM[table] = WarmParts(table)
    return hit
