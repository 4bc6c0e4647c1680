"""The inflated free-space grid OMPL reads: obstacle by obstacle, equal to the full signed-distance grid."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from aeroprim.planning import Box, Cylinder, World
from aeroprim.planning._route import distance_grid, free_bits_and_grid, free_grid


@st.composite
def worlds(draw: st.DrawFn) -> World:
    dims = draw(st.sampled_from([2, 3]))
    high = np.array([draw(st.floats(2.0, 8.0)) for _ in range(dims)])
    boxes, cyls = [], []
    for _ in range(draw(st.integers(0, 5))):
        lo = np.array([draw(st.floats(-1.0, float(h))) for h in high])
        size = np.array([draw(st.floats(0.05, 2.0)) for _ in range(dims)])
        boxes.append(Box(lo, lo + size))
    for _ in range(draw(st.integers(0, 3))):
        c = [draw(st.floats(0.0, float(high[0]))), draw(st.floats(0.0, float(high[1])))]
        z = {} if dims == 2 else {"z_low": draw(st.floats(-0.5, 1.0)), "z_high": draw(st.floats(1.5, 3.0))}
        cyls.append(Cylinder(c, draw(st.floats(0.05, 1.0)), **z))
    return World(np.zeros(dims), high, tuple(boxes), tuple(cyls))


@settings(max_examples=25, deadline=None)
@given(world=worlds(), inflate=st.floats(0.0, 0.8))
def test_free_grid_is_the_distance_grid_thresholded(world: World, inflate: float) -> None:
    h, free = free_grid(world, inflate)
    h2, sd = distance_grid(world)
    assert h == h2
    np.testing.assert_array_equal(free, sd >= inflate)


@settings(max_examples=15, deadline=None)
@given(world=worlds(), inflate=st.floats(0.0, 0.8))
def test_free_bits_and_grid_marked_or_kept_are_the_thresholded_grid(world: World, inflate: float) -> None:
    _, sd = distance_grid(world)
    first_bits, first = free_bits_and_grid(world, inflate)  # marked now: the scratch buffer
    np.testing.assert_array_equal(first, sd >= inflate)
    np.testing.assert_array_equal(first_bits.unpack(), sd >= inflate)
    kept_bits, kept = free_bits_and_grid(world, inflate)  # kept: unpacked
    assert kept_bits is first_bits
    np.testing.assert_array_equal(kept, sd >= inflate)



@settings(max_examples=20, deadline=None)
@given(dims=st.sampled_from([2, 3]), k=st.integers(0, 30), lo=st.integers(20, 60), size=st.integers(1, 40),
       cyl=st.booleans())
def test_free_grid_matches_on_nodes_exactly_at_the_inflation(dims: int, k: int, lo: int, size: int,
                                                             cyl: bool) -> None:
    """Obstacle faces on grid nodes and an inflation of whole cells: many nodes at exactly ``inflate``."""
    h = 4.0 / 200
    a, b = lo * h, (lo + size) * h
    high = np.array([4.0, 4.0, 0.4][:dims])  # thin in z: a grid of 201 x 201 x 21 nodes
    zl, zh = 5 * h, 12 * h
    if cyl:
        z = {} if dims == 2 else {"z_low": zl, "z_high": zh}
        obstacle: Box | Cylinder = Cylinder([0.5 * (a + b)] * 2, 0.5 * (b - a), **z)
        world = World(np.zeros(dims), high, (), (obstacle,))
    else:
        world = World(np.zeros(dims), high, (Box([a, a, zl][:dims], [b, b, zh][:dims]),))
    h1, free = free_grid(world, k * h)
    _, sd = distance_grid(world)
    assert h1 == h
    np.testing.assert_array_equal(free, sd >= k * h)
