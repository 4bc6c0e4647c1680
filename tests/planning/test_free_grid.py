"""The inflated free-space grid OMPL reads: obstacle by obstacle, equal to the full signed-distance grid."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from aeroprim.planning import Box, Cylinder, World
from aeroprim.planning._route import distance_grid, free_grid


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
