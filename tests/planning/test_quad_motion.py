"""The 3-D motion check and shortcut on the packed free grid give what OMPL's discrete check and the vectorized
shortcut give: a motion is accepted exactly when every state OMPL's own check looks at (its ``validSegmentCount``
and ``interpolate``) has a free nearest node; the shortcut keeps the same vertices; and OMPL's routes through
RotorPy forests are the same with the validator as with one Python callback a state."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aeroprim.planning import Box, World, global_route, rotorpy_forest
from aeroprim.planning import _route as route_module
from aeroprim.planning._grid3d import ColumnGrid, free_cells_3d
from aeroprim.planning._quad_motion import _checker, shortcut_3d, state_validity
from aeroprim.planning._route import FreeBits, free_bits, shortcut

pytestmark = pytest.mark.filterwarnings("ignore::DeprecationWarning")


def _world(seed: int) -> World:
    rng = np.random.default_rng(seed)
    lo = rng.uniform(0.0, 4.0, (int(rng.integers(6, 20)), 3)) * [1.0, 1.0, 0.5]
    boxes = tuple(Box(a, a + rng.uniform(0.1, 1.2, 3)) for a in lo)
    return World([0, 0, 0], [5, 5, 2.5], boxes)


def _callback_free(grid: FreeBits, low: np.ndarray, state: tuple[float, float, float]) -> bool:
    """The 3-D validity callback of :func:`global_route`: the state's nearest node (times 1/h, plus a half,
    truncated) is free."""
    inv = 1.0 / grid.h
    i, j, k = (int((state[a] - float(low[a])) * inv + 0.5) for a in range(3))
    n = (i * grid.shape[1] + j) * grid.shape[2] + k
    return bool(grid.free_at(np.array([n]))[0])


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 30), inflate=st.sampled_from([0.05, 0.2, 0.35]), res=st.sampled_from([0.02, 0.05, 0.3]),
       u=st.lists(st.floats(0.0, 1.0), min_size=6, max_size=6), short=st.booleans())
def test_a_motion_is_accepted_exactly_when_ompls_states_are_all_free(seed: int, inflate: float, res: float,
                                                                    u: list[float], short: bool) -> None:
    from ompl import base as ob

    world = _world(seed)
    grid = free_bits(world, inflate)
    low, high = world.low + inflate, world.high - inflate
    space = ob.RealVectorStateSpace(3)
    bounds = ob.RealVectorBounds(3)
    for i in range(3):
        bounds.setLow(i, float(low[i]))
        bounds.setHigh(i, float(high[i]))
    space.setBounds(bounds)
    fraction = min(1.0, res / space.getMaximumExtent())
    space.setLongestValidSegmentFraction(fraction)
    space.setup()
    segment = space.getMaximumExtent() * fraction
    assert segment == space.getLongestValidSegmentLength()  # what the validator is given is OMPL's own
    p = low + np.array(u[:3]) * (high - low)
    q = low + np.array(u[3:]) * (high - low)
    if short:  # motions of a few states too
        q = p + (q - p) * 0.05
    s1, s2, test = space.allocState(), space.allocState(), space.allocState()
    for i in range(3):
        s1[i], s2[i] = float(p[i]), float(q[i])
    nd = space.validSegmentCount(s1, s2)
    states = [(s2[0], s2[1], s2[2])]
    for j in range(1, nd):
        space.interpolate(s1, s2, j / nd, test)
        states.append((test[0], test[1], test[2]))
    expected = all(_callback_free(grid, world.low, s) for s in states)
    check = _checker(grid, (float(world.low[0]), float(world.low[1]), float(world.low[2])), segment)
    assert check(s1[0], s1[1], s1[2], s2[0], s2[1], s2[2]) == expected


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 30), inflate=st.sampled_from([0.05, 0.2, 0.35]), k=st.integers(2, 14),
       res=st.sampled_from([0.02, 0.05, 0.2]), walk=st.integers(0, 10_000))
def test_shortcut_3d_keeps_the_vectorized_shortcuts_vertices(seed: int, inflate: float, k: int, res: float,
                                                             walk: int) -> None:
    world = _world(seed)
    grid = free_bits(world, inflate)
    rng = np.random.default_rng(walk)
    pts = np.clip(rng.uniform(0.5, 2.0, 3) + np.cumsum(rng.normal(0.0, 0.6, (k, 3)), axis=0), world.low + 0.05,
                  world.high - 0.05)
    if k > 3:
        pts[2] = pts[1]  # a repeated vertex
    expected = shortcut(pts, grid, world.low, grid.h, res)
    got = shortcut_3d(pts, grid, world.low, grid.h, res)
    np.testing.assert_array_equal(got, expected)


@pytest.mark.parametrize("seed", [3000, 3011, 3040])
def test_rotorpy_forest_routes_are_the_same_as_with_a_callback_a_state(seed: int,
                                                                       monkeypatch: pytest.MonkeyPatch) -> None:
    start, goal = np.array([1.0, 1.2, 1.5]), np.array([9.0, 8.8, 1.2])
    world = rotorpy_forest(seed, 35, keep_clear=[start, goal], clear_radius=1.0)
    routes = []
    for flag in (True, False):
        monkeypatch.setattr(route_module, "_GRID_MOTIONS", [flag])
        r = global_route(world, start, goal, inflate=0.376, planner="rrtconnect", iterations=1500, time_limit=5.0,
                         rng=np.random.default_rng(seed), simplify="shortcut")
        routes.append(r.waypoints)
    np.testing.assert_array_equal(routes[0], routes[1])
    assert routes[0].shape[0] >= 3  # a forest route with turns, not the straight segment


@pytest.mark.parametrize("vector", [True, False])
def test_every_state_of_a_long_motion_is_looked_up(vector: bool, monkeypatch: pytest.MonkeyPatch) -> None:
    """A grid free but for the nearest node of one of a motion's states refuses the motion, for each state in turn
    (the coarse pass's, the rest's, in numpy or in the Python loop), and accepts it when that node is free."""
    from aeroprim.planning import _quad_motion

    monkeypatch.setattr(_quad_motion, "_VECTOR", 32 if vector else 10**9)
    h, shape, segment = 0.05, (40, 41, 42), 0.05
    s1, s2 = np.array([0.11, 0.13, 0.17]), np.array([1.83, 1.91, 1.77])
    nd = int(np.ceil(np.sqrt(np.sum((s1 - s2) ** 2)) / segment))
    assert nd >= 32
    states = [s2] + [s1 + (s2 - s1) * (j / nd) for j in range(1, nd)]
    low = (0.0, 0.0, 0.0)
    free = np.ones(shape, dtype=bool)
    empty = FreeBits(h=h, shape=shape, bits=np.packbits(free.reshape(-1)).tobytes())
    assert _checker(empty, low, segment)(*s1, *s2)
    for s in states:
        blocked = free.copy()
        blocked[tuple(int(v * (1.0 / h) + 0.5) for v in s)] = False
        grid = FreeBits(h=h, shape=shape, bits=np.packbits(blocked.reshape(-1)).tobytes())
        assert not _checker(grid, low, segment)(*s1, *s2)


@pytest.mark.parametrize("vector", [True, False])
def test_every_state_of_a_long_motion_is_looked_up_by_column(vector: bool, monkeypatch: pytest.MonkeyPatch) -> None:
    """The same on a grid by column (ColumnGrid: the blocked node's column given a profile of its own)."""
    from aeroprim.planning import _quad_motion

    monkeypatch.setattr(_quad_motion, "_VECTOR", 32 if vector else 10**9)
    h, shape, segment = 0.05, (40, 41, 42), 0.05
    s1, s2 = np.array([0.11, 0.13, 0.17]), np.array([1.83, 1.91, 1.77])
    nd = int(np.ceil(np.sqrt(np.sum((s1 - s2) ** 2)) / segment))
    states = [s2] + [s1 + (s2 - s1) * (j / nd) for j in range(1, nd)]
    low = (0.0, 0.0, 0.0)
    profiles = np.ones((2, shape[2]), dtype=np.uint8)
    codes = np.zeros(shape[0] * shape[1], dtype=np.uint8)
    empty = ColumnGrid(h=h, shape=shape, codes=codes.tobytes(), profiles=profiles.tobytes())
    assert _checker(empty, low, segment)(*s1, *s2)
    assert state_validity(empty, low)(tuple(s1))
    for s in states:
        i, j, k = (int(v * (1.0 / h) + 0.5) for v in s)
        blocked_codes, blocked_profiles = codes.copy(), profiles.copy()
        blocked_codes[i * shape[1] + j] = 1
        blocked_profiles[1, k] = 0
        grid = ColumnGrid(h=h, shape=shape, codes=blocked_codes.tobytes(), profiles=blocked_profiles.tobytes())
        assert not _checker(grid, low, segment)(*s1, *s2)
        assert not state_validity(grid, low)(tuple(s))
        assert not grid.unpack()[i, j, k] and grid.unpack().sum() == grid.unpack().size - 1


@settings(max_examples=40, deadline=None)
@given(seed=st.sampled_from([3000, 3011, 3040]), u=st.lists(st.floats(0.0, 1.0), min_size=6, max_size=6),
       res=st.sampled_from([0.05, 0.3]))
def test_a_forests_grid_by_column_checks_motions_and_states_as_the_packed_grid(seed: int, u: list[float],
                                                                               res: float) -> None:
    world = rotorpy_forest(seed, 35, keep_clear=[[1.0, 1.2, 1.5], [9.0, 8.8, 1.2]], clear_radius=1.0)
    cells, bits = free_cells_3d(world, 0.376), free_bits(world, 0.376)
    assert isinstance(cells, ColumnGrid)
    low, high = world.low + 0.376, world.high - 0.376
    p = low + np.array(u[:3]) * (high - low)
    q = low + np.array(u[3:]) * (high - low)
    lo = (float(world.low[0]), float(world.low[1]), float(world.low[2]))
    assert _checker(cells, lo, res)(*p, *q) == _checker(bits, lo, res)(*p, *q)
    for s in (p, q, 0.5 * (p + q)):
        assert state_validity(cells, world.low)(tuple(s)) == state_validity(bits, world.low)(tuple(s))
        assert state_validity(bits, world.low)(tuple(s)) == _callback_free(bits, world.low, tuple(s))


@settings(max_examples=30, deadline=None)
@given(seed=st.sampled_from([3000, 3011, 3040]), k=st.integers(2, 14), walk=st.integers(0, 10_000))
def test_shortcut_3d_on_a_forests_grid_by_column_keeps_the_vectorized_shortcuts_vertices(seed: int, k: int,
                                                                                         walk: int) -> None:
    world = rotorpy_forest(seed, 35, keep_clear=[[1.0, 1.2, 1.5], [9.0, 8.8, 1.2]], clear_radius=1.0)
    cells, bits = free_cells_3d(world, 0.376), free_bits(world, 0.376)
    assert isinstance(cells, ColumnGrid)
    rng = np.random.default_rng(walk)
    pts = np.clip(rng.uniform(1.0, 3.0, 3) + np.cumsum(rng.normal(0.0, 1.0, (k, 3)), axis=0), world.low + 0.4,
                  world.high - 0.4)
    expected = shortcut(pts, bits, world.low, bits.h, 0.05)
    np.testing.assert_array_equal(shortcut_3d(pts, cells, world.low, cells.h, 0.05), expected)
