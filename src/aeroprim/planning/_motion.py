"""OMPL's motion check on the 2-D free grid, in strides the grid certifies free instead of one state per resolution.

OMPL's discrete motion validator calls the Python validity callback at states at most ``resolution`` apart
along a motion (about 60 for a 3 m motion at 5 cm); the route's simplification makes thousands of them.
:class:`GridMotions` groups the free grid (:func:`aeroprim.planning._route.free_bits`) into blocks of ``B x B``
nodes and computes, for each block, its chessboard distance ``k`` (in blocks, capped) to the nearest block
that is not entirely free (outside the grid counts as not free). From a point ``p`` whose nearest node lies
in a block of distance ``k``, every point within ``((k - 1) B - 2) h`` of ``p`` has its nearest node in an
entirely free block (a nearest node moves by at most ``|q - p| / h + 1`` nodes per axis; one more node of
slack for rounding), so the check strides that far: each landing point is checked like a state (its nearest
node free) and strides again; where the stride would be shorter than ``resolution`` it steps by
``resolution``. A motion it accepts therefore has every point checked or certified with a free nearest node,
at least what the discrete validator's samples ``resolution`` apart show, and the route keeps the inflation
up to the grid and motion resolution as before (:func:`aeroprim.planning.global_route` re-checks it densely).
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass
from typing import Any

import numpy as np

from aeroprim.planning._world import World

__all__ = ["GridMotions", "grid_motions", "motion_validator"]

#: Nodes per block side, and the largest distance (in blocks) kept.
_BLOCK = 4
_LEVELS = 12
_CACHE: weakref.WeakKeyDictionary[World, dict[float, GridMotions]] = weakref.WeakKeyDictionary()


@dataclass(frozen=True, eq=False)
class GridMotions:
    """What the motion check reads: the free grid's bits and its blocks' distances.

    Attributes
    ----------
    h : float
        Grid spacing (m).
    low : tuple of float
        The grid's first node (m).
    ny : int
        Nodes along y.
    bits : bytes
        :class:`aeroprim.planning._route.FreeBits`' bits.
    nby : int
        Blocks along y.
    levels : bytes
        Per block (C order), its chessboard distance in blocks to the nearest block not entirely free, at most
        :data:`_LEVELS` (0: the block is not entirely free).
    strides : tuple of float
        The certified stride (m) for each level.
    """

    h: float
    low: tuple[float, float]
    ny: int
    bits: bytes
    nby: int
    levels: bytes
    strides: tuple[float, ...]

    @classmethod
    def build(cls, world: World, inflate: float) -> GridMotions:
        """For ``world``'s free grid at ``inflate`` (2-D)."""
        from aeroprim.planning._route import free_bits

        grid = free_bits(world, inflate)
        nx, ny = grid.shape
        free = grid.unpack()
        bx, by = -(-nx // _BLOCK), -(-ny // _BLOCK)
        pad = np.zeros((bx * _BLOCK, by * _BLOCK), dtype=bool)
        pad[:nx, :ny] = free
        rows = pad[0::_BLOCK].copy()  # a block is entirely free: the AND of its nodes (strided, not a 4-D reduce)
        for k in range(1, _BLOCK):
            rows &= pad[k::_BLOCK]
        cur = rows[:, 0::_BLOCK].copy()
        for k in range(1, _BLOCK):
            cur &= rows[:, k::_BLOCK]
        level = cur.astype(np.uint8)
        for _ in range(_LEVELS - 1):  # erode by the 3 x 3 square (separably; outside the grid is not free)
            e = cur.copy()
            e[1:] &= cur[:-1]
            e[:-1] &= cur[1:]
            e[0] = e[-1] = False
            f = e.copy()
            f[:, 1:] &= e[:, :-1]
            f[:, :-1] &= e[:, 1:]
            f[:, 0] = f[:, -1] = False
            if not f.any():
                break
            level += f
            cur = f
        strides = tuple(max(0.0, ((k - 1) * _BLOCK - 2) * grid.h) for k in range(_LEVELS + 1))
        return cls(h=grid.h, low=(float(world.low[0]), float(world.low[1])), ny=ny, bits=grid.bits, nby=by,
                   levels=level.tobytes(), strides=strides)


def grid_motions(world: World, inflate: float) -> GridMotions:
    """:meth:`GridMotions.build`, cached per world and inflation."""
    per_world = _CACHE.setdefault(world, {})
    key = round(float(inflate), 9)
    hit = per_world.get(key)
    if hit is None:
        hit = per_world[key] = GridMotions.build(world, inflate)
    return hit


_CLASS: list[Any] = []


def motion_validator(grid: GridMotions, resolution: float) -> Any:
    """An ``ompl.base.MotionValidator`` checking 2-D motions on ``grid`` (see the module docstring).

    It is made over a space information of its own, not the route's (the validator keeps the one it is made
    with alive and the route's keeps the validator: made over the route's, neither would ever be freed).
    """
    if not _CLASS:
        from ompl import base as ob

        space = ob.RealVectorStateSpace(2)
        bounds = ob.RealVectorBounds(2)
        bounds.setLow(0.0)
        bounds.setHigh(1.0)
        space.setBounds(bounds)
        owner = ob.SpaceInformation(space)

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


def _checker(grid: GridMotions, resolution: float) -> Any:
    """``check(x0, y0, x1, y1) -> bool`` for the motion ``(x0, y0) -> (x1, y1)`` on ``grid``."""
    bits, levels, strides = grid.bits, grid.levels, grid.strides
    lx, ly = grid.low
    inv = 1.0 / grid.h
    ny, nby = grid.ny, grid.nby
    res = float(resolution)
    blk = _BLOCK

    def check(x0: float, y0: float, x1: float, y1: float) -> bool:
        i, j = int((x1 - lx) * inv + 0.5), int((y1 - ly) * inv + 0.5)
        n = i * ny + j
        if not bits[n >> 3] >> (~n & 7) & 1:
            return False
        dx, dy = x1 - x0, y1 - y0
        length = math.sqrt(dx * dx + dy * dy)
        if length <= 0.0:
            return True
        ux, uy = dx / length, dy / length
        t = 0.0
        while True:
            x, y = x0 + ux * t, y0 + uy * t
            i, j = int((x - lx) * inv + 0.5), int((y - ly) * inv + 0.5)
            n = i * ny + j
            if not bits[n >> 3] >> (~n & 7) & 1:
                return False
            step = strides[levels[(i // blk) * nby + j // blk]]
            t += step if step > res else res
            if t >= length:
                return True

    return check
