"""The 3-D free grid's boxes marked slab by slab, all boxes at once: the same nodes as one box at a time.

:func:`aeroprim.planning._route.free_bits` marks each obstacle's window (its bounding box widened by the
inflation ``r``) with the exact test of :func:`aeroprim.planning._route._clear`: a node is clear of a box when
``(sq_x + sq_y) + sq_z >= r2``, each ``sq`` the square of the node's distance outside the box along one axis.
In a 10 x 10 x 4 m RotorPy forest that is 40 windows of about 24 x 24 x 65 nodes, and the per-box Python and
numpy call overhead is most of the 2.3 ms a new world's grid takes.

Along ``z`` the test only adds ``sq_z``, which is ``0.0`` on every slab inside the box's height (``x + 0.0`` is
``x`` exactly for ``x >= 0``) and grows outside it. So the nodes a set of boxes blocks on one slab (one ``z``)
are a 2-D pattern fixed by the boxes whose window holds that slab and their ``sq_z`` there; slabs with the same
boxes and values (a forest's trees over their whole height, all but a few cap slabs) share one pattern.
:func:`mark_boxes_3d` computes each distinct pattern once, for all its boxes at once (their ``x``-``y``
windows padded to one size, a padded node outside a box's own window never marked), and clears it on every slab
it holds: the same floating-point operations on the same nodes as the box-by-box loop, so the same grid
(tested node for node).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from aeroprim.planning._world import Box, Cylinder, World

__all__ = ["mark_boxes_3d"]

FloatArray = NDArray[np.float64]
#: Largest ``x`` or ``y`` window (nodes) of a box marked here; larger ones are left to the loop.
_SMALL = 48
#: Most distinct slab patterns computed here; beyond, every box is left to the loop.
_MAX_PATTERNS = 64


def _window(lo: FloatArray, hi: FloatArray, ax: FloatArray, r: float, h: float) -> tuple[NDArray[np.intp],
                                                                                           NDArray[np.intp]]:
    """First and one-past-last node of each box's window along one axis, as free_bits computes them."""
    a = np.maximum(np.floor((lo - r - ax[0]) / h).astype(np.intp), 0)
    b = np.minimum(np.ceil((hi + r - ax[0]) / h).astype(np.intp) + 1, ax.size)
    return a, b


def mark_boxes_3d(free: NDArray[np.bool_], axes: list[FloatArray], world: World, r: float, r2: float,
                  h: float) -> tuple[Box | Cylinder, ...]:
    """Clear in the 3-D grid ``free`` (nx, ny, nz) the nodes closer than ``r`` to the world's small boxes;
    returns the obstacles left to the box-by-box loop (the cylinders, the boxes whose ``x`` or ``y`` window is
    longer than :data:`_SMALL` nodes, and every box for ``r <= 0`` or more than :data:`_MAX_PATTERNS` patterns).

    Parameters
    ----------
    free : ndarray of bool, shape (nx, ny, nz)
        The grid over ``axes``, marked in place (``False``: blocked).
    axes : list of 3 ndarray
        The nodes' coordinates along each axis (:func:`aeroprim.planning._route.grid_axes`).
    world : World
        3-D.
    r, r2 : float
        The inflation and the least double whose square root is at least ``r``.
    h : float
        Grid spacing.

    Returns
    -------
    tuple of Box or Cylinder
    """
    rest: list[Box | Cylinder] = list(world.cylinders)
    if world.dims != 3 or r <= 0.0 or not world.boxes:
        return (*world.boxes, *world.cylinders)
    low = np.array([b.low for b in world.boxes], dtype=np.float64)  # (K, 3)
    high = np.array([b.high for b in world.boxes], dtype=np.float64)
    c, hw = 0.5 * (low + high), 0.5 * (high - low)  # as _clear computes them, box by box
    win = [_window(low[:, i], high[:, i], axes[i], r, h) for i in range(3)]
    span = [b - a for a, b in win]
    small = (span[0] <= _SMALL) & (span[1] <= _SMALL) & (span[0] > 0) & (span[1] > 0) & (span[2] > 0)
    empty = (span[0] <= 0) | (span[1] <= 0) | (span[2] <= 0)  # the loop skips these too
    big = ~small & ~empty
    keep = np.flatnonzero(small)
    if keep.size == 0:
        return (*(world.boxes[k] for k in np.flatnonzero(big)), *rest)
    (a0, _), (a1, _), (a2, b2) = ((a[keep], b[keep]) for a, b in win)
    n0, n1 = span[0][keep], span[1][keep]
    w0, w1 = int(n0.max()), int(n1.max())
    i0 = a0[:, None] + np.arange(w0)  # (K, W0), padded past each box's window
    i1 = a1[:, None] + np.arange(w1)
    in0 = np.arange(w0) < n0[:, None]
    in1 = np.arange(w1) < n1[:, None]
    i0 = np.minimum(i0, axes[0].size - 1)
    i1 = np.minimum(i1, axes[1].size - 1)
    ck, hk = c[keep], hw[keep]
    sq0 = np.square(np.maximum(np.abs(axes[0][i0] - ck[:, 0:1]) - hk[:, 0:1], 0.0))  # (K, W0)
    sq1 = np.square(np.maximum(np.abs(axes[1][i1] - ck[:, 1:2]) - hk[:, 1:2], 0.0))
    xy = sq0[:, :, None] + sq1[:, None, :]  # (K, W0, W1): the first two axes summed, as _clear sums them
    inside = in0[:, :, None] & in1[:, None, :]
    nodes = i0[:, :, None] * axes[1].size + i1[:, None, :]
    # per slab z: the boxes whose window holds it and their sq_z there; runs of equal slabs share a pattern
    nz = axes[2].size
    z0, z1 = int(a2.min()), int(b2.max())
    zs = axes[2][z0:z1]
    sqz = np.square(np.maximum(np.abs(zs[None, :] - ck[:, 2:3]) - hk[:, 2:3], 0.0))  # (K, Z)
    held = (np.arange(z0, z1)[None, :] >= a2[:, None]) & (np.arange(z0, z1)[None, :] < b2[:, None])
    same = np.all(held[:, 1:] == held[:, :-1], axis=0) & np.all(~held[:, 1:] | (sqz[:, 1:] == sqz[:, :-1]), axis=0)
    starts = np.concatenate([[0], np.flatnonzero(~same) + 1])
    if starts.size > _MAX_PATTERNS:
        return (*world.boxes, *world.cylinders)
    stops = np.append(starts[1:], z1 - z0)
    if not free.flags.c_contiguous:
        raise ValueError("free: expected a C-contiguous grid (it is marked through a reshaped view)")
    flat = np.empty(axes[0].size * axes[1].size, dtype=bool)
    columns = free.reshape(flat.size, nz)  # a view: node (i, j, k) is columns[i * ny + j, k]
    for start, stop in zip(starts.tolist(), stops.tolist(), strict=True):
        boxes = np.flatnonzero(held[:, start])
        if boxes.size == 0:
            continue
        vals = sqz[boxes, start]
        every = boxes.size == keep.size  # a forest's trees over their common height: no copies
        xb, ib, nb = (xy, inside, nodes) if every else (xy[boxes], inside[boxes], nodes[boxes])
        blocked = ~((xb + vals[:, None, None]) >= r2) & ib
        flat.fill(False)
        flat[nb[blocked]] = True
        columns[np.flatnonzero(flat), z0 + start : z0 + stop] = False  # free &= clear, on the blocked columns
    return (*(world.boxes[k] for k in np.flatnonzero(big)), *rest)
