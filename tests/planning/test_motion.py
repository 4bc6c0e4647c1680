"""OMPL's 2-D motion check in strides the free grid certifies: a stride never passes a blocked node, a motion
through free space is accepted, one through an obstacle refused, and the routes keep their inflation."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import ndimage

from aeroprim.planning import World, global_route, random_forest
from aeroprim.planning._motion import _SCALES, GridMotions, _block_radius, _checker, node_radius
from aeroprim.planning._route import densify, free_bits


def _forest(seed: int) -> World:
    return random_forest([0, 0], [12, 12], 25, keep_clear=[[1, 1], [11, 11]], clear_radius=1.2, rng=seed)


def _free_node(grid: GridMotions, free: np.ndarray, p: np.ndarray) -> bool:
    i, j = (int((p[k] - grid.low[k]) / grid.h + 0.5) for k in (0, 1))
    return bool(free[i, j])


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 5), u=st.floats(0.0, 1.0), v=st.floats(0.0, 1.0), angle=st.floats(0.0, 2 * np.pi),
       frac=st.floats(0.0, 1.0))
def test_every_point_within_a_stride_has_a_free_nearest_node(seed: int, u: float, v: float, angle: float,
                                                              frac: float) -> None:
    world = _forest(seed)
    grid = GridMotions.build(world, 0.4)
    free = free_bits(world, 0.4).unpack()
    p = world.low + 0.6 + np.array([u, v]) * (world.high - world.low - 1.2)
    i, j = (int((p[k] - grid.low[k]) / grid.h + 0.5) for k in (0, 1))
    code = grid.codes[i * grid.ny + j]
    assert bool(code) == bool(free[i, j])
    stride = grid.strides[code]
    if stride <= 0.0:
        return
    q = p + frac * stride * np.array([np.cos(angle), np.sin(angle)])
    assert _free_node(grid, free, q)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 30), n=st.integers(3, 70), m=st.integers(3, 70), density=st.floats(0.0, 0.3))
def test_a_nodes_radius_holds_only_free_nodes(seed: int, n: int, m: int, density: float) -> None:
    """Every node within chessboard distance D of a node of code 1 + D is free, and D is the exact distance less
    one near the blocked nodes (up to the finest scale's cap), never more than it anywhere."""
    rng = np.random.default_rng(seed)
    free = rng.random((n, m)) >= density
    codes = node_radius(free)
    assert np.array_equal(codes > 0, free)
    padded = np.zeros((n + 2, m + 2), dtype=bool)
    padded[1:-1, 1:-1] = free
    exact = ndimage.distance_transform_cdt(padded, metric="chessboard")[1:-1, 1:-1]  # to a blocked or outside node
    d = codes.astype(int) - 1
    assert np.all(d[free] <= exact[free] - 1)  # within D: free (the exact distance is the nearest blocked node)
    assert np.all(d[free] >= np.minimum(exact[free], 3) - 1)  # the nodes' own distance up to the finest cap


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 30), n=st.integers(1, 70), m=st.integers(1, 70), density=st.floats(0.0, 0.5))
def test_node_radius_is_the_largest_scale_radius(seed: int, n: int, m: int, density: float) -> None:
    """The codes are 1 + the largest of the scales' per-node radii on free nodes, 0 on the others, exactly."""
    free = np.random.default_rng(seed).random((n, m)) >= density
    want = np.max([_block_radius(free, size, levels) for size, levels in _SCALES], axis=0) + free
    want[~free] = 0
    np.testing.assert_array_equal(node_radius(free), want)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 5), a=st.tuples(st.floats(0.5, 11.5), st.floats(0.5, 11.5)),
       b=st.tuples(st.floats(0.5, 11.5), st.floats(0.5, 11.5)))
def test_the_check_agrees_with_a_dense_one(seed: int, a: tuple[float, float], b: tuple[float, float]) -> None:
    world = _forest(seed)
    grid = GridMotions.build(world, 0.4)
    free = free_bits(world, 0.4).unpack()
    check = _checker(grid, 0.05)
    pa, pb = np.array(a), np.array(b)
    if not _free_node(grid, free, pa):
        return  # OMPL checks motions from valid states only
    dense = densify(np.stack([pa, pb]), 0.002)
    all_free = all(_free_node(grid, free, p) for p in dense)
    got = check(*pa, *pb)
    if all_free:
        assert got  # every point free: every point the check lands on is free
    # the check lands on points at most 0.05 m apart where it does not stride: a blocked run it accepts is
    # shorter than that, as for OMPL's discrete check
    if got and not all_free:
        blocked = np.array([not _free_node(grid, free, p) for p in dense])
        runs = np.diff(np.flatnonzero(np.diff(np.concatenate([[0], blocked.astype(int), [0]]))))[::2]
        spacing = float(np.linalg.norm(pb - pa)) / (dense.shape[0] - 1)
        assert float(np.max(runs) + 1) * spacing < 0.05 + 1e-9


def test_routes_checked_in_strides_keep_the_inflation() -> None:
    world = random_forest([0, 0], [20, 20], 50, keep_clear=[[1, 1], [19, 19]], clear_radius=1.5, rng=3)
    for seed in range(4):
        route = global_route(world, [1, 1], [19, 19], inflate=0.4, planner="rrtconnect", iterations=1500, rng=seed)
        h = 20 / 200
        clear = float(np.min(world.signed_distance(densify(route.waypoints, 0.005))))
        assert clear >= 0.4 - h * np.sqrt(2) / 2 - 0.05 / 2 - 1e-9
