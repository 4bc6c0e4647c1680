"""Route shortening on the free-space grid: a subsequence of the path with its ends, never longer, whose new
segments are free at the motion resolution; OMPL routes shortened this way keep their inflation."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from aeroprim.planning import Box, Cylinder, World, global_route
from aeroprim.planning._route import densify, free_grid, shortcut


def _forest(seed: int) -> World:
    rng = np.random.default_rng(seed)
    cyl = tuple(Cylinder(rng.uniform(1.5, 8.5, 2), 0.3, z_low=0.0, z_high=3.0) for _ in range(12))
    return World([0, 0, 0], [10, 10, 4], (Box([4.5, 0.0, 0.0], [5.0, 6.0, 4.0]),), cyl)


def _on_grid_free(world: World, inflate: float, a: np.ndarray, b: np.ndarray) -> bool:
    h, free = free_grid(world, inflate)
    pts = densify(np.stack([a, b]), 0.05)
    node = np.floor((pts - world.low) / h + 0.5).astype(int)
    return bool(np.all(free[tuple(node.T)]))


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 50), n=st.integers(2, 12), inflate=st.sampled_from([0.2, 0.4]))
def test_shortcut_keeps_ends_order_and_free_segments(seed: int, n: int, inflate: float) -> None:
    world = _forest(seed)
    rng = np.random.default_rng(seed)
    path = np.concatenate([[[1.0, 1.0, 1.0]], rng.uniform([1, 1, 0.5], [9, 9, 3], (n - 2, 3)), [[9.0, 9.0, 2.0]]])
    h, free = free_grid(world, inflate)
    out = shortcut(path, free, world.low, h, 0.05)
    np.testing.assert_array_equal(out[0], path[0])
    np.testing.assert_array_equal(out[-1], path[-1])
    idx = [int(np.flatnonzero(np.all(path == p, axis=1))[0]) for p in out]
    assert idx == sorted(idx) and len(set(idx)) == len(idx)  # a subsequence
    for (i, a), (j, b) in zip(zip(idx, out, strict=True), zip(idx[1:], out[1:], strict=True), strict=False):
        assert j == i + 1 or _on_grid_free(world, inflate, a, b)  # skipped vertices only over free segments
    length = lambda p: float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1)))  # noqa: E731
    assert length(out) <= length(path) + 1e-9


@settings(max_examples=8, deadline=None)
@given(seed=st.integers(0, 50))
def test_shortcut_routes_keep_their_inflation(seed: int) -> None:
    world = _forest(seed)
    a = global_route(world, [1, 1, 1], [9, 9, 2], inflate=0.35, planner="rrtconnect", rng=seed, simplify="shortcut")
    b = global_route(world, [1, 1, 1], [9, 9, 2], inflate=0.35, planner="rrtconnect", rng=seed, simplify="shortcut")
    np.testing.assert_array_equal(a.waypoints, b.waypoints)  # same seed, same route
    h, _ = free_grid(world, 0.35)
    assert a.clearance >= 0.35 - h * np.sqrt(3) / 2 - 0.025 - 1e-9
