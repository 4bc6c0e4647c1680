"""The tightest passage in 3-D, bounded: the widest path's bottleneck by bisection on connected components.

:func:`aeroprim.planning._bottleneck.tightest_passage` builds the grid's whole graph (26 neighbours a node) and
its maximum spanning tree; on a RotorPy forest's 1.7 million nodes that is tens of millions of edges. Here the
distance grid is subsampled (every ``stride``-th node on each axis, the least stride keeping at most
``max_nodes`` nodes), and the bottleneck is the largest clearance ``c`` among the nodes' values for which the
start's and the goal's nodes are connected (26-connectivity, ``scipy.ndimage.label``) through nodes of
clearance at least ``c`` (the two ends always included): a bisection over the sorted values, about 20 labelings.
Where: a node of clearance ``c`` in the joined component next to the start's component one value higher.
On the same grid (stride 1) the clearance is the spanning tree's whenever the ends are wider than the passage
(``tests/planning/test_quad_passage.py``).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from aeroprim.planning._bottleneck import Bottleneck
from aeroprim.planning._world import World

__all__ = ["bounded_tightest_passage"]

FloatArray = NDArray[np.float64]


def bounded_tightest_passage(world: World, start: FloatArray, goal: FloatArray, *,
                             max_nodes: int = 200_000) -> Bottleneck:
    """The bottleneck of the widest path from ``start`` to ``goal`` on at most ``max_nodes`` grid nodes.

    Parameters
    ----------
    world : World
    start, goal : ndarray, shape (dims,)
    max_nodes : int

    Returns
    -------
    Bottleneck
    """
    from scipy import ndimage

    from aeroprim.planning._route import distance_grid

    h, sd = distance_grid(world)
    stride = 1
    while math.prod(-(-n // stride) for n in sd.shape) > max_nodes:
        stride += 1
    sub = sd[tuple(slice(None, None, stride) for _ in sd.shape)]
    hs = h * stride
    axes = [world.low[i] + hs * np.arange(sub.shape[i]) for i in range(world.dims)]
    nodes = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1)
    width = np.minimum(sub, world.bounds_distance(nodes.reshape(-1, world.dims)).reshape(sub.shape))

    def node(p: FloatArray) -> tuple[int, ...]:
        return tuple(np.clip(np.rint((np.asarray(p) - world.low) / hs).astype(int), 0, np.array(sub.shape) - 1))

    a, b = node(start), node(goal)
    structure = np.ones((3,) * world.dims, dtype=bool)

    def components(c: float) -> NDArray[np.int32]:
        mask = width >= c
        mask[a] = mask[b] = True
        lab, _ = ndimage.label(mask, structure=structure)
        return np.asarray(lab)

    values = np.unique(width[np.isfinite(width)])
    lo, hi = 0, values.size - 1  # connected at values[lo] (the least: every node); find the last connected
    lab = components(float(values[lo]))
    if lab[a] != lab[b]:  # enclosed even through everything
        return Bottleneck(clearance=float(min(width[a], width[b])), where=nodes[b].copy())
    while lo < hi:
        mid = (lo + hi + 1) // 2
        lab = components(float(values[mid]))
        if lab[a] == lab[b]:
            lo = mid
        else:
            hi = mid - 1
    c = float(values[lo])
    joined = components(c)
    if lo + 1 < values.size:
        above = components(float(values[lo + 1]))
        near = ndimage.binary_dilation(above == above[a], structure=structure)
        cand = np.argwhere((joined == joined[a]) & (width == c) & near)
    else:
        cand = np.argwhere((joined == joined[a]) & (width == c))
    k = tuple(cand[0]) if cand.size else b
    return Bottleneck(clearance=c, where=nodes[k].copy())
