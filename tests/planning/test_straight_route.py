"""The straight route's check decides and reports, in 3-D, what evaluating every sample of the segment gives (a
coarse look first, then the exact least clearance of the samples), in 2-D the exact least over the whole segment
(planning/_clearance.py segment_clearance)."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from aeroprim.planning import Box, Cylinder, World
from aeroprim.planning._clearance import segment_clearance
from aeroprim.planning._route import densify
from aeroprim.planning._route_plan import straight_route


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 10_000), dims=st.sampled_from([2, 3]), n_obstacles=st.integers(0, 8),
       inflate=st.floats(0.0, 1.0))
def test_straight_route_is_the_check_of_every_sample(seed: int, dims: int, n_obstacles: int, inflate: float) -> None:
    rng = np.random.default_rng(seed)
    high = np.array([10.0, 10.0, 4.0][:dims])
    boxes = tuple(Box(lo, lo + rng.uniform(0.2, 1.5, dims)) for lo in rng.uniform(0, high - 1, (n_obstacles, dims)))
    z = {} if dims == 2 else {"z_low": 0.0, "z_high": 3.0}
    cyls = tuple(Cylinder(c, 0.3, **z) for c in rng.uniform(1, 9, (n_obstacles // 2, 2)))
    world = World(np.zeros(dims), high, boxes, cyls)
    a, b = rng.uniform(0.1, high - 0.1), rng.uniform(0.1, high - 0.1)
    pts = densify(np.stack([a, b]), 0.02)
    every = float(np.min(np.minimum(world.signed_distance(pts), world.bounds_distance(pts))))
    route = straight_route(world, a, b, inflate)
    if dims == 2:
        exact = segment_clearance(world, a[None], b[None])
        assert exact <= every + 1e-12
        assert (route is None) == (exact < inflate)
        if route is not None:
            assert route.clearance == exact
            np.testing.assert_array_equal(route.waypoints, np.stack([a, b]))
        return
    if every < inflate:
        assert route is None
    else:
        assert route is not None and route.clearance == every
        np.testing.assert_array_equal(route.waypoints, np.stack([a, b]))
