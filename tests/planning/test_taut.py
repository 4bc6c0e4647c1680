"""A 2-D route pulled taut with the grid's motion check: its ends exactly, never longer, keeping the inflation up to
the grid and motion resolution (exactly along its segments); around one disc close to the analytic shortest path (two
tangents and an arc); OMPL's 2-D routes shortened this way keep their inflation and are about as short."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from aeroprim.planning import Cylinder, World, global_route, random_forest
from aeroprim.planning._clearance import segment_clearance
from aeroprim.planning._motion import grid_motions, motion_check
from aeroprim.planning._route import free_bits
from aeroprim.planning._taut import _sampled, pull_taut


def _length(p: np.ndarray) -> float:
    return float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1)))


def _keeps(world: World, inflate: float, out: np.ndarray) -> bool:
    """The polyline ``out`` keeps ``inflate`` up to the grid and motion resolution (``h sqrt(2) / 2 + 0.05 / 2``),
    exactly along its segments: what the motion check's acceptance gives (and global_route re-checks)."""
    h = free_bits(world, inflate).h
    least = segment_clearance(world, out[:-1], out[1:], envelope=False)
    return bool(least >= inflate - h * math.sqrt(2) / 2 - 0.025 - 1e-9)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 40))
def test_pulled_routes_keep_ends_never_lengthen_and_pass_the_check(seed: int) -> None:
    world = random_forest([0, 0], [12, 12], 25, keep_clear=[[1, 1], [11, 11]], clear_radius=1.2, rng=seed)
    route = global_route(world, [1, 1], [11, 11], inflate=0.4, planner="rrtconnect", rng=seed, simplify="ompl")
    # a wandering path whose edges the check accepts: OMPL's route, its vertices resampled every 0.3 m
    path = np.array(_sampled([tuple(p) for p in route.waypoints.tolist()], 0.3))
    check = motion_check(grid_motions(world, 0.4), 0.05)
    out = pull_taut(path, check)
    np.testing.assert_array_equal(out[0], path[0])
    np.testing.assert_array_equal(out[-1], path[-1])
    assert _length(out) <= _length(path) + 1e-9
    assert _keeps(world, 0.4, out)


def test_a_path_around_a_disc_pulls_to_the_tangents_and_arc() -> None:
    # a disc of radius 1 at (5, 5), inflated by 0.5: the shortest path from (1, 5) to (9, 5) keeping 1.5 from the
    # centre is two tangents of length sqrt(4^2 - 1.5^2) and an arc of 1.5 (pi - 2 acos(1.5 / 4))
    world = World([0, 0], [10, 10], cylinders=(Cylinder([5.0, 5.0], 1.0),))
    rho, d = 1.5, 4.0
    best = 2 * math.sqrt(d * d - rho * rho) + rho * (math.pi - 2 * math.acos(rho / d))
    path = np.array([[1.0, 5.0], [1.5, 7.0], [3.0, 7.5], [5.0, 8.5], [7.0, 7.5], [8.5, 7.0], [9.0, 5.0]])
    check = motion_check(grid_motions(world, 0.5), 0.05)
    out = pull_taut(path, check, spacing=0.1)
    assert out.shape[0] < path.shape[0]
    h = free_bits(world, 0.5).h
    # a polyline outside the grid's inflated disc (within h sqrt(2) / 2 + resolution of the true one) is no
    # shorter than the tangents and arc around the disc of radius rho - that slack
    slack = h * math.sqrt(2) / 2 + 0.05
    lower = 2 * math.sqrt(d * d - (rho - slack) ** 2) + (rho - slack) * (math.pi - 2 * math.acos((rho - slack) / d))
    assert lower - 1e-9 <= _length(out) <= 1.02 * best
    assert _length(out) < 0.9 * _length(path)


def test_an_empty_world_pulls_to_the_straight_segment() -> None:
    world = World([0, 0], [10, 10])
    path = np.array([[1.0, 1.0], [2.0, 8.0], [5.0, 2.0], [8.0, 9.0], [9.0, 9.0]])
    out = pull_taut(path, motion_check(grid_motions(world, 0.3), 0.05))
    np.testing.assert_array_equal(out, path[[0, -1]])


@settings(max_examples=8, deadline=None)
@given(seed=st.integers(0, 50))
def test_shortcut_routes_in_2d_keep_their_inflation(seed: int) -> None:
    world = random_forest([0, 0], [12, 12], 30, keep_clear=[[1, 1], [11, 11]], clear_radius=1.2, rng=seed)
    a = global_route(world, [1, 1], [11, 11], inflate=0.4, planner="rrtconnect", rng=seed, simplify="shortcut")
    b = global_route(world, [1, 1], [11, 11], inflate=0.4, planner="rrtconnect", rng=seed, simplify="shortcut")
    np.testing.assert_array_equal(a.waypoints, b.waypoints)  # same seed, same route
    h = free_bits(world, 0.4).h
    assert a.clearance >= 0.4 - h * math.sqrt(2) / 2 - 0.025 - 1e-9
    c = global_route(world, [1, 1], [11, 11], inflate=0.4, planner="rrtconnect", rng=seed, simplify="ompl")
    assert a.length <= 1.05 * c.length  # as short as OMPL's simplified route, up to a few per cent
