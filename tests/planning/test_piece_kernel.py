"""The planner's pieces held as arrays: the same primitive and rollout as combining and rolling out a DMP, convex
weights that reproduce the target inside the hull and its nearest hull point outside, and the same plan whether
the caches are warm or cold."""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np
import pytest
from _synthlib import grid_dmp, grid_library
from hypothesis import given, settings
from hypothesis import strategies as st

from aeroprim.library import Library, open_library, synthesize
from aeroprim.planning import Box, Planner, PlanSettings, World
from aeroprim.planning._maneuver import PieceSource, build_maneuver
from aeroprim.planning._piece_kernel import LibraryPieces, PieceSpec
from aeroprim.primitives import combine_parallel


@pytest.fixture(scope="module")
def lib(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Library]:
    with grid_library(tmp_path_factory.mktemp("kernel") / "lib.sqlite") as library:
        yield library


@pytest.fixture(scope="module")
def kernel(lib: Library) -> LibraryPieces:
    k = LibraryPieces.from_library(lib)
    assert k is not None
    return k


@settings(max_examples=60, deadline=None)
@given(x=st.floats(0.5, 1.5), y=st.floats(-0.5, 0.5))
def test_alpha_reproduces_a_target_inside_the_hull(kernel: LibraryPieces, x: float, y: float) -> None:
    rows, alpha, extrapolated = kernel.alpha((x, y))
    assert not extrapolated
    a = np.array(alpha)
    assert np.all(a > 0) and a.sum() == pytest.approx(1.0, abs=1e-12) and len(rows) <= 3
    assert list(a) == sorted(a, reverse=True)
    np.testing.assert_allclose(a @ kernel.goals[rows, :2], [x, y], atol=1e-9)


@settings(max_examples=30, deadline=None)
@given(x=st.floats(0.5, 1.5), y=st.floats(-0.5, 0.5), vx=st.floats(0.0, 0.5), slower=st.integers(0, 30),
       fixed=st.integers(1, 20), part=st.integers(2, 20))
def test_the_head_rolls_out_the_first_samples(lib: Library, kernel: LibraryPieces, x: float, y: float, vx: float,
                                              slower: int, fixed: int, part: int) -> None:
    dt = 0.1
    spec = kernel.spec(x, y, dt)
    ops = PieceSource(lib).operators(spec.params, dt)
    tau = spec.duration + dt * slower
    rows, head, n = ops.head(tau, fixed, part)
    m = min(n, fixed + n // part)
    assert n == round(tau / dt) + 1 and rows is ops.samples(tau)
    assert head.shape == (spec.cols.shape[0], 3 * m) and head.flags.c_contiguous
    cols = spec.cols.copy()
    cols[cols.shape[0] - 2] = tau * vx, 0.0
    xs, ys = cols.T.dot(head)  # x, y of y, yd, ydd of sample 0, of sample 1, ...
    ro = spec.dmp(None, tau).rollout(dt, start=np.zeros(3), start_velocity=[vx, 0.0, 0.0], duration=tau)
    assert ro.yd is not None and ro.ydd is not None
    want = np.stack([ro.y[:m, :2], ro.yd[:m, :2], ro.ydd[:m, :2]], axis=1).reshape(3 * m, 2)
    scale = max(1.0, float(np.max(np.abs(ro.ydd))))
    np.testing.assert_allclose(np.stack([xs, ys], axis=1), want, rtol=0, atol=1e-10 * scale)
    assert ops.head(tau, fixed, part)[1] is head  # kept


@settings(max_examples=40, deadline=None)
@given(x=st.floats(0.05, 3.0), y=st.floats(-2.0, 2.0))
def test_outside_the_hull_alpha_is_its_nearest_point(lib: Library, kernel: LibraryPieces, x: float, y: float) -> None:
    inside = 0.5 <= x <= 1.5 and -0.5 <= y <= 0.5
    rows, alpha, extrapolated = kernel.alpha((x, y))
    assert extrapolated == (not inside) or abs(x - 0.5) < 1e-12 or abs(x - 1.5) < 1e-12 or abs(abs(y) - 0.5) < 1e-12
    nearest = np.array([min(max(x, 0.5), 1.5), min(max(y, -0.5), 0.5)])  # the hull is the square
    np.testing.assert_allclose(np.array(alpha) @ kernel.goals[rows, :2], nearest, atol=1e-9)  # weights <= 1e-10 dropped
    res = synthesize(lib, [x, y, math.atan2(y, x)], system="uav2d", extrapolate=True, rollout=False)
    np.testing.assert_allclose(res.combined_goal[:2], nearest, atol=1e-6)  # its NNLS projection: to ~1e-7


@settings(max_examples=30, deadline=None)
@given(x=st.floats(0.1, 2.0), y=st.floats(-0.8, 0.8), vx=st.floats(0.0, 0.5), vy=st.floats(-0.2, 0.2),
       slower=st.integers(0, 20), offset=st.booleans())
def test_the_piece_is_the_combined_primitive_and_rolls_out_as_it(lib: Library, kernel: LibraryPieces, x: float,
                                                                  y: float, vx: float, vy: float, slower: int,
                                                                  offset: bool) -> None:
    dt = 0.1
    spec = kernel.spec(x, y, dt)
    rows, alpha, _ = kernel.alpha((x, y))
    dmps = [lib.get(kernel.names[r]).dmp for r in rows]
    combined = combine_parallel(dmps, alpha, duration=spec.duration)
    goal = np.array([x, y, math.atan2(y, x)])
    want = combined.with_(goal=goal)
    got = spec.dmp()
    np.testing.assert_allclose(got.weights, want.weights, rtol=1e-12, atol=1e-9)
    for name in ("start", "goal", "demo_amplitude", "demo_range"):
        np.testing.assert_allclose(getattr(got, name), getattr(want, name), rtol=1e-12, atol=1e-12)
    assert got.duration == pytest.approx(spec.duration) and spec.duration == pytest.approx(
        dt * round(float(np.dot(alpha, [d.duration for d in dmps])) / dt))
    src = PieceSource(lib)
    ops = src.operators(spec.params, dt)
    tau = spec.duration + dt * slower
    off = np.random.default_rng(slower).normal(size=spec.weights.shape) if offset else None
    y_, yd, ydd = ops.rollout(spec, tau, np.array([vx, vy]), off)
    ro = spec.dmp(off, tau).rollout(dt, start=np.zeros(3), start_velocity=[vx, vy, 0.0], duration=tau)
    assert ro.yd is not None and ro.ydd is not None
    scale = max(1.0, float(np.max(np.abs(ro.ydd))))
    np.testing.assert_allclose(y_, ro.y[:, :2], rtol=0, atol=1e-10 * scale)
    np.testing.assert_allclose(yd, ro.yd[:, :2], rtol=0, atol=1e-10 * scale)
    np.testing.assert_allclose(ydd, ro.ydd[:, :2], rtol=0, atol=1e-10 * scale)


@settings(max_examples=40, deadline=None)
@given(x=st.floats(0.05, 3.0), y=st.floats(-2.0, 2.0))
def test_the_columns_the_kernel_builds_are_the_ones_the_spec_computes(kernel: LibraryPieces, x: float,
                                                                       y: float) -> None:
    spec = kernel.spec(x, y, 0.1)  # columns and scale computed with scalars in LibraryPieces.spec
    again = PieceSpec(weights=spec.weights, start=spec.start, goal=spec.goal, amplitude=spec.amplitude,
                      demo_range=spec.demo_range, duration=spec.duration, params=spec.params, names=spec.names,
                      alpha=spec.alpha, extrapolated=spec.extrapolated)  # computed by PieceSpec itself
    np.testing.assert_array_equal(spec.scale, again.scale)
    np.testing.assert_array_equal(spec.cols, again.cols)


def test_a_library_it_cannot_hold_is_synthesized_piece_by_piece(tmp_path: object) -> None:
    from pathlib import Path

    with open_library(Path(str(tmp_path)) / "line.sqlite") as library:
        for i, x in enumerate((0.5, 1.0, 1.5)):  # goals on a line: no triangle
            library.add(f"l{i}", grid_dmp((x, 0.0), i), system="uav2d")
        assert LibraryPieces.from_library(library) is None
        src = PieceSource(library)
        m = build_maneuver(src, np.array([[0.0, 0.0], [3.0, 0.0]]), np.array([0.15, 0.0]), dt=0.1)
        assert src._kernel is None and src.syntheses > 0
        np.testing.assert_allclose(m.y[0], [0.0, 0.0])
        assert m.y[-1, 0] == pytest.approx(3.0, abs=0.05)


def test_warm_and_cold_caches_give_the_same_plan(lib: Library) -> None:
    world = World([0, 0], [8, 6], (Box([3.5, 0], [4.0, 2.2]), Box([3.5, 3.8], [4.0, 6])), name="wall")
    s = PlanSettings(iterations=400)
    warm = Planner(lib, s)
    others = [warm.plan(world, [1.0, 3.0], [6.5, g], rng=1) for g in (2.5, 3.5)]  # fill the caches
    assert all(p.clearance >= s.margin for p in others)
    a = warm.plan(world, [1.0, 3.0], [6.5, 3.0], rng=3)
    b = Planner(lib, s).plan(world, [1.0, 3.0], [6.5, 3.0], rng=3)
    np.testing.assert_array_equal(a.maneuver.y, b.maneuver.y)
    np.testing.assert_array_equal(a.maneuver.ydd, b.maneuver.ydd)
    np.testing.assert_array_equal(a.tube.radius, b.tube.radius)
    assert a.clearance == b.clearance
    assert [p.names for p in a.maneuver.parts] == [p.names for p in b.maneuver.parts]


@settings(max_examples=60, deadline=None)
@given(i=st.integers(1, 170), j=st.integers(-80, 80))
def test_the_table_holds_the_pieces_the_kernel_synthesizes_one_by_one(kernel: LibraryPieces, i: int, j: int) -> None:
    from aeroprim.planning._piece_table import PieceTable

    table = PieceTable.build(kernel, 0.01, 0.1, 1.65, 0.75)
    got = table.spec(i, j)
    if i > table.n_ahead or abs(j) > table.n_side:
        assert got is None
        return
    assert got is not None
    want = kernel.spec(i * 0.01, j * 0.01, 0.1)  # a batch of one: the same arithmetic, bit for bit
    for name in ("weights", "start", "goal", "amplitude", "demo_range", "cols", "alpha", "scale"):
        np.testing.assert_array_equal(getattr(got, name), getattr(want, name), err_msg=name)
    assert (got.names, got.duration, got.extrapolated) == (want.names, want.duration, want.extrapolated)
    rows, alpha, extrapolated = kernel.alpha((i * 0.01, j * 0.01))  # the Barycentric weighting, one at a time
    assert [kernel.names[r] for r in rows] == list(got.names) and extrapolated == got.extrapolated
    np.testing.assert_allclose(got.alpha, alpha, rtol=0, atol=1e-12)


def test_the_piece_cache_is_bounded(lib: Library) -> None:
    src = PieceSource(lib, cache_items=16)
    for k in range(40):
        src.spec(0.3 + 0.02 * k, 0.01 * k, dt=0.1)
    assert src._cache is not None and len(src._cache) == 16 and src.syntheses == 40
    again = src.spec(0.3, 0.0, dt=0.1)  # dropped, rebuilt from the table: the same piece
    np.testing.assert_array_equal(again.cols, PieceSource(lib).spec(0.3, 0.0, dt=0.1).cols)
