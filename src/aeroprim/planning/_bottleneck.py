"""The tightest passage between two points: the bottleneck of the widest path, to say why a plan is refused.

On the signed-distance grid (:func:`aeroprim.planning._route.distance_grid`), neighbouring nodes (8- or
26-connected) are joined by an edge whose width is the smaller clearance of its ends. The path between two
nodes that maximizes its smallest width runs along the *maximum* spanning tree (a classical property of
spanning trees), so SciPy's ``minimum_spanning_tree`` on ``C - width`` and a breadth-first walk of the tree give
it; its narrowest edge is the tightest passage any route must go through (to the grid's resolution).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from aeroprim.planning._world import World

__all__ = ["Bottleneck", "tightest_passage"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Bottleneck:
    """The narrowest place on the widest path.

    Attributes
    ----------
    clearance : float
        Its clearance from the obstacles and the envelope (m): a passage ``2 clearance`` wide.
    where : ndarray, shape (dims,)
    """

    clearance: float
    where: FloatArray


def tightest_passage(world: World, start: FloatArray, goal: FloatArray) -> Bottleneck:
    """The bottleneck of the widest path from ``start`` to ``goal`` through ``world``; see the module.

    Parameters
    ----------
    world : World
    start, goal : ndarray, shape (dims,)

    Returns
    -------
    Bottleneck
    """
    import scipy.sparse
    from scipy.sparse.csgraph import breadth_first_order, minimum_spanning_tree

    from aeroprim.planning._route import distance_grid

    h, sd = distance_grid(world)
    axes = [world.low[i] + h * np.arange(sd.shape[i]) for i in range(world.dims)]
    nodes = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, world.dims)
    width = np.minimum(sd.ravel(), world.bounds_distance(nodes))
    idx = np.arange(width.size).reshape(sd.shape)
    rows, cols, vals = [], [], []
    top = float(np.max(width[np.isfinite(width)])) + 1.0
    for off in itertools.product((-1, 0, 1), repeat=world.dims):
        if off <= (0,) * world.dims:  # each undirected edge once
            continue
        src = idx[tuple(slice(max(0, -o), sd.shape[d] - max(0, o)) for d, o in enumerate(off))]
        dst = idx[tuple(slice(max(0, o), sd.shape[d] + min(0, o)) for d, o in enumerate(off))]
        rows.append(src.ravel())
        cols.append(dst.ravel())
        vals.append(top - np.minimum(width[src.ravel()], width[dst.ravel()]) + 1e-9)
    graph = scipy.sparse.coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                                    shape=(width.size, width.size)).tocsr()
    tree = minimum_spanning_tree(graph)
    tree = tree + tree.T

    def node(p: FloatArray) -> int:
        k = np.clip(np.rint((p - world.low) / h).astype(int), 0, np.array(sd.shape) - 1)
        return int(np.ravel_multi_index(tuple(k), sd.shape))

    a, b = node(start), node(goal)
    _, pred = breadth_first_order(tree, a, directed=False, return_predecessors=True)
    path = [b]
    while path[-1] != a and pred[path[-1]] >= 0:
        path.append(int(pred[path[-1]]))
    if path[-1] != a:  # not connected on the grid: the start or goal is enclosed
        k = b
        return Bottleneck(clearance=float(min(width[a], width[b])), where=nodes[k])
    on = np.array(path[::-1])
    inner = on[1:-1] if on.size > 2 else on
    k = int(inner[np.argmin(width[inner])])
    return Bottleneck(clearance=float(width[k]), where=nodes[k])
