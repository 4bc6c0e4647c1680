"""The bounded 3-D tightest passage: on the same grid it is the spanning tree's bottleneck; on a RotorPy-sized
world it keeps to its node budget and names the gap of a wall."""

from __future__ import annotations

import numpy as np
import pytest

from aeroprim.planning import Box, World
from aeroprim.planning._bottleneck import tightest_passage
from aeroprim.planning._quad_passage import bounded_tightest_passage


@pytest.mark.parametrize("boxes", [((1.0, 0.0, 0.4, 0.8), (1.0, 1.1, 0.4, 0.9)), ((1.2, 0.0, 0.3, 1.6),)])
def test_on_the_full_grid_it_is_the_spanning_trees_bottleneck(boxes: tuple[tuple[float, ...], ...]) -> None:
    """Walls across a 3 x 2 x 1 m world (201 x 134 x 67 nodes), the ends wider than the passage."""
    obstacles = tuple(Box([x, y, 0.0], [x + w, y + d, 1.0]) for x, y, w, d in boxes)
    world = World([0, 0, 0], [3.0, 2.0, 1.0], obstacles, name="boxes")
    start, goal = np.array([0.3, 1.0, 0.5]), np.array([2.7, 1.0, 0.5])
    mine = bounded_tightest_passage(world, start, goal, max_nodes=10**9)
    tree = tightest_passage(world, start, goal)
    assert mine.clearance == tree.clearance
    np.testing.assert_allclose(mine.where, tree.where)


def test_a_forest_sized_wall_names_its_gap_on_a_bounded_grid() -> None:
    gap = 0.4
    a, b, c, d = 5 - gap / 2, 5 + gap / 2, 1.5 - gap / 2, 1.5 + gap / 2
    world = World([0, 0, 0], [10, 10, 4], (Box([4.8, 0, 0], [5.2, a, 4]), Box([4.8, b, 0], [5.2, 10, 4]),
                                            Box([4.8, a, 0], [5.2, b, c]), Box([4.8, a, d], [5.2, b, 4])),
                  name="wall10")
    got = bounded_tightest_passage(world, np.array([1.0, 5.0, 1.5]), np.array([9.0, 5.0, 1.5]), max_nodes=50_000)
    assert abs(2 * got.clearance - gap) < 0.2
    assert 4.6 <= got.where[0] <= 5.4 and abs(got.where[1] - 5.0) < 0.4 and abs(got.where[2] - 1.5) < 0.4
