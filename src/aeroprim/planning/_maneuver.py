"""A maneuver through waypoints from library primitives: synthesized pieces, one after the other.

The 2-D UAV's dynamics do not change under translations and rotations of the plane, so a library built from
the origin, heading 0 (e.g. ``aeroprim library build`` over goals ``x = 0.5:1.5``, ``y = -0.5:0.5``) serves every
piece in its own frame: piece ``k`` starts where piece ``k - 1`` handed over, its frame has its x axis along the
UAV's direction of flight there (as the library's demonstrations start along x), and its primitive is
synthesized (:func:`aeroprim.library.synthesize`: convex weights of stored primitives, eq. 25) for the target
in that frame, ``(a_k, b_k)``, heading towards it. It is rolled out
in that frame from the handed-over velocity (rotated into it), and the positions, velocities and accelerations
are rotated back. Hand-over (serial combination, position and velocity continuous): when the piece's reference
comes within ``handover`` times its length of its target, except for the last piece, which runs to its end.
Route segments are cut into equal pieces ``(1 - handover)`` times the library's reach long, so that the next
target stays within the reach after a hand-over (lengths obey ``L' <= handover L + spacing``); a target
outside the hull of the library's goals is reached by a goal change of the nearest combination
(``extrapolated``). Each piece is slowed down (exact temporal scaling) until its reference
keeps a speed and acceleration limit on the samples the maneuver flies of it (from its start to its hand-over,
both included; the last piece: all of them), never on a tail that is not flown; a slowed piece's duration is on
the grid of :func:`slower_duration`. The first slowdown is decided from the piece's first samples where they
decide it (:mod:`aeroprim.planning._first_slowdown`: the same duration as rolling it out at the library's
duration first, without that rollout; on the benchmark forests 2,697 of 2,698 pieces). A piece that hands
over is rolled out on its first samples only (on the benchmark forests a piece of about 200 samples hands over
after about 13), on all of them only when its hand-over is not among them.

The pieces are synthesized from the library held as arrays (:mod:`aeroprim.planning._piece_kernel`: no
library read and no DMP object per piece, the rollout operator of each duration kept), so a warm
:class:`PieceSource` builds a piece in a few small array products; a target on its table of pieces is read from
the table's arrays (its :class:`PieceSpec`, and the maneuver's :class:`ManeuverPart` objects, made only when the
parts are read).

Optional weight offsets (one ``(n_dims, n_basis)`` array per piece) are added to the synthesized weights: that
is what the sampling refinement (:mod:`aeroprim.planning._refine`) perturbs.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from math import hypot
from typing import Any, overload

import numpy as np
from numpy.typing import NDArray

from aeroprim._checks import check_positive, check_range
from aeroprim._errors import ValidationError
from aeroprim._lru import ByteLRU
from aeroprim.library import OutsideHullError, synthesize
from aeroprim.planning._first_slowdown import StartTerms, first_factor, start_terms
from aeroprim.planning._piece_kernel import LibraryPieces, OperatorCache, PieceSpec
from aeroprim.planning._piece_table import PieceTable, spec_from
from aeroprim.primitives import DMP

__all__ = ["Maneuver", "ManeuverPart", "PieceSource", "build_maneuver"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class ManeuverPart:
    """One synthesized piece of a maneuver.

    Attributes
    ----------
    names : tuple of str
        The library primitives combined, by decreasing weight.
    alpha : ndarray, shape (n_used,)
    spec : PieceSpec
        The combined primitive's arrays in the piece's frame (x along the direction of flight at its start).
    offset : ndarray or None, shape (n_dims, n_basis)
        Weight offset added (the sampling refinement's).
    duration : float
        Its duration after temporal scaling (s).
    origin : ndarray, shape (2,)
        Where the piece starts (m).
    angle : float
        Direction of its frame's x axis (rad).
    length : float
        Distance to its target (m).
    extrapolated : bool
    t_start, t_end : float
        When it drives the maneuver (s).
    """

    names: tuple[str, ...]
    alpha: FloatArray
    spec: PieceSpec
    offset: FloatArray | None
    duration: float
    origin: FloatArray
    angle: float
    length: float
    extrapolated: bool
    t_start: float
    t_end: float

    @cached_property
    def dmp(self) -> DMP:
        """The combined primitive in the piece's frame, weight offset and temporal scaling included."""
        return self.spec.dmp(self.offset, self.duration)


class _Parts(Sequence[ManeuverPart]):
    """A maneuver's parts, made when first read (a plan seldom reads them; a frozen ManeuverPart costs about 8 us
    to make on the benchmark's machine, 50 of them 0.4 ms of a 4 ms maneuver), from the build's records
    ``(spec, offset, duration, angle, length, t_start, t_end)`` (``spec`` a row of ``table`` for a piece read
    there) and the origins (pieces, 2)."""

    __slots__ = ("_made", "_origins", "_records", "_table")

    def __init__(self, records: list[tuple[Any, ...]], origins: FloatArray, table: PieceTable | None) -> None:
        self._records: list[tuple[Any, ...]] | None = records
        self._origins = origins
        self._table = table
        self._made: tuple[ManeuverPart, ...] | None = None

    def _all(self) -> tuple[ManeuverPart, ...]:
        made = self._made
        if made is None:
            assert self._records is not None
            o, table, out = self._origins, self._table, []
            for j, (sp, off, tau, angle, length, t0, t1) in enumerate(self._records):
                if isinstance(sp, int):
                    assert table is not None
                    sp = spec_from(table.kernel, table.arrays, sp)
                out.append(ManeuverPart(sp.names, sp.alpha, sp, off, tau, o[j], angle, length, sp.extrapolated, t0,
                                        t1))
            made = self._made = tuple(out)
            self._records = None
        return made

    @overload
    def __getitem__(self, i: int) -> ManeuverPart: ...

    @overload
    def __getitem__(self, i: slice) -> tuple[ManeuverPart, ...]: ...

    def __getitem__(self, i: int | slice) -> ManeuverPart | tuple[ManeuverPart, ...]:
        return self._all()[i]

    def __len__(self) -> int:
        return len(self._records) if self._made is None and self._records is not None else len(self._all())

    def __iter__(self) -> Iterator[ManeuverPart]:
        return iter(self._all())

    def __repr__(self) -> str:
        return f"<{len(self)} maneuver parts>"


@dataclass(frozen=True, eq=False)
class Maneuver:
    """A reference in the plane, stitched from pieces.

    Attributes
    ----------
    t : ndarray, shape (N,)
        Uniform times from 0 (s).
    y, yd, ydd : ndarray, shape (N, 2)
        Positions (m), velocities, accelerations of ``(x, y)``.
    parts : sequence of ManeuverPart
        (made when first read, for a built maneuver.)
    limits : tuple of float
        The speed and acceleration limits (m/s, m/s^2) its pieces were built to keep.
    lead : bool
        Its first piece aims at the library's reach (:func:`build_maneuver`'s ``lead``).
    """

    t: FloatArray
    y: FloatArray
    yd: FloatArray
    ydd: FloatArray
    parts: Sequence[ManeuverPart]
    limits: tuple[float, float] = (0.45, 0.3)
    lead: bool = False

    @property
    def duration(self) -> float:
        """s."""
        return float(self.t[-1])

    def reference(self) -> Any:
        """The :class:`aeroprim.control.Reference` the controller tracks (names ``x``, ``y``)."""
        from aeroprim.control import Reference

        return Reference(self.t, self.y, self.yd, self.ydd, ("x", "y"))


@dataclass
class PieceSource:
    """Synthesized library primitives for straight pieces of a given length, cached (the warm library).

    The library's primitives are read once into arrays (:class:`LibraryPieces`): a piece is then synthesized
    and rolled out with a few small array products, with the rollout operator of each duration kept
    (:class:`OperatorCache`). A library they cannot hold (primitives of different DMP parameters, goals that
    span no triangle) is synthesized piece by piece (:func:`aeroprim.library.synthesize`).

    Parameters
    ----------
    library : Library
        An open library with ``uav2d`` primitives from the origin, heading 0.
    system : str
    resolution : float
        Local targets are rounded to this (m) for the cache: a piece flies to the rounded target (the hand-over
        is tested against the route's), and what it flies is what the tube is checked on. Default 1 cm: on 48
        benchmark forests the kept syntheses made plans about 15-20 % cheaper in CPU than at 1 mm (median 24.5
        against 29.6 ms, loaded), all 48 certified either way, path times within 0.3 %.
    fast : bool
        Hold the library as arrays (else synthesize each piece through the library).
    cache_items : int
        Pieces kept (least recently used dropped first; a piece on the table is rebuilt from it in microseconds).

    With the library held as arrays, the pieces of every local target on the ``resolution`` grid within 1.1 x
    the library's reach ahead and half of it to the side are computed at once, the first time a step ``dt`` is
    asked for (:class:`aeroprim.planning._piece_table.PieceTable`, about 17 MB for the benchmark's library with
    the pieces' rollout columns); targets beyond it are synthesized one by one, with the same arithmetic.
    """

    library: Any
    system: str = "uav2d"
    resolution: float = 1e-2
    fast: bool = True
    cache_items: int = 8192
    _cache: ByteLRU[PieceSpec] | None = field(default=None, repr=False)
    _tables: dict[int, PieceTable] = field(default_factory=dict, repr=False)
    _reach: tuple[float, float] | None = field(default=None, repr=False)
    _kernel: LibraryPieces | None = field(default=None, repr=False)
    _table: Any = field(default=None, repr=False)
    _ops: dict[tuple[int, Any], OperatorCache] = field(default_factory=dict, repr=False)
    _starts: dict[int, StartTerms] = field(default_factory=dict, repr=False)
    syntheses: int = 0

    def refresh(self) -> None:
        """Forget what was read if the library changed since (its goal table is a new one)."""
        table = self.library.goal_table(self.system, n_dims=3)
        if table is not self._table:
            self._table = table
            self._cache = ByteLRU(max_bytes=64 << 20, max_items=self.cache_items, size=_spec_bytes)
            self._tables.clear()
            self._starts.clear()
            self._reach = None
            self._kernel = LibraryPieces.from_library(self.library, self.system) if self.fast else None

    def reach(self) -> tuple[float, float]:
        """Shortest and longest straight piece (m) the library's goals span along its x axis at y = 0."""
        self.refresh()
        if self._reach is None:
            table = self._table
            goals = np.asarray(table.goals, dtype=np.float64).reshape(-1, 3)
            if goals.shape[0] == 0:
                raise ValidationError(f"library: no 3-dimensional {self.system!r} primitives in {self.library.path}")
            ahead = goals[goals[:, 0] > 0]
            if ahead.shape[0] == 0 or not (ahead[:, 1].min() <= 0.0 <= ahead[:, 1].max()):
                raise ValidationError(f"library: its {self.system!r} goals must span y = 0 ahead of the start "
                                      f"(x > 0) to make straight pieces; got x in [{goals[:, 0].min():.3g}, "
                                      f"{goals[:, 0].max():.3g}], y in [{goals[:, 1].min():.3g}, "
                                      f"{goals[:, 1].max():.3g}]")
            lo, hi = float(ahead[:, 0].min()), float(ahead[:, 0].max())
            for _ in range(30):  # the longest length inside the hull (bisection on the synthesis' hull test)
                if self._inside(hi):
                    break
                hi = 0.5 * (hi + lo)
            self._reach = (lo, hi)
        return self._reach

    def _inside(self, length: float) -> bool:
        if self._kernel is not None:
            return not self._kernel.alpha((length, 0.0))[2]
        try:
            synthesize(self.library, [length, 0.0, 0.0], system=self.system, extrapolate=False, rollout=False)
        except OutsideHullError:
            return False
        return True

    def operators(self, params: Any, dt: float) -> OperatorCache:
        """The rollout rows of every duration met, for ``params`` on the grid step ``dt``."""
        key = (round(dt * 1e9), params)
        ops = self._ops.get(key)
        if ops is None:
            ops = self._ops[key] = OperatorCache(params, dt)
        return ops

    def warm(self, dt: float, longest: float = 100.0) -> int:
        """Build the table of pieces for the step ``dt`` (with its targets' first-slowdown terms,
        :mod:`aeroprim.planning._first_slowdown`) and the rollout operators of every duration a piece may
        take up to ``longest`` (s) on it: the library's own (rounded to ``dt``) and the slowed ones
        (:func:`slower_duration`). Returns how many operators were built."""
        self.refresh()
        if self._kernel is None:
            return 0
        self.start_terms(dt)
        ops = self.operators(self._kernel.params, dt)
        before = len(ops._rows)
        lo = max(1, round(float(self._kernel.durations.min()) / dt))
        for m in range(lo, max(1, round(float(self._kernel.durations.max()) / dt)) + 1):
            ops.samples(m * dt)
        tau = lo * dt
        while tau <= longest:
            ops.samples(tau)
            tau = slower_duration(tau * 1.0001, dt)
        return len(ops._rows) - before

    def spec(self, ahead: float, side: float = 0.0, *, dt: float = 0.1) -> PieceSpec:
        """The piece to the local goal ``(ahead, side)`` (rounded to ``resolution``, heading towards it), its
        duration a multiple of ``dt``; outside the library's hull: extrapolated by a goal change."""
        key = (round(ahead / self.resolution), round(side / self.resolution), round(dt * 1e9))
        cache = self._cache
        if cache is None:
            self.refresh()
            cache = self._cache
            assert cache is not None
        return cache.get(key, lambda: self._build(key, ahead, dt))

    def table(self, dt: float) -> PieceTable | None:
        """The table of pieces on the step ``dt`` (built the first time), None when the library is not held as
        arrays (as read by the last :meth:`refresh`)."""
        if self._kernel is None:
            return None
        key = round(dt * 1e9)
        table = self._tables.get(key)
        if table is None:
            reach = self.reach()[1]
            table = self._tables[key] = PieceTable.build(self._kernel, self.resolution, dt, 1.1 * reach, 0.5 * reach)
        return table

    def first_factor(self, ahead: float, side: float, dt: float, velocity: tuple[float, float], speed_limit: float,
                     accel_limit: float) -> float | None:
        """The first slowdown's factor of the piece :meth:`spec` gives for ``(ahead, side)`` from the start
        ``velocity`` (its frame's), when its first samples decide it
        (:func:`aeroprim.planning._first_slowdown.first_factor`); None off the table or when they do not."""
        starts = self.start_terms(dt)
        if starts is None:
            return None
        row = starts[0].row(round(ahead / self.resolution), round(side / self.resolution))
        return None if row < 0 else first_factor(starts[1], row, velocity[0], velocity[1], speed_limit, accel_limit)

    def start_terms(self, dt: float) -> tuple[PieceTable, StartTerms] | None:
        """The table of pieces on the step ``dt`` and its targets' :class:`StartTerms` (computed the first time:
        about 0.2 s for the benchmark's library, 25,000 targets), None without a table."""
        table = self.table(dt)
        if table is None:
            return None
        key = round(dt * 1e9)
        terms = self._starts.get(key)
        if terms is None:
            assert self._kernel is not None
            terms = self._starts[key] = start_terms(table, self.operators(self._kernel.params, dt))
        return table, terms

    def _build(self, key: tuple[int, int, int], ahead: float, dt: float) -> PieceSpec:
        if key[0] <= 0:
            check_positive(ahead, "ahead")
            raise ValidationError(f"ahead: expected at least {self.resolution} m, got {ahead}")
        gx, gy = key[0] * self.resolution, key[1] * self.resolution
        out: PieceSpec | None = None
        table = self.table(dt)
        if self._kernel is not None:
            out = table.spec(key[0], key[1]) if table is not None else None
            if out is None:
                out = self._kernel.spec(gx, gy, dt)
        else:
            res = synthesize(self.library, [gx, gy, math.atan2(gy, gx)], system=self.system, extrapolate=True,
                             rollout=False, dt=dt)
            dmp = res.dmp
            tau = max(1, round(dmp.duration / dt)) * dt
            out = PieceSpec.from_dmp(dmp if tau == dmp.duration else dmp.with_(duration=tau), res.names, res.alpha,
                                     res.extrapolated)
        self.syntheses += 1
        return out

    def piece(self, ahead: float, side: float = 0.0, *, dt: float = 0.1) -> tuple[DMP, tuple[str, ...], FloatArray,
                                                                                bool]:
        """``(dmp, names, alpha, extrapolated)`` for the local goal ``(ahead, side)`` (see :meth:`spec`)."""
        self.refresh()
        s = self.spec(ahead, side, dt=dt)
        return s.dmp(), s.names, s.alpha, s.extrapolated


def _spec_bytes(spec: PieceSpec) -> int:
    return int(spec.weights.nbytes + spec.cols.nbytes) + 1024


#: Relative step of the durations a slowed piece may take (see :func:`slower_duration`).
_DURATION_STEP = 1.02
_LOG_STEP = math.log(_DURATION_STEP)


def slower_duration(tau: float, dt: float) -> float:
    """The least duration ``>= tau`` (s) on the grid ``dt * ceil(1.02^k / dt)`` (k integer).

    A slowed piece takes one of these, so that the pieces of every maneuver share a few hundred rollout
    operators between 1 and 100 s (steps of ``dt`` below 5 s, of 2 % above) instead of one per ``dt``.
    """
    k = math.ceil(math.log(tau) / _LOG_STEP - 1e-9)
    return dt * math.ceil(_DURATION_STEP**k / dt - 1e-9)


def _first_duration(tau0: float, f0: float, dt: float) -> float | None:
    """``slower_duration(tau0 min(f0, 4) 1.02, dt)`` when it is the same over ``f0 (1 -+ 1e-9)`` (the grid's
    exponent ``k`` the same at both ends: it alone decides the duration), else None."""
    x = tau0 * min(f0, 4.0) * 1.02
    k = math.ceil(math.log(x * (1.0 - 1e-9)) / _LOG_STEP - 1e-9)
    if k != math.ceil(math.log(x * (1.0 + 1e-9)) / _LOG_STEP - 1e-9):
        return None
    return dt * math.ceil(_DURATION_STEP**k / dt - 1e-9)  # slower_duration(x, dt): its exponent is k too


#: Decide a piece's first slowdown from its first samples where they decide it (:mod:`._first_slowdown`; False:
#: always roll it out at the library's duration first, as tests compare).
_FIRST_FROM_START = [True]

#: A piece that hands over is rolled out on its first ``_HEAD + n // _HEAD_PART`` samples of ``n`` first (on the
#: benchmark forests it hands over after about 6 % of its samples); all of them only when the hand-over is not there.
_HEAD, _HEAD_PART = 8, 12


def targets(waypoints: FloatArray, longest: float, first: float = 0.0) -> FloatArray:
    """The route's vertices with every segment longer than ``longest`` cut into equal pieces, shape (M, 2); with
    ``first`` (m), the cuts before the last of the leading ones within ``first`` of the start left out (the first
    target is the farthest cut along the route that is within ``first``)."""
    return np.array(_target_list(np.asarray(waypoints, dtype=np.float64).tolist(), longest, first))


def _target_list(waypoints: list[list[float]], longest: float, first: float = 0.0) -> list[list[float]]:
    """:func:`targets` on lists: segment ``a -> a + d`` of length ``L`` in ``n = ceil(L / longest - 1e-9)`` (at
    least 1) pieces, the points ``a + d (j / n)``, ``j = 1 .. n`` (a route's few dozen, cheaper as floats)."""
    out = [list(waypoints[0])]
    for (ax, ay), (bx, by) in itertools.pairwise(waypoints):
        dx, dy = bx - ax, by - ay
        n = max(1, math.ceil(math.sqrt(dx * dx + dy * dy) / longest - 1e-9))
        out.extend([ax + dx * (j / n), ay + dy * (j / n)] for j in range(1, n + 1))
    if first > 0.0:
        (sx, sy), reach2, j = out[0], first * first * (1.0 + 1e-12), 1
        while j + 1 < len(out) and (out[j + 1][0] - sx) ** 2 + (out[j + 1][1] - sy) ** 2 <= reach2:
            j += 1
        del out[1:j]
    return out


def build_maneuver(
    source: PieceSource,
    waypoints: FloatArray,
    start_velocity: FloatArray,
    *,
    dt: float = 0.05,
    handover: float = 0.3,
    offsets: Sequence[FloatArray | None] | None = None,
    speed_limit: float = 0.45,
    accel_limit: float = 0.3,
    lead: bool = False,
) -> Maneuver:
    """Stitch library pieces along ``waypoints`` (K, 2) from ``start_velocity`` (2,); see the module docstring.

    Parameters
    ----------
    source : PieceSource
    waypoints : ndarray, shape (K, 2)
        Start first, goal last (e.g. an OMPL route).
    start_velocity : ndarray, shape (2,)
        Velocity at the start (m/s).
    dt : float
        Sample step of the maneuver (s).
    handover : float
        Fraction of a piece's length left when the next piece takes over, in [0, 1).
    offsets : sequence of ndarray or None, optional
        Weight offsets per piece (see the module docstring).
    speed_limit, accel_limit : float
        Each piece is slowed down by the DMP's exact temporal scaling (a longer duration) until its reference
        keeps below these (m/s, m/s^2) on the samples the maneuver flies of it (its start to its hand-over);
        never sped up.
    lead : bool
        Aim the first piece at the farthest cut along the route (of those before the first beyond the library's
        reach from the start) (as a piece does in mid-route, where its target is about the reach ahead), not at
        the first cut (default):
        a target that near lies short of the library's goals, and its extrapolated, scaled-down primitive may
        brake the UAV (the README's library: from 0.15 to 0.05 m/s in 0.6 s), or, from a library whose
        primitives start harder, the far target may accelerate it more (the benchmark's).

    Returns
    -------
    Maneuver
    """
    dt = check_positive(dt, "dt")
    handover = check_range(handover, "handover", 0.0, 1.0)
    _, longest = source.reach()
    # a piece of length L hands over at most handover * L from its target, so the next one is at most
    # handover * L + spacing long: with spacing = (1 - handover) * longest every length stays within the reach
    # the first piece aims as far along the route as the library reaches (``lead``)
    pl = _target_list(np.asarray(waypoints, dtype=np.float64).tolist(), longest * (1.0 - handover),
                      longest if lead else 0.0)
    px, py = pl[0][0], pl[0][1]
    vx, vy = (float(v) for v in np.asarray(start_velocity, dtype=np.float64)[:2])
    # per piece its flown samples in its frame: (y, yd, ydd) of each sample in turn, shape (2 [x, y], 3 samples)
    flown: list[FloatArray] = []
    frames: list[tuple[float, float, float, float]] = []  # (cos, sin, x, y) of each piece's frame
    t_now = 0.0
    n_pieces = len(pl) - 1
    params: Any = None
    ops: OperatorCache | None = None
    heads: dict[int, tuple[FloatArray, FloatArray, int]] = {}
    pending: list[tuple[PieceSpec | int, FloatArray | None, float, float, float, float, float]] = []
    starts = source.start_terms(dt) if _FIRST_FROM_START[0] else None  # the table and its first-slowdown terms
    res = source.resolution
    n_ahead = n_side = width = 0
    if starts is not None:  # (the table's columns, durations and parameters, as its specs have them)
        t_cols, t_terms, t_params = starts[0].arrays.cols, starts[1].rows, starts[0].kernel.params
        n_ahead, n_side = starts[0].n_ahead, starts[0].n_side
        width = 2 * n_side + 1
    cols = np.empty((2, 0))  # the rollout's columns [s w, -g, tau v0, g] of x and y, transposed
    for k in range(n_pieces):
        tx, ty = pl[k + 1]
        dx, dy = tx - px, ty - py
        length = math.hypot(dx, dy)
        if length < 1e-6:
            continue
        speed_now = math.hypot(vx, vy)
        angle = math.atan2(vy, vx) if speed_now > 1e-6 else math.atan2(dy, dx)
        c, s_ = math.cos(angle), math.sin(angle)
        la, lb = c * dx + s_ * dy, -s_ * dx + c * dy  # the target in the piece's frame
        if la <= 0.0:
            raise ValidationError(f"waypoints: the target {[round(tx, 3), round(ty, 3)]} lies behind the UAV's "
                                  f"direction of flight at {[round(px, 3), round(py, 3)]}")
        off = None if offsets is None or k >= len(offsets) else offsets[k]
        # the piece's row in the table (the spec's key: PieceSource.spec, PieceTable.row), -1 off it
        ia, jb = round(la / res), round(lb / res)
        row = -1
        if starts is not None and off is None and 1 <= ia <= n_ahead and -n_side <= jb <= n_side:
            row = (ia - 1) * width + jb + n_side
        spec: PieceSpec | int
        if row >= 0:  # on the table: its columns and duration read there (its spec made when its part is read)
            spec, base, tau, p_ = row, t_cols[row], t_terms[row][0], t_params  # (tau0 first: StartTerms.rows)
        else:
            spec = source.spec(la, lb, dt=dt)
            base, tau, p_ = spec.cols, spec.duration, spec.params
        if p_ is not params:
            params, ops, heads = p_, source.operators(p_, dt), {}
        assert ops is not None
        v0, v1 = c * vx + s_ * vy, -s_ * vx + c * vy
        nb = base.shape[0] - 3
        if cols.shape[1] != nb + 3:
            cols = np.empty((2, nb + 3))
        cols[:] = base.T
        if off is not None:
            assert not isinstance(spec, int)
            cols[:, :nb] += off[:2] * spec.scale[:2, None]
        begin = 0
        if row >= 0:  # the first slowdown from the first samples: no rollout at tau0
            assert starts is not None
            f0 = first_factor(starts[1], row, v0, v1, speed_limit, accel_limit)
            tau1 = None if f0 is None else _first_duration(tau, f0, dt)
            if tau1 is not None:
                tau, begin = tau1, 1
        last = k == n_pieces - 1
        near = handover * length  # hand-over where |y - target| <= handover L
        for attempt in range(begin, 8):  # temporal scaling: speeds go like 1/tau, accelerations like 1/tau^2
            cols[0, nb + 1], cols[1, nb + 1] = tau * v0, tau * v1
            key = round(tau * 1e9)
            h = heads.get(key)
            if h is None:
                h = heads[key] = ops.head(tau, _HEAD, _HEAD_PART)
            rows, head, n = h
            # [x, y] of y, yd, ydd of sample 0, of sample 1, ... (OperatorCache.samples' rows), as lists
            # (a few dozen samples are looked at: Python's loop over lists costs less than array operations)
            r = rows.dot(cols.T).T if last else cols.dot(head)
            xs, ys = r.tolist()
            if last:  # flown to its end
                stop = n - 1
            else:
                j, nz = 3, len(xs)
                while j < nz and hypot(xs[j] - la, ys[j] - lb) > near:
                    j += 3
                if j >= nz and head.shape[1] < rows.shape[0]:  # not there: the samples after the first ones too
                    r = rows.dot(cols.T).T
                    xs, ys = r.tolist()
                    j, nz = 3, len(xs)
                    while j < nz and hypot(xs[j] - la, ys[j] - lb) > near:
                        j += 3
                stop = j // 3 if j < nz else n - 1
            end = 3 * stop + 3  # |yd|, |ydd| of samples 0 ... stop (the hand-over's included)
            factor = max(max(map(hypot, xs[1:end:3], ys[1:end:3])) / speed_limit,
                         math.sqrt(max(map(hypot, xs[2:end:3], ys[2:end:3])) / accel_limit))
            if factor <= 1.0 or attempt == 7:  # (the part's duration is the one rolled out)
                break
            tau = slower_duration(tau * min(factor, 4.0) * 1.02, dt)
        flown.append(r[:, 3 if flown else 0 : end])  # the first piece brings its initial sample, the others continue
        frames.append((c, s_, px, py))
        pending.append((spec, off, tau, angle, length, t_now, t_now + stop * dt))
        t_now += stop * dt
        ex, ey, evx, evy = xs[3 * stop], ys[3 * stop], xs[3 * stop + 1], ys[3 * stop + 1]
        px, py = px + c * ex - s_ * ey, py + s_ * ex + c * ey
        vx, vy = c * evx - s_ * evy, s_ * evx + c * evy
    if not flown:
        raise ValidationError("waypoints: expected a route with a positive length")
    fa = np.array(frames)  # (pieces, 4)
    fr = np.repeat(fa, [a.shape[1] // 3 for a in flown], axis=0)  # (N, 4)
    cos, sin = fr[:, 0:1], fr[:, 1:2]
    lx, ly = np.concatenate(flown, axis=1).reshape(2, -1, 3)  # (N, [y, yd, ydd]) of x, of y
    wx, wy = cos * lx - sin * ly, sin * lx + cos * ly  # (N, 3): rotated into the plane
    y = np.stack([wx[:, 0], wy[:, 0]], axis=1) + fr[:, 2:4]
    yd = np.stack([wx[:, 1], wy[:, 1]], axis=1)
    ydd = np.stack([wx[:, 2], wy[:, 2]], axis=1)
    t = dt * np.arange(y.shape[0], dtype=np.float64)
    return Maneuver(t=t, y=y, yd=yd, ydd=ydd, parts=_Parts(pending, fa[:, 2:4], None if starts is None else starts[0]),
                    limits=(float(speed_limit), float(accel_limit)), lead=bool(lead))
