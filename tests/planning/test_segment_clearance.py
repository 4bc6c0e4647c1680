"""The exact least clearance along 2-D segments (planning/_clearance.py segment_clearance, segment_keeps): analytic
cases, never above what the densest sampling finds and within its Lipschitz slack of it, and the decision of
segment_keeps the same as comparing the exact least with the threshold."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aeroprim._errors import ShapeError
from aeroprim.planning import Box, Cylinder, World
from aeroprim.planning._clearance import segment_clearance, segment_keeps
from aeroprim.planning._route import densify


def _seg(world: World, a: list[float], b: list[float], **kw: bool) -> float:
    return segment_clearance(world, np.array([a]), np.array([b]), **kw)


def test_analytic_cases() -> None:
    world = World([-5, -5], [5, 5], (Box([0, 0], [2, 1]),), (Cylinder([-3, 3], 0.5),))
    # through the box along its middle: the deepest point is half the box's height inside
    assert _seg(world, [-1, 0.5], [3, 0.5], envelope=False) == pytest.approx(-0.5, abs=1e-15)
    # through the box diagonally from corner to corner: the centre, 0.5 deep
    assert _seg(world, [0, 0], [2, 1], envelope=False) == pytest.approx(-0.5, abs=1e-15)
    # above the box, parallel to its top face
    assert _seg(world, [-1, 2], [3, 2], envelope=False) == pytest.approx(1.0, abs=1e-15)
    # past the corner (2, 1) along x + y = 4: the corner's distance to the line, sqrt(2) / 2
    assert _seg(world, [4, 0], [0, 4], envelope=False) == pytest.approx(math.sqrt(0.5), abs=1e-15)
    # past the disc: its centre's distance to the segment less the radius
    assert _seg(world, [-4, 1], [-2, 1], envelope=False) == pytest.approx(1.5, abs=1e-15)
    # ending inside the disc, 0.3 from its centre
    assert _seg(world, [-4, 3], [-3.3, 3], envelope=False) == pytest.approx(-0.2, abs=1e-15)
    # the envelope: least at an end
    assert _seg(World([-5, -5], [5, 5]), [4.5, 0], [0, 0]) == pytest.approx(0.5)
    assert _seg(World([-5, -5], [5, 5]), [0, 0], [1, 0], envelope=False) == math.inf
    # a point (zero-length segment): the point's signed distance
    p = np.array([2.7, 1.9])
    assert _seg(world, p.tolist(), p.tolist(), envelope=False) == pytest.approx(float(world.signed_distance(p)))


def test_3d_world_is_refused() -> None:
    world = World([0, 0, 0], [1, 1, 1])
    with pytest.raises(ShapeError, match="2-D"):
        segment_clearance(world, np.zeros((1, 3)), np.ones((1, 3)))
    with pytest.raises(ShapeError, match="2-D"):
        segment_keeps(world, np.zeros(3), np.ones(3), 0.1)


@settings(max_examples=150, deadline=None)
@given(seed=st.integers(0, 100_000), n_boxes=st.integers(0, 12), n_discs=st.integers(0, 4),
       k=st.integers(1, 4), kind=st.sampled_from(["far", "walk", "axis"]), inflate=st.floats(-0.5, 1.0),
       envelope=st.booleans())
def test_exact_least_against_dense_samples(seed: int, n_boxes: int, n_discs: int, k: int, kind: str,
                                           inflate: float, envelope: bool) -> None:
    rng = np.random.default_rng(seed)
    boxes = tuple(Box(lo, lo + rng.uniform(0.2, 1.0, 2)) for lo in rng.uniform(0, 5, (n_boxes, 2)))
    discs = tuple(Cylinder(c, float(rng.uniform(0.1, 0.5))) for c in rng.uniform(0, 6, (n_discs, 2)))
    world = World([0, 0], [6, 6], boxes, discs)
    pts = rng.uniform(-0.5, 6.5, (k + 1, 2))
    if kind == "walk":
        pts = pts[0] + np.cumsum(rng.normal(0, 0.3, (k + 1, 2)), axis=0)
    elif kind == "axis":  # axis-parallel segments, along a box's face when there is one
        axis = int(rng.integers(0, 2))
        pts[:, axis] = pts[0, axis] if n_boxes == 0 else boxes[0].high[axis]
    exact = segment_clearance(world, pts[:-1], pts[1:], envelope=envelope)
    spacing = 5e-4
    dense = densify(pts, spacing)
    sd = world.signed_distance(dense)
    sampled = float(np.min(np.minimum(sd, world.bounds_distance(dense)) if envelope else sd))
    if math.isinf(sampled):
        assert exact == sampled
    else:
        assert exact <= sampled + 1e-12  # every sample is a point of the segments
        assert sampled - exact <= spacing / 2 + 1e-12  # every point is within spacing / 2 of a sample (1-Lipschitz)
    one = segment_clearance(world, pts[:1], pts[1:2])
    assert segment_keeps(world, pts[0], pts[1], inflate) == (one >= inflate)
