"""3-D corner routes: every point keeps the inflation from the boxes and the envelope (sampled every millimetre
against the world's own signed distance), the clearance reported is the exact least where the route is within
the boxes' heights, the route round one box is the analytic shortest with corners at the widened square, the
slab test agrees with the exact segment-box distance, and there is no route where none exists; in 2-D the
clearance is the exact least along the segments."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aeroprim.planning import Box, Cylinder, World, rotorpy_forest
from aeroprim.planning._clearance import _box_segment, segment_clearance
from aeroprim.planning._quad_corners import _EPS, corner_route, meets
from aeroprim.planning._route import densify


def _forest(seed: int, trees: int) -> tuple[World, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    start = np.concatenate([rng.uniform(0.6, 1.6, 2), rng.uniform(0.8, 2.0, 1)])
    goal = np.concatenate([rng.uniform(8.4, 9.4, 2), rng.uniform(0.8, 2.0, 1)])
    return rotorpy_forest(seed, trees, keep_clear=[start, goal], clear_radius=1.0), start, goal


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000), trees=st.integers(5, 40), inflate=st.floats(0.1, 0.5))
def test_every_point_keeps_the_inflation(seed: int, trees: int, inflate: float) -> None:
    world, start, goal = _forest(seed, trees)
    route = corner_route(world, start, goal, inflate)
    if route is None:
        return
    pts = route.waypoints
    assert route.planner == "corners" and pts.shape in ((3, 3), (4, 3))
    np.testing.assert_array_equal(pts[0], start)
    np.testing.assert_array_equal(pts[-1], goal)
    dense = densify(pts, 0.001)
    sd = world.signed_distance(dense)
    assert float(sd.min()) >= inflate
    assert float(world.bounds_distance(dense).min()) >= inflate - 1e-12
    # the trees stand from the ground to 3 m, the route below: the xy shadow's distance is the 3-D one
    assert route.clearance >= inflate and abs(route.clearance - float(sd.min())) < 1e-3
    assert route.length == pytest.approx(float(np.sum(np.linalg.norm(np.diff(pts, axis=0), axis=1))))


def test_round_one_box_the_shortest_route_turns_at_the_widened_square() -> None:
    box = Box([4.75, 4.75, 0.0], [5.25, 5.25, 3.0])
    world = World([0, 0, 0], [10, 10, 4], (box,))
    r = 0.4
    route = corner_route(world, np.array([1.0, 5.0, 1.0]), np.array([9.0, 5.0, 1.0]), r)
    assert route is not None and route.waypoints.shape == (4, 3)
    e = 0.25 + r + _EPS  # the corners: the box's centre -+ its half-width + r + _EPS
    a, b = route.waypoints[1], route.waypoints[2]
    np.testing.assert_allclose(np.abs(a[:2] - 5.0), [e, e], atol=1e-12)
    np.testing.assert_allclose(np.abs(b[:2] - 5.0), [e, e], atol=1e-12)
    assert route.length == pytest.approx(2 * math.hypot(4.0 - e, e) + 2 * e, abs=1e-12)
    np.testing.assert_allclose(route.waypoints[:, 2], 1.0)
    assert route.clearance == pytest.approx(r + _EPS, abs=1e-9)  # at the corners, along the square's sides


def test_a_route_turning_more_than_max_turn_is_not_returned() -> None:
    world = World([0, 0, 0], [10, 10, 4], (Box([4.75, 4.75, 0.0], [5.25, 5.25, 3.0]),))
    s, g = np.array([1.0, 5.0, 1.0]), np.array([9.0, 5.0, 1.0])
    route = corner_route(world, s, g, 0.4)
    assert route is not None
    e = 0.25 + 0.4 + _EPS
    turn = math.atan2(e, 4.0 - e)  # at both corners: from the start's direction to the square's side
    assert corner_route(world, s, g, 0.4, max_turn=turn + 1e-9) is not None
    assert corner_route(world, s, g, 0.4, max_turn=turn - 1e-9) is None


def test_heights_go_linearly_with_the_length_in_xy() -> None:
    world = World([0, 0, 0], [10, 10, 4], (Box([4.75, 4.0, 0.0], [5.25, 6.0, 3.0]),))
    s, g = np.array([1.0, 5.0, 0.8]), np.array([9.0, 5.5, 2.0])
    route = corner_route(world, s, g, 0.3)
    assert route is not None
    xy = route.waypoints[:, :2]
    run = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(xy, axis=0), axis=1))])
    np.testing.assert_allclose(route.waypoints[:, 2], s[2] + run / run[-1] * (g[2] - s[2]), atol=1e-12)


def test_no_route_where_none_has_two_corners_or_none_exists() -> None:
    wall = World([0, 0, 0], [10, 10, 4], (Box([4.0, 0.0, 0.0], [4.5, 10.0, 3.0]),))  # across the envelope
    assert corner_route(wall, np.array([1.0, 5.0, 1.0]), np.array([9.0, 5.0, 1.0]), 0.3) is None
    # a U round the start, open only onto the envelope: no route at all
    u = World(
        [0, 0, 0],
        [10, 10, 4],
        (
            Box([2.0, 3.0, 0.0], [2.5, 7.0, 3.0]),
            Box([0.5, 6.5, 0.0], [2.5, 7.0, 3.0]),
            Box([0.5, 3.0, 0.0], [2.5, 3.5, 3.0]),
        ),
    )
    assert corner_route(u, np.array([1.5, 5.0, 1.0]), np.array([9.0, 5.0, 1.0]), 0.3) is None
    cyl = World([0, 0, 0], [10, 10, 4], (), (Cylinder([5.0, 5.0], 0.3, 0.0, 3.0),))
    assert corner_route(cyl, np.array([1.0, 5.0, 1.0]), np.array([9.0, 5.0, 1.0]), 0.3) is None
    near_floor = World([0, 0, 0], [10, 10, 4], (Box([4.75, 4.75, 0.0], [5.25, 5.25, 3.0]),))
    assert corner_route(near_floor, np.array([1.0, 5.0, 0.2]), np.array([9.0, 5.0, 1.0]), 0.3) is None


_MICRO = st.floats(-2.0, 2.0).map(lambda v: round(v, 6))  # coordinates in micrometres (no subnormal differences)


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 10_000), trees=st.integers(5, 40), inflate=st.floats(0.1, 0.5))
def test_in_2d_the_clearance_is_the_exact_least_along_the_segments(seed: int, trees: int, inflate: float) -> None:
    world3, start, goal = _forest(seed, trees)
    world = World(world3.low[:2], world3.high[:2], tuple(Box(b.low[:2], b.high[:2]) for b in world3.boxes))
    route = corner_route(world, start[:2], goal[:2], inflate)
    if route is None:
        return
    pts = route.waypoints
    assert pts.shape[1] == 2
    exact = segment_clearance(world, pts[:-1], pts[1:], envelope=False)
    assert route.clearance == exact >= inflate
    assert segment_clearance(world, pts[:-1], pts[1:]) >= inflate  # the envelope too


@settings(max_examples=200, deadline=None)
@given(
    p=st.tuples(*[_MICRO] * 4),
    lo=st.tuples(st.floats(-1.0, 0.5), st.floats(-1.0, 0.5)),
    size=st.tuples(st.floats(0.05, 1.0), st.floats(0.05, 1.0)),
)
def test_slab_test_agrees_with_the_exact_distance(
    p: tuple[float, ...], lo: tuple[float, float], size: tuple[float, float]
) -> None:
    a, b = np.array([p[:2]]), np.array([p[2:]])
    rlo = np.array([lo])
    rhi = rlo + np.array([size])
    c, h = 0.5 * (rlo + rhi)[0], 0.5 * (rhi - rlo)[0]
    d = _box_segment(a[0, 0], a[0, 1], b[0, 0] - a[0, 0], b[0, 1] - a[0, 1], c[0], c[1], h[0], h[1])
    hit = bool(meets(a.copy(), b.copy(), rlo, rhi)[0])
    if d > 1e-9:
        assert not hit
    if d < -1e-9:
        assert hit
