"""OMPL global routes on the inflated free space: clearance kept, gaps too narrow refused, reproducible."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aeroprim._errors import NotCertifiedError
from aeroprim.planning import Box, World, global_route, random_forest
from aeroprim.planning._route import densify


def _wall_with_gap(gap: float) -> World:
    """A wall at x in [4, 5] across a 10 x 10 world with an opening of ``gap`` m centred at y = 5."""
    lo, hi = 5.0 - gap / 2, 5.0 + gap / 2
    return World([0, 0], [10, 10], (Box([4, 0], [5, lo]), Box([4, hi], [5, 10])), name="gap")


@pytest.mark.parametrize("planner", ["rrtstar", "informed-rrtstar", "rrtconnect"])
def test_route_keeps_the_inflation_radius(planner: str) -> None:
    world = random_forest([0, 0], [20, 20], 50, keep_clear=[[1, 1], [19, 19]], clear_radius=1.5, rng=3)
    route = global_route(world, [1, 1], [19, 19], inflate=0.4, planner=planner, iterations=600, rng=1)
    np.testing.assert_array_equal(route.waypoints[0], [1, 1])
    np.testing.assert_array_equal(route.waypoints[-1], [19, 19])
    dense = densify(route.waypoints, 0.005)
    h = 20 / 200  # the distance grid's spacing: 200 intervals along the longest side
    assert float(np.min(world.signed_distance(dense))) >= 0.4 - h * np.sqrt(2) / 2 - 0.05 / 2 - 1e-9
    assert route.length >= np.hypot(18, 18) - 1e-9


def test_route_through_a_gap_and_refused_when_it_is_too_narrow() -> None:
    ok = global_route(_wall_with_gap(0.9), [1, 5], [9, 5], inflate=0.4, iterations=1500, rng=0)
    assert float(np.min(_wall_with_gap(0.9).signed_distance(densify(ok.waypoints, 0.005)))) >= 0.4 - 0.06
    with pytest.raises(NotCertifiedError, match="found no route keeping 0.4 m"):
        global_route(_wall_with_gap(0.78), [1, 5], [9, 5], inflate=0.4, iterations=1500, rng=0)


def test_start_inside_the_inflated_obstacles_is_refused() -> None:
    with pytest.raises(NotCertifiedError, match=r"start: \[3.8, 1.0\] is 0.2 m from the nearest obstacle"):
        global_route(_wall_with_gap(2.0), [3.8, 1.0], [9, 5], inflate=0.4, rng=0)


def test_same_seed_same_route() -> None:
    world = random_forest([0, 0], [20, 20], 50, keep_clear=[[1, 1], [19, 19]], clear_radius=1.5, rng=4)
    a = global_route(world, [1, 1], [19, 19], inflate=0.3, iterations=400, time_limit=60, rng=5)
    b = global_route(world, [1, 1], [19, 19], inflate=0.3, iterations=400, time_limit=60, rng=5)
    np.testing.assert_array_equal(a.waypoints, b.waypoints)
    assert a.iterations == 400


def test_round_corners_splits_sharp_turns_and_keeps_the_inflation() -> None:
    import math

    from aeroprim.planning._smooth import round_corners, turn_angles

    world = World([0, 0], [10, 10], (Box([4, 4], [5, 5]),))
    wp = np.array([[1.0, 1.0], [8.0, 1.0], [8.0, 8.0], [2.0, 8.0]])  # two right angles
    out = round_corners(world, wp, 0.3, max_turn=math.radians(30))
    assert np.max(turn_angles(out)) <= math.radians(30) + 1e-9 and out.shape[0] > wp.shape[0]
    np.testing.assert_array_equal(out[[0, -1]], wp[[0, -1]])
    dense = densify(out, 0.01)
    assert float(np.min(np.minimum(world.signed_distance(dense), world.bounds_distance(dense)))) >= 0.3 - 1e-9
    blocked = World([0, 0], [10, 10], (Box([6.5, 1.5], [7.9, 2.9]),))  # fills the corner at (8, 1)
    kept = round_corners(blocked, wp[:3], 0.3, max_turn=math.radians(30))
    np.testing.assert_array_equal(kept, wp[:3])


@settings(max_examples=60, deadline=None)
@given(points=st.lists(st.tuples(st.floats(-5, 15), st.floats(-5, 15), st.floats(0, 4)), min_size=1, max_size=7),
       spacing=st.floats(0.001, 2.0), dims=st.sampled_from([2, 3]))
def test_densify_is_each_segment_split_evenly(points: list[tuple[float, float, float]], spacing: float,
                                               dims: int) -> None:
    w = np.array(points)[:, :dims]
    dense = densify(w, spacing)
    want = [w[:1]]
    for a, b in itertools.pairwise(w):  # the definition, segment by segment
        m = max(1, int(np.ceil(np.linalg.norm(b - a) / spacing)))
        want.append(a + (b - a) * (np.arange(1, m + 1) / m)[:, None])
    np.testing.assert_array_equal(dense, np.concatenate(want))
    assert np.all(np.linalg.norm(np.diff(dense, axis=0), axis=1) <= spacing * (1 + 1e-12))


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(3, 8), turn=st.floats(0.1, 1.2))
def test_round_corners_cuts_keep_the_inflation_and_the_ends(seed: int, n: int, turn: float) -> None:
    from aeroprim.planning._clearance import segment_clearance
    from aeroprim.planning._smooth import round_corners, turn_angles

    rng = np.random.default_rng(seed)
    world = random_forest([0, 0], [12, 12], 12, rng=rng)
    wp = rng.uniform(1, 11, (n, 2))
    out = round_corners(world, wp, 0.2, max_turn=turn)
    np.testing.assert_array_equal(out[[0, -1]], wp[[0, -1]])

    def on_route(p: np.ndarray) -> np.ndarray:  # which input segments p lies on
        d = wp[1:] - wp[:-1]
        t = np.clip(np.sum((p - wp[:-1]) * d, axis=1) / np.sum(d * d, axis=1), 0, 1)
        return np.linalg.norm(wp[:-1] + t[:, None] * d - p, axis=1) <= 1e-9

    for a, b in itertools.pairwise(out):  # along an input segment, or a cut: every point of it keeps 0.2 m
        if not np.any(on_route(a) & on_route(b)):
            assert segment_clearance(world, a[None], b[None]) >= 0.2
    if not np.any(turn_angles(wp) > turn):
        np.testing.assert_array_equal(out, wp)
