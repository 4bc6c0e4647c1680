"""OMPL's motion check on the 2-D free grid, in strides the grid certifies free instead of one state per resolution.

OMPL's discrete motion validator calls the Python validity callback at states at most ``resolution`` apart
along a motion (about 60 for a 3 m motion at 5 cm); the route's simplification makes thousands of them.
:class:`GridMotions` gives each node of the free grid (:func:`aeroprim.planning._route.free_bits`) a certified
radius ``D`` (in nodes): every node within chessboard distance ``D`` of it is free. It is the larger of

over blocks of ``B x B`` nodes (``B`` = 1 and 4, :data:`_SCALES`: the nodes themselves near the obstacles,
blocks far from them, where an erosion of the coarser grid costs less) of the node's block's chessboard distance
``k`` (in blocks, capped) to the nearest block that is not entirely free (outside the grid counts as not free),
``D = (k - 1) B``: the nodes within ``(k - 1) B`` of any node of the block lie in entirely free blocks.

Nearest nodes are ``floor((p - low) / h + 0.5)`` per axis, and two points ``s`` apart have nearest nodes at most
``ceil(s / h)`` apart per axis, so from a point ``p`` whose nearest node has radius ``D`` every point within
``(D - 1e-6) h`` of ``p`` has a free nearest node (the ``1e-6`` of a node absorbs the rounding of the
coordinates). The check strides that far: each landing point is checked like a state (its nearest node free)
and strides again; where the stride would be shorter than ``resolution`` it steps by ``resolution``. A motion
it accepts therefore has every point checked or certified with a free nearest node, at least what the discrete
validator's samples ``resolution`` apart show, and the route keeps the inflation up to the grid and motion
resolution as before (:func:`aeroprim.planning.global_route` re-checks it densely). One byte a node holds
both the node's freedom and its stride (:attr:`GridMotions.codes`), so a step of the check is one look-up.
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from aeroprim.planning._world import World

__all__ = ["GridMotions", "grid_motions", "motion_check", "motion_validator", "node_radius", "own_space_information"]

_CACHE: weakref.WeakKeyDictionary[World, dict[float, GridMotions]] = weakref.WeakKeyDictionary()


def _levels(blocks: NDArray[np.bool_], levels: int) -> NDArray[np.uint8]:
    """Per element of ``blocks``, the erosions by the 3 x 3 square it survives (outside the array counting as
    False), at most ``levels - 1``: each erosion separably, on a copy padded with False (no edge to clear)."""
    nx, ny = blocks.shape
    pad = np.zeros((nx + 2, ny + 2), dtype=bool)
    pad[1:-1, 1:-1] = blocks
    level = np.zeros(blocks.shape, dtype=np.uint8)
    for _ in range(levels - 1):
        cols = pad[:, :-2] & pad[:, 1:-1]
        cols &= pad[:, 2:]
        core = cols[:-2] & cols[1:-1]
        core &= cols[2:]
        if not core.any():
            break
        pad[1:-1, 1:-1] = core
        level += core.view(np.uint8)
    return level


def _block_levels(free: NDArray[np.bool_], size: int, levels: int) -> NDArray[np.uint8]:
    """Per ``size x size`` block of ``free`` (the last ones padded with not-free nodes), ``(k - 1) size`` for its
    chessboard distance ``k`` (blocks, at most ``levels``) to the nearest block not entirely free (0 for
    ``k <= 1``): every node within that chessboard distance of any node of the block lies in an entirely free
    block. Shape ``(ceil(nx / size), ceil(ny / size))``."""
    nx, ny = free.shape
    bx, by = -(-nx // size), -(-ny // size)
    pad = np.zeros((bx * size, by * size), dtype=bool)
    pad[:nx, :ny] = free
    rows = pad[0::size].copy()  # a block is entirely free: the AND of its nodes (strided, not a 4-D reduce)
    for k in range(1, size):
        rows &= pad[k::size]
    blocks = rows[:, 0::size].copy()
    for k in range(1, size):
        blocks &= rows[:, k::size]
    level = _levels(blocks, levels)
    level *= size
    return level


def _block_radius(free: NDArray[np.bool_], size: int, levels: int) -> NDArray[np.uint8]:
    """Per node, its block's :func:`_block_levels` (``size = 1``: the erosions the node survives, outside the grid
    not free)."""
    if size == 1:
        return _levels(free, levels)
    level = _block_levels(free, size, levels)
    return np.repeat(np.repeat(level, size, axis=0), size, axis=1)[: free.shape[0], : free.shape[1]]


#: ``(block size, levels)`` of the radii combined by :func:`node_radius` (the finest near obstacles).
_SCALES = ((1, 3), (4, 12))


def node_radius(free: NDArray[np.bool_]) -> NDArray[np.uint8]:
    """Per node of the 2-D grid ``free`` (bool), ``1 + D`` with ``D`` a radius (nodes) such that every node within
    chessboard distance ``D`` is free; 0 where the node itself is not free. See the module docstring.

    The largest of the scales' radii (:func:`_block_radius`), each coarser scale's blocks widened along y once and
    maxed into every ``size``-th row (not repeated along x); 0 where the node is not free without a mask: a node
    that is not free survives no erosion, and its blocks are not entirely free."""
    radius = _block_radius(free, *_SCALES[0])
    ny = free.shape[1]
    for size, levels in _SCALES[1:]:
        wide = np.repeat(_block_levels(free, size, levels), size, axis=1)[:, :ny]  # (blocks along x, ny)
        for k in range(size):
            part = radius[k::size]
            np.maximum(part, wide[: part.shape[0]], out=part)
    radius += free.view(np.uint8)
    return radius


@dataclass(frozen=True, eq=False)
class GridMotions:
    """What the motion check reads: per node of the free grid, whether it is free and how far from it the check
    may stride.

    Attributes
    ----------
    h : float
        Grid spacing (m).
    low : tuple of float
        The grid's first node (m).
    ny : int
        Nodes along y.
    codes : bytes
        Per node (C order): 0 when the node is not free, else ``1 + D`` (:func:`node_radius`).
    strides : tuple of float
        The certified stride (m) for each code: ``(D - 1e-6) h``, 0 for ``D = 0`` (and for code 0).
    """

    h: float
    low: tuple[float, float]
    ny: int
    codes: bytes
    strides: tuple[float, ...]

    @classmethod
    def build(cls, world: World, inflate: float) -> GridMotions:
        """For ``world``'s free grid at ``inflate`` (2-D)."""
        from aeroprim.planning._route import free_bits_and_grid

        grid, free = free_bits_and_grid(world, inflate)
        codes = node_radius(free)
        top = max(size * (levels - 1) for size, levels in _SCALES)
        strides = (0.0, 0.0, *(((d - 1e-6) * grid.h) for d in range(1, top + 1)))
        return cls(h=grid.h, low=(float(world.low[0]), float(world.low[1])), ny=grid.shape[1],
                   codes=codes.tobytes(), strides=strides)


def grid_motions(world: World, inflate: float) -> GridMotions:
    """:meth:`GridMotions.build`, cached per world and inflation."""
    per_world = _CACHE.setdefault(world, {})
    key = round(float(inflate), 9)
    hit = per_world.get(key)
    if hit is None:
        hit = per_world[key] = GridMotions.build(world, inflate)
    return hit


_CLASS: list[Any] = []


def own_space_information(dims: int) -> tuple[Any, Any]:
    """``(space information, space)``: a unit-box ``RealVectorStateSpace(dims)`` and its own
    ``ompl.base.SpaceInformation``, for a motion validator to be made over (so that it does not keep the route's
    space information alive, nor the route's it); keep both alive as long as the validator's class."""
    from ompl import base as ob

    space = ob.RealVectorStateSpace(dims)
    bounds = ob.RealVectorBounds(dims)
    bounds.setLow(0.0)
    bounds.setHigh(1.0)
    space.setBounds(bounds)
    return ob.SpaceInformation(space), space


def motion_validator(grid: GridMotions, resolution: float) -> Any:
    """An ``ompl.base.MotionValidator`` checking 2-D motions on ``grid`` (see the module docstring).

    It is made over a space information of its own, not the route's (the validator keeps the one it is made
    with alive and the route's keeps the validator: made over the route's, neither would ever be freed).
    """
    if not _CLASS:
        from ompl import base as ob

        owner, space = own_space_information(2)

        class _GridMotionValidator(ob.MotionValidator):
            def __init__(self, grid: GridMotions, resolution: float) -> None:
                super().__init__(owner)
                self._check = _checker(grid, resolution)

            def checkMotion(self, s1: Any, s2: Any, *rest: Any) -> bool:  # OMPL names it
                if rest:  # the variant reporting the last valid state: not used by RRT-Connect or the simplifier
                    raise NotImplementedError("checkMotion with lastValid")
                return self._check(s1[0], s1[1], s2[0], s2[1])

        _CLASS.append((_GridMotionValidator, owner, space))
    return _CLASS[0][0](grid, resolution)


def motion_check(grid: GridMotions, resolution: float) -> Any:
    """``check(x0, y0, x1, y1) -> bool``: the motion check :func:`motion_validator`'s validator makes, as a Python
    function (for :func:`aeroprim.planning._taut.pull_taut`); its answers kept per motion."""
    return _checker(grid, resolution)


def _checker(grid: GridMotions, resolution: float) -> Any:
    """``check(x0, y0, x1, y1) -> bool`` for the motion ``(x0, y0) -> (x1, y1)`` on ``grid``.

    The walk is in grid units (``(p - low) / h``): a landing point's nearest node is its coordinates plus a half,
    truncated (they are positive inside the grid), as for a state; the strides are the codes' in nodes (at least
    ``resolution``). Answers are kept per motion (its four coordinates, in order): OMPL's simplifier asks about
    15 % of a route's motions again (1,642 of 10,622 on 40 benchmark forests)."""
    codes = grid.codes
    lx, ly = grid.low
    inv = 1.0 / grid.h
    res = float(resolution) * inv
    steps = tuple(st * inv if st * inv > res else res for st in grid.strides)  # nodes: the stride, at least res
    ny = grid.ny

    seen: dict[tuple[float, float, float, float], bool] = {}

    def check(x0: float, y0: float, x1: float, y1: float) -> bool:
        key = (x0, y0, x1, y1)
        hit = seen.get(key)
        if hit is not None:
            return hit
        ok = True
        gx1, gy1 = (x1 - lx) * inv, (y1 - ly) * inv
        if not codes[int(gx1 + 0.5) * ny + int(gy1 + 0.5)]:
            ok = False
        else:
            gx, gy = (x0 - lx) * inv + 0.5, (y0 - ly) * inv + 0.5
            dx, dy = gx1 + 0.5 - gx, gy1 + 0.5 - gy
            length = math.sqrt(dx * dx + dy * dy)
            if length > 0.0:
                ux, uy = dx / length, dy / length
                t = 0.0
                while True:
                    c = codes[int(gx + ux * t) * ny + int(gy + uy * t)]
                    if not c:
                        ok = False
                        break
                    t += steps[c]
                    if t >= length:
                        break
        seen[key] = ok
        return ok

    return check
