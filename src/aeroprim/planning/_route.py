"""A global route through the free space inflated by a radius: OMPL (RRT*, Informed RRT*, RRT-Connect).

The state space is OMPL's ``RealVectorStateSpace`` over the world's envelope shrunk by ``inflate``. The
validity checker reads the signed distance (:meth:`World.signed_distance`) sampled once per world on a grid
of spacing ``h``: a state is valid when the value at its nearest grid node is at least ``inflate`` (a Python
callback costs a look-up of one bit, :class:`FreeBits`, not a distance query; the grid is marked in a
per-thread scratch buffer and kept packed, so a new world does not pay page faults for a fresh 1.7 MB array
and its copy). The distance being 1-Lipschitz, the route then keeps
``inflate`` up to ``h sqrt(dims) / 2 + resolution / 2`` (re-checked at the end: in 2-D exactly along the
polyline's segments, :func:`aeroprim.planning._clearance.segment_clearance`; in 3-D densely). The route is a
guide: what a plan certifies is its tube's clearance, measured exactly. The planner stops
after ``iterations`` of its loop (deterministic: OMPL's generator is seeded
from ``rng``, OMPL's ``RNG.setSeed``) or after ``time_limit`` s, whichever comes first; the path is then
shortened by OMPL's ``PathSimplifier`` or, with ``simplify="shortcut"``, on the grid (:func:`shortcut`; in 2-D pulled
taut, :func:`aeroprim.planning._taut.pull_taut`).
"""

from __future__ import annotations

import logging
import math
import threading
import time
import weakref
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from aeroprim._checks import check_array, check_choice, check_int, check_positive, check_rng
from aeroprim._errors import NotCertifiedError
from aeroprim.planning._clearance import least_clearance, point_keeps, segment_clearance
from aeroprim.planning._grid3d import ColumnGrid, free_cells_3d, mark_boxes_3d
from aeroprim.planning._motion import grid_motions, motion_check, motion_validator
from aeroprim.planning._quad_motion import quad_motion_validator, shortcut_3d, state_validity
from aeroprim.planning._taut import pull_taut
from aeroprim.planning._world import Box, Cylinder, World

__all__ = ["ROUTE_PLANNERS", "Route", "global_route"]

logger = logging.getLogger(__name__)

FloatArray = NDArray[np.float64]
ROUTE_PLANNERS = ("rrtstar", "informed-rrtstar", "rrtconnect")
#: Grid intervals along the longest side of the envelope (spacing = that side / this), and a cap on the nodes.
_GRID_CELLS = 200
_MAX_NODES = 2_000_000
_GRIDS: weakref.WeakKeyDictionary[World, tuple[float, FloatArray]] = weakref.WeakKeyDictionary()
_BITS: weakref.WeakKeyDictionary[World, dict[float, FreeBits]] = weakref.WeakKeyDictionary()
_scratch = threading.local()  # a thread's bool buffer the free grid is marked in (its pages stay mapped)
_GRID_MOTIONS = [True]  # planning._motion's (2-D) and _quad_motion's (3-D) validators (False: OMPL's discrete one)


_AXES: dict[tuple[bytes, bytes], tuple[float, list[FloatArray]]] = {}


def grid_axes(world: World) -> tuple[float, list[FloatArray]]:
    """``(h, axes)``: the spacing and the node coordinates along each axis of the world's grid (read-only arrays,
    kept per envelope)."""
    key = (world.low.tobytes(), world.high.tobytes())
    hit = _AXES.get(key)
    if hit is not None:
        return hit
    ext = world.high - world.low
    h = float(np.max(ext)) / _GRID_CELLS
    while np.prod(np.floor(ext / h) + 1) > _MAX_NODES:
        h *= 1.25
    axes = [world.low[i] + h * np.arange(int(np.floor(ext[i] / h)) + 1) for i in range(world.dims)]
    for ax in axes:
        ax.setflags(write=False)
    if len(_AXES) > 64:  # (envelopes: a benchmark has one or two)
        _AXES.clear()
    hit = _AXES[key] = (h, axes)
    return hit


def _at_least(r: float) -> float:
    """The least double ``t`` with ``sqrt(t) >= r`` (``sqrt`` is correctly rounded and monotone, so
    ``sqrt(x) >= r`` exactly when ``x >= t``); on Python floats (``math.sqrt`` is correctly rounded too)."""
    t = r * r
    while math.sqrt(t) < r:
        t = math.nextafter(t, math.inf)
    while t > 0 and math.sqrt(math.nextafter(t, -math.inf)) >= r:
        t = math.nextafter(t, -math.inf)
    return t


def _clear(ob: Box | Cylinder, axes: list[FloatArray], r: float, r2: float) -> NDArray[np.bool_]:
    """Whether each node of the grid ``axes`` (one 1-D array per axis) is at least ``r`` from ``ob``.

    The same floating-point operations as :meth:`World.signed_distance`, broadcast from per-axis arrays: for
    ``r > 0`` a node is clear exactly when the Euclidean part of the distance is at least ``r`` (inside, the
    distance is at most 0), for ``r = 0`` when it is not strictly inside on every axis. ``r2`` is
    :func:`_at_least` of ``r``. The squared distances of the first two axes are summed once, in 2-D, and the
    last axis is added by broadcasting, so the full-size work is one addition and one comparison.
    """
    dims = len(axes)

    def along(i: int, v: FloatArray) -> FloatArray:  # a 1-D array along axis i of the grid
        return v.reshape([-1 if k == i else 1 for k in range(dims)])

    if isinstance(ob, Box):
        c, hw = 0.5 * (ob.low + ob.high), 0.5 * (ob.high - ob.low)
        parts = [along(i, np.abs(ax - c[i]) - hw[i]) for i, ax in enumerate(axes)]
    else:
        dr = np.hypot(axes[0][:, None] - ob.center[0], axes[1][None, :] - ob.center[1]) - ob.radius
        parts = [dr if dims == 2 else dr[:, :, None]]
        if dims == 3:
            assert ob.z_low is not None and ob.z_high is not None
            parts.append(along(2, np.abs(axes[2] - 0.5 * (ob.z_low + ob.z_high)) - 0.5 * (ob.z_high - ob.z_low)))
    if r <= 0.0:
        inside = parts[0] < 0.0
        for part in parts[1:]:
            inside = inside & (part < 0.0)
        return np.asarray(~inside)
    if isinstance(ob, Cylinder):
        if dims == 2:
            return np.asarray(parts[0] >= r)
        return np.asarray(np.hypot(np.maximum(parts[0], 0.0), np.maximum(parts[1], 0.0)) >= r)
    sq = [np.square(np.maximum(part, 0.0)) for part in parts]
    outside = sq[0] + sq[1]  # (n0, n1[, 1]): the first two axes, summed in 2-D as the signed distance sums them
    for part in sq[2:]:
        outside = outside + part
    return np.asarray(outside >= r2)


@dataclass(frozen=True, eq=False)
class FreeBits:
    """The inflated free-space grid of :func:`free_grid`, one bit a node (C order, most significant bit first).

    Attributes
    ----------
    h : float
        Spacing (m).
    shape : tuple of int
        Nodes along each axis.
    bits : bytes
        ``np.packbits`` of the flattened grid: node ``i`` is free when bit ``7 - i % 8`` of byte ``i // 8`` is
        set. A Python ``bytes`` look-up is what OMPL's validity callback makes per state, and the packed grid
        is an eighth of a byte grid (a 10 x 10 x 4 m forest: 0.2 MB, not 1.7 MB).
    """

    h: float
    shape: tuple[int, ...]
    bits: bytes

    def free_at(self, flat: NDArray[np.intp]) -> NDArray[np.bool_]:
        """Whether the nodes of flat (C-order) indices ``flat`` are free, vectorized."""
        b = np.frombuffer(self.bits, dtype=np.uint8)
        return np.asarray(((b[flat >> 3] >> (7 - (flat & 7)).astype(np.uint8)) & 1).astype(bool))

    def unpack(self) -> NDArray[np.bool_]:
        """The grid as booleans, shape :attr:`shape`."""
        n = int(np.prod(self.shape))
        return np.unpackbits(np.frombuffer(self.bits, dtype=np.uint8), count=n).reshape(self.shape).view(bool)


def _buffer(shape: tuple[int, ...]) -> NDArray[np.bool_]:
    """This thread's scratch grid of ``shape``, reused from world to world (a fresh 1.7 MB array costs about
    1.5 ms of page faults; the packed copy kept per world is an eighth of it)."""
    buf: NDArray[np.bool_] | None = getattr(_scratch, "grid", None)
    n = int(np.prod(shape))
    if buf is None or buf.size < n:
        buf = np.empty(n, dtype=bool)
        _scratch.grid = buf
    return buf[:n].reshape(shape)


#: Nodes along each axis of the largest window :func:`_mark_small` marks at once per obstacle.
_SMALL = 48


def _windows(lo: FloatArray, hi: FloatArray, axes: list[FloatArray], r: float, h: float,
             ) -> tuple[list[NDArray[np.intp]], list[NDArray[np.bool_]]]:
    """Per obstacle of bounding boxes ``lo``, ``hi`` (K, 2): the node indices of its window widened by ``r`` along
    each axis, padded to one length (K, W_i), and which of them lie in the grid (the rest are not marked)."""
    idx, inside = [], []
    for i, ax in enumerate(axes):
        a = np.floor((lo[:, i] - r - ax[0]) / h).astype(np.intp)
        b = np.ceil((hi[:, i] + r - ax[0]) / h).astype(np.intp) + 1
        a = np.maximum(a, 0)
        b = np.minimum(b, ax.size)
        w = int((b - a).max()) if a.size else 0
        k = a[:, None] + np.arange(max(w, 0))
        inside.append(k < b[:, None])
        idx.append(np.minimum(k, ax.size - 1))
    return idx, inside


def _mark_small(free: NDArray[np.bool_], axes: list[FloatArray], world: World, r: float, r2: float,
                h: float) -> tuple[Box | Cylinder, ...]:
    """Mark on the 2-D grid ``free`` the nodes closer than ``r`` to the world's obstacles whose widened window
    has at most :data:`_SMALL` nodes along each axis, all of them at once with the same floating-point
    operations as :func:`_clear` (the windows padded to one size; a padded node outside an obstacle's own window
    is not marked); returns the other obstacles, for the loop over single obstacles.

    The boxes' centres and half-widths are the world's own (``0.5 (low + high)``, ``0.5 (high - low)``, as
    :func:`_clear` computes them); the windows are found from ``centre -+ half-width``, which may differ from the
    corners by a rounding: a window keeps a node of margin on each side, so no node it leaves out is marked."""
    rest: list[Box | Cylinder] = []
    flat = free.reshape(-1)
    ny = axes[1].size
    for kind in (Box, Cylinder):
        if kind is Box:
            if not world.boxes:
                continue
            obs: tuple[Box | Cylinder, ...] = world.boxes
            c, hw = world._box_c, world._box_h
            lo, hi = c - hw, c + hw
        else:
            if not world.cylinders:
                continue
            obs = world.cylinders
            cyl = world._cyl
            lo, hi = cyl[:, 0:2] - cyl[:, 2:3], cyl[:, 0:2] + cyl[:, 2:3]
        span = (hi - lo + 2 * r) / h + 4
        small = (span[:, 0] <= _SMALL) & (span[:, 1] <= _SMALL)
        if not small.all():
            rest.extend(o for o, ok in zip(obs, small.tolist(), strict=True) if not ok)
            if not small.any():
                continue
            lo, hi = lo[small], hi[small]
        (i0, i1), (in0, in1) = _windows(lo, hi, axes, r, h)
        x, y = axes[0][i0], axes[1][i1]  # (K, W0), (K, W1): the nodes' coordinates, as in the grid's axes
        if kind is Box:
            cs, hs = (c, hw) if small.all() else (c[small], hw[small])
            q0 = np.abs(x - cs[:, 0:1]) - hs[:, 0:1]
            q1 = np.abs(y - cs[:, 1:2]) - hs[:, 1:2]
            if r <= 0.0:
                blocked = (q0 < 0.0)[:, :, None] & (q1 < 0.0)[:, None, :]
            else:
                blocked = (np.square(np.maximum(q0, 0.0))[:, :, None] + np.square(np.maximum(q1, 0.0))[:, None, :]
                           < r2)
        else:
            cc = cyl if small.all() else cyl[small]
            dr = (np.hypot(x[:, :, None] - cc[:, 0, None, None], y[:, None, :] - cc[:, 1, None, None])
                  - cc[:, 2, None, None])
            blocked = dr < 0.0 if r <= 0.0 else ~(dr >= r)
        blocked &= in0[:, :, None] & in1[:, None, :]
        nodes = i0[:, :, None] * ny + i1[:, None, :]
        flat[nodes[blocked]] = False
    return tuple(rest)


def free_bits(world: World, inflate: float) -> FreeBits:
    """Whether each node of the grid (:func:`grid_axes`) is at least ``inflate`` from every obstacle, packed
    (:class:`FreeBits`), cached per world and inflation.

    Each obstacle marks only the nodes of its bounding box widened by ``inflate``, with its exact distance
    there computed from per-axis arrays (:func:`_clear`), so the cost goes with the obstacles' volume, not the
    world's (the full distance grid, :func:`distance_grid`, is only needed to explain a refusal).
    """
    return free_bits_and_grid(world, inflate)[0]


def free_bits_and_grid(world: World, inflate: float) -> tuple[FreeBits, NDArray[np.bool_]]:
    """``(bits, free)``: :func:`free_bits` and the same grid as booleans (shape ``bits.shape``). When the bits are
    marked by this call, ``free`` is this thread's scratch buffer they were packed from (read it before the next
    grid is marked in this thread; no unpacking), else :meth:`FreeBits.unpack`."""
    per_world = _BITS.setdefault(world, {})
    key = round(float(inflate), 9)
    hit = per_world.get(key)
    if hit is not None:
        return hit, hit.unpack()
    h, axes = grid_axes(world)
    shape = tuple(a.size for a in axes)
    free = _buffer(shape)
    free.fill(True)
    r = float(inflate)
    r2 = _at_least(r) if r > 0 else 0.0
    obstacles: tuple[Box | Cylinder, ...] = (*world.boxes, *world.cylinders)
    if world.dims == 2:  # the small obstacles at once (a forest's trees), the others one by one below
        obstacles = _mark_small(free, axes, world, r, r2, h)
    elif world.dims == 3:  # the small boxes slab by slab, all at once (planning/_grid3d.py)
        obstacles = mark_boxes_3d(free, axes, world, r, r2, h)
    for ob in obstacles:
        if isinstance(ob, Box):
            lo, hi = ob.low, ob.high
        else:
            lo = np.concatenate([ob.center - ob.radius, [ob.z_low] if ob.z_low is not None else []])
            hi = np.concatenate([ob.center + ob.radius, [ob.z_high] if ob.z_high is not None else []])
        idx = []
        for i, ax in enumerate(axes):
            a = max(0, int(np.floor((lo[i] - r - ax[0]) / h)))
            b = min(ax.size, int(np.ceil((hi[i] + r - ax[0]) / h)) + 1)
            idx.append(slice(a, b))
        if any(sl.start >= sl.stop for sl in idx):
            continue
        free[tuple(idx)] &= _clear(ob, [ax[sl] for ax, sl in zip(axes, idx, strict=True)], r, r2)
    out = FreeBits(h=h, shape=shape, bits=np.packbits(free.reshape(-1)).tobytes())
    per_world[key] = out
    return out, free


def free_grid(world: World, inflate: float) -> tuple[float, NDArray[np.bool_]]:
    """``(h, free)``: :func:`free_bits` unpacked, a bool array of the grid's shape (a new array each call)."""
    bits = free_bits(world, inflate)
    return bits.h, bits.unpack()


def distance_grid(world: World) -> tuple[float, FloatArray]:
    """``(h, sd)``: the signed distance at the nodes ``low + h i`` (one array axis per dimension), cached."""
    hit = _GRIDS.get(world)
    if hit is not None:
        return hit
    h, axes = grid_axes(world)
    nodes = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1)
    out = (h, world.signed_distance(nodes))
    _GRIDS[world] = out
    return out


@dataclass(frozen=True, eq=False)
class Route:
    """A collision-free polyline from OMPL.

    Attributes
    ----------
    waypoints : ndarray, shape (K, dims)
        Start first, goal last.
    length : float
        m.
    inflate : float
        The clearance (m) the route keeps, up to the grid and motion resolution (see the module docstring).
    clearance : float
        The route's minimum signed distance (m): in 2-D the exact least along its segments, in 3-D densely
        sampled.
    planner : str
    iterations : int
        Planner loop iterations used.
    seconds : float
        Wall-clock time of OMPL's solve and simplification.
    """

    waypoints: FloatArray
    length: float
    inflate: float
    clearance: float
    planner: str
    iterations: int
    seconds: float


def segment_counts(d: FloatArray, spacing: float) -> NDArray[np.intp]:
    """``max(1, ceil(|d_k| / spacing))`` for the segment vectors ``d`` (S, dims): the points :func:`densify`
    puts on each segment."""
    return np.maximum(1, np.ceil(np.sqrt(np.einsum("ij,ij->i", d, d)) / spacing).astype(np.intp))


def densify(waypoints: FloatArray, spacing: float) -> FloatArray:
    """Points (M, dims) along the polyline ``waypoints`` (K, dims) at most ``spacing`` apart, vertices kept.

    Segment ``a -> b`` gets ``m = max(1, ceil(|b - a| / spacing))`` points ``a + (b - a) (j / m)``, ``j = 1..m``
    (the last one is ``b`` up to rounding), all segments in one pass."""
    w = np.asarray(waypoints, dtype=np.float64)
    d = w[1:] - w[:-1]  # (K - 1, dims)
    if not d.shape[0]:
        return w[:1].copy()
    m = segment_counts(d, spacing)
    seg = np.repeat(np.arange(m.size), m)
    first = np.cumsum(m) - m  # each segment's first output row
    j = np.arange(1, seg.size + 1) - first[seg]  # 1..m within each segment
    out = np.empty((seg.size + 1, w.shape[1]))
    out[0] = w[0]
    out[1:] = w[:-1][seg] + d[seg] * (j / m[seg])[:, None]
    return out


def shortcut(points: FloatArray, free: NDArray[np.bool_] | FreeBits, low: FloatArray, h: float,
             resolution: float) -> FloatArray:
    """Drop the polyline's vertices greedily: from each kept vertex, straight to the farthest later one whose
    segment is free on the grid (``free``, spacing ``h`` from ``low``; points at most ``resolution`` apart,
    each on a free nearest node: the test OMPL's motion checker makes), vectorized over the candidates.

    Parameters
    ----------
    points : ndarray, shape (K, dims)
    free : ndarray of bool, shape of the grid, or FreeBits
    low : ndarray, shape (dims,)
    h, resolution : float

    Returns
    -------
    ndarray, shape (K', dims)
        A subsequence of ``points`` with the same ends (an edge of ``points`` is kept when nothing skips it).
    """
    packed = free if isinstance(free, FreeBits) else None
    flat = None if isinstance(free, FreeBits) else free.ravel()
    shape = free.shape

    def lookup(nodes: NDArray[np.intp]) -> NDArray[np.bool_]:
        return packed.free_at(nodes) if packed is not None else np.asarray(flat[nodes])  # type: ignore[index]
    strides = np.array([int(np.prod(shape[i + 1 :])) for i in range(len(shape))], dtype=np.intp)
    top = np.array(shape, dtype=np.intp) - 1
    keep = [0]
    i, k = 0, points.shape[0]
    while i < k - 1:
        ends = points[i + 1 :]
        d = ends - points[i]
        m = np.maximum(1, np.ceil(np.linalg.norm(d, axis=1) / resolution).astype(np.intp))  # steps per segment
        seg = np.repeat(np.arange(ends.shape[0]), m)
        first = np.concatenate([[0], np.cumsum(m)[:-1]])
        frac = (np.arange(seg.size) - first[seg] + 1) / m[seg]
        pts = points[i] + d[seg] * frac[:, None]
        node = np.clip(np.floor((pts - low) / h + 0.5).astype(np.intp), 0, top)
        ok = np.logical_and.reduceat(lookup(node @ strides), first)
        ok[0] = True  # the route's own edge
        j = i + 1 + int(np.flatnonzero(ok)[-1])
        keep.append(j)
        i = j
    return np.asarray(points[keep])


def global_route(
    world: World,
    start: ArrayLike,
    goal: ArrayLike,
    *,
    inflate: float,
    planner: str = "rrtstar",
    iterations: int = 3000,
    time_limit: float = 1.0,
    resolution: float = 0.05,
    rng: np.random.Generator | int | None = 0,
    simplify: str = "ompl",
) -> Route:
    """Plan a route from ``start`` to ``goal`` keeping ``inflate`` from every obstacle (OMPL).

    Parameters
    ----------
    world : World
    start, goal : array_like, shape (dims,)
    inflate : float
        Clearance (m) the route keeps (the tube radius plus the margin).
    planner : {"rrtstar", "informed-rrtstar", "rrtconnect"}
        OMPL's PRM grows its roadmap in a second thread that calls the Python validity checker while the
        solving thread holds the interpreter lock (it deadlocks), so it is not offered.
    iterations : int
        Planner loop iterations (the budget that makes the result reproducible).
    time_limit : float
        Wall-clock cap (s); when it ends the search first, the result depends on the machine's speed.
    resolution : float
        Motion-checking step (m).
    rng : Generator, int or None
        Seeds OMPL's generator.
    simplify : {"ompl", "shortcut"}
        ``"ompl"``: OMPL's ``PathSimplifier`` (shortcuts, smoothing; tens of ms in 3-D, each state checked
        through the Python callback); ``"shortcut"``: in 3-D :func:`shortcut` on the grid (well under a
        millisecond; the route keeps the path's vertices only), in 2-D the path pulled taut with the grid's
        motion check (:func:`aeroprim.planning._taut.pull_taut`: its vertices, then points along it, forward
        and backward; about 50 checks a route against the simplifier's 200).

    Returns
    -------
    Route

    Raises
    ------
    NotCertifiedError
        If the start or the goal is not ``inflate`` clear, or OMPL finds no exact route in its budget.
    """
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou

    p0 = check_array(start, "start", shape=(world.dims,))
    p1 = check_array(goal, "goal", shape=(world.dims,))
    r = check_positive(inflate, "inflate", allow_zero=True)
    planner = check_choice(planner, "planner", ROUTE_PLANNERS)
    check_choice(simplify, "simplify", ("ompl", "shortcut"))
    n_iter = check_int(iterations, "iterations", minimum=1)
    limit = check_positive(time_limit, "time_limit")
    res = check_positive(resolution, "resolution")
    gen = check_rng(rng)
    low, high = world.low + r, world.high - r
    if np.any(high <= low):
        raise NotCertifiedError(f"inflate: {r:.3g} m leaves no free space in the world's envelope")
    lows, highs = low.tolist(), high.tolist()
    for name, p in (("start", p0), ("goal", p1)):
        if not point_keeps(world, p, r) or any(v < lo or v > hi for v, lo, hi in zip(p.tolist(), lows, highs,
                                                                                    strict=True)):
            d = float(world.signed_distance(p))
            raise NotCertifiedError(f"{name}: {p.round(3).tolist()} is {d:.3g} m from the nearest obstacle and "
                                    f"{float(world.bounds_distance(p)):.3g} m from the envelope, less than the "
                                    f"{r:.3g} m the route must keep")
    ou.setLogLevel(ou.LogLevel.LOG_NONE)
    ou.RNG.setSeed(int(gen.integers(1, 2**31 - 1)))
    space = ob.RealVectorStateSpace(world.dims)
    bounds = ob.RealVectorBounds(world.dims)
    for i in range(world.dims):
        bounds.setLow(i, float(low[i]))
        bounds.setHigh(i, float(high[i]))
    space.setBounds(bounds)
    ss = og.SimpleSetup(space)
    dims = world.dims
    motions = grid_motions(world, r) if dims == 2 and _GRID_MOTIONS[0] else None  # marks the free grid too
    # 3-D: a forest's grid by column, else free_bits' (planning/_grid3d.py)
    grid: FreeBits | ColumnGrid = free_bits(world, r) if dims == 2 else free_cells_3d(world, r)
    h, shape = grid.h, grid.shape
    x0, inv = world.low.tolist(), 1.0 / h
    if dims == 2 and isinstance(grid, FreeBits):
        # node n is free when bit 7 - n % 8 (= ~n & 7) of byte n >> 3 is set (FreeBits)
        ny, free = shape[1], grid.bits
        lx, ly = x0[0], x0[1]

        def valid(state: object) -> bool:
            n = int((state[0] - lx) * inv + 0.5) * ny + int((state[1] - ly) * inv + 0.5)  # type: ignore[index]
            return free[n >> 3] >> (~n & 7) & 1 == 1
    else:  # 3-D: the state's nearest node, on either grid (planning/_quad_motion.py)
        valid = state_validity(grid, world.low)

    ss.setStateValidityChecker(valid)
    si = ss.getSpaceInformation()
    fraction = min(1.0, res / space.getMaximumExtent())
    si.setStateValidityCheckingResolution(fraction)
    if motions is not None:  # 2-D: motions checked in strides the free grid certifies (_motion.py)
        si.setMotionValidator(motion_validator(motions, res))
    elif dims == 3 and _GRID_MOTIONS[0]:  # OMPL's own states, one Python call a motion (_quad_motion.py)
        si.setMotionValidator(quad_motion_validator(grid, world.low, space.getMaximumExtent() * fraction))
    s0, s1 = si.allocState(), si.allocState()
    for i in range(dims):
        s0[i], s1[i] = float(p0[i]), float(p1[i])
    ss.setStartAndGoalStates(s0, s1)
    algo = {"rrtstar": og.RRTstar, "informed-rrtstar": og.InformedRRTstar, "rrtconnect": og.RRTConnect}[planner](si)
    ss.setPlanner(algo)
    count = [0]
    t0 = time.perf_counter()
    deadline = t0 + limit

    def stop() -> bool:
        count[0] += 1
        return count[0] > n_iter or time.perf_counter() > deadline

    ss.solve(ob.PlannerTerminationCondition(stop))
    if not ss.haveExactSolutionPath():
        raise NotCertifiedError(f"route: OMPL {planner} found no route keeping {r:.3g} m from the obstacles in "
                                f"{min(count[0], n_iter)} iterations")
    if simplify == "ompl":
        ss.simplifySolution()
    path = ss.getSolutionPath()
    pts = np.array([[s[i] for i in range(dims)] for s in path.getStates()], dtype=np.float64)
    if simplify != "ompl":  # 3-D: the same vertices, looked up in Python (_quad_motion.py)
        if dims == 3 or isinstance(grid, ColumnGrid):
            pts = shortcut_3d(pts, grid, world.low, h, res)
        elif motions is not None:  # 2-D: pulled taut with the motion check (_taut.py)
            pts = pull_taut(pts, motion_check(motions, res))
        else:
            pts = shortcut(pts, grid, world.low, h, res)
    seconds = time.perf_counter() - t0
    if dims == 2:  # exact along the segments (not sampled)
        clearance = segment_clearance(world, pts[:-1], pts[1:], envelope=False)
    else:
        dense = densify(pts, res / 4)
        least, k, _ = least_clearance(world, dense, envelope=False)  # exact, the distances where it can be least
        clearance = float(least[k])
    if clearance < r - h * np.sqrt(dims) / 2 - res / 2 - 1e-9:
        raise NotCertifiedError(f"route: OMPL's route dips to {clearance:.3g} m from the obstacles, below {r:.3g} m "
                                "less the grid and motion resolution")
    length = float(np.sum(np.linalg.norm(np.diff(pts, axis=0), axis=1)))
    logger.info("route (%s): %d waypoints, %.3g m, clearance %.3g m, %d iterations, %.3g s", planner, len(pts),
                length, clearance, min(count[0], n_iter), seconds)
    return Route(waypoints=pts, length=length, inflate=r, clearance=clearance, planner=planner,
                 iterations=min(count[0], n_iter), seconds=seconds)
