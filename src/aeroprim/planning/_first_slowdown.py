"""A piece's first slowdown decided from its first samples, without rolling it out at the library's pace.

:func:`aeroprim.planning.build_maneuver` rolls each piece out at its library duration ``tau0`` first, only to
learn the factor ``f0 = max(max |yd| / v_lim, sqrt(max |ydd| / a_lim))`` over the samples it flies, and slows it
to ``slower_duration(tau0 min(f0, 4) 1.02)``: a rollout per piece whose result is thrown away (on the benchmark
forests every piece but one in 2,698 was slowed, and the acceleration of the first sample decided ``f0`` for
all of them). At ``tau0`` a piece's rollout is linear in its start velocity ``(v0, v1)`` (the frame's, ``v1``
about 0): sample ``i``'s acceleration is ``g_i + tau0 (v0, v1) h_i`` (``g_i`` the piece's own, 2-vector;
``h_i`` the start velocity's, scalar: :attr:`PieceSpec.cols` row ``n_basis + 1``), its velocity likewise.
:func:`start_terms` computes for every target of a :class:`PieceTable` the first two samples' ``g`` and bounds
of the rest, ``|ydd_i| <= max_{k >= 2} |g_k| + |s| max_{k >= 2} |h_k|`` for ``i >= 2`` and
``|yd_i| <= max |g'_k| + |s| max |h'_k|`` for all ``i`` (``s = tau0 (v0, v1)``; the triangle inequality), over
all samples of ``tau0``, so over whichever the piece flies.

:func:`first_factor` returns ``f0`` when those say the first sample's acceleration is the largest one and
decides the factor, each with a relative room of ``1e-9``, ``f0 > 1`` by as much, and ``slower_duration`` gives
the same duration over ``f0 (1 -+ 1e-9)``; else None (the piece is rolled out at ``tau0`` as before). The terms
come from other products than the rollout's (rounding ``1e-16`` relative apart, measured at most ``2.7e-16``
on ``f0``), so within that room the piece gets the same duration, and the same rollout, as rolling it out at
``tau0`` would give.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from aeroprim.planning._piece_kernel import OperatorCache
    from aeroprim.planning._piece_table import PieceTable

__all__ = ["StartTerms", "first_factor", "start_terms"]

FloatArray = NDArray[np.float64]

#: Relative room of every comparison (far above the terms' rounding, about 1e-16).
_ROOM = 1e-9
#: Targets per product when the terms are computed (bounds the temporary arrays to a few MB).
_CHUNK = 2048


@dataclass(frozen=True, eq=False)
class StartTerms:
    """Per target of a :class:`PieceTable` (its rows), the terms of :func:`first_factor`, as lists.

    Attributes
    ----------
    rows : list of tuple of float
        Per target ``(tau0, g0x, g0y, g1x, g1y, a_rest, v_rest, h0, h1, b_rest, w_rest)``: its duration (s), the
        first two samples' accelerations without the start velocity, the largest ``|g_i|`` of the later
        accelerations (``i >= 2``) and of all velocities; the start velocity's terms of the first two
        accelerations, the largest ``|h_i|`` of the later accelerations and of all velocities (those of its
        duration).
    """

    rows: list[tuple[float, ...]]


def start_terms(table: PieceTable, ops: OperatorCache) -> StartTerms:
    """:class:`StartTerms` of every target of ``table`` (its rows' ``cols`` and ``tau``), with the rollout rows
    of ``ops`` (the table's step), grouped by duration."""
    cols = table.arrays.cols  # (K, n_basis + 3, 2), the start velocity's row zero
    taus = table.arrays.tau
    k_n, nb = cols.shape[0], cols.shape[1] - 3
    out = np.zeros((k_n, 11))
    out[:, 0] = taus
    for tau in np.unique(taus).tolist():
        rows = ops.samples(tau)
        acc, vel = rows[2::3], rows[1::3]  # (n, n_basis + 3)
        ha, hv = acc[:, nb + 1], vel[:, nb + 1]
        idx = np.flatnonzero(taus == tau)
        out[idx, 7] = ha[0]
        if ha.size > 1:
            out[idx, 8] = ha[1]
        if ha.size > 2:
            out[idx, 9] = np.max(np.abs(ha[2:]))
        out[idx, 10] = np.max(np.abs(hv))
        for lo in range(0, idx.size, _CHUNK):
            part = idx[lo : lo + _CHUNK]
            ga = np.matmul(acc, cols[part])  # (k, n, 2)
            gv = np.matmul(vel, cols[part])
            out[part, 1:3] = ga[:, 0]
            if ga.shape[1] > 1:
                out[part, 3:5] = ga[:, 1]
            if ga.shape[1] > 2:
                out[part, 5] = np.max(np.hypot(ga[:, 2:, 0], ga[:, 2:, 1]), axis=1)
            out[part, 6] = np.max(np.hypot(gv[:, :, 0], gv[:, :, 1]), axis=1)
    return StartTerms(rows=[tuple(r) for r in out.tolist()])


def first_factor(terms: StartTerms, row: int, v0: float, v1: float, speed_limit: float,
                 accel_limit: float) -> float | None:
    """The factor of the first slowdown of target ``row``'s piece from the start velocity ``(v0, v1)`` (its
    frame's), when the first sample's acceleration decides it (see the module docstring); else None."""
    tau, g0x, g0y, g1x, g1y, a_rest, v_rest, h0, h1, b_rest, w_rest = terms.rows[row]
    s0, s1 = tau * v0, tau * v1
    s = math.hypot(s0, s1)
    a0 = math.hypot(g0x + s0 * h0, g0y + s1 * h0)
    lim = a0 * (1.0 - _ROOM)
    if not (math.hypot(g1x + s0 * h1, g1y + s1 * h1) < lim and a_rest + s * b_rest < lim):
        return None
    f = math.sqrt(a0 / accel_limit)
    if (v_rest + s * w_rest) / speed_limit >= f * (1.0 - _ROOM) or f <= 1.0 + _ROOM or abs(f - 4.0) <= 4.0 * _ROOM:
        return None
    return f

