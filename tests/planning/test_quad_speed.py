"""The quadrotor planner's fast paths give what the plain computations give: the least clearance evaluated only
where the minimum can be equals the clearance of every sample; the maneuver built from a stretch estimate and
a blocked overlap-add equals the ladder walked from the start with piece-by-piece sums; a plan with a fake
(given) calibration flies nothing and is deterministic."""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterator

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aeroprim.library import Library, open_library
from aeroprim.planning import (
    Box,
    Cylinder,
    QuadPieceSource,
    QuadPlanSettings,
    QuadrotorPlanner,
    QuadUncertainty,
    TubeCalibration,
    World,
    build_quad_maneuver,
    rotorpy_forest,
    store_planning_pieces,
)
from aeroprim.planning._quad_maneuver import STRETCHES, max_norm
from aeroprim.planning._quad_planner import least_clearance


@pytest.fixture(scope="module")
def library(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Library]:
    path = tmp_path_factory.mktemp("quadlib") / "lib.sqlite"
    with open_library(path) as lib:
        store_planning_pieces(lib)
    with open_library(path, readonly=True) as lib:
        yield lib


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(1, 400), step=st.sampled_from([0.005, 0.03, 0.3]),
       stride=st.integers(1, 12))
def test_least_clearance_equals_every_sample(seed: int, n: int, step: float, stride: int) -> None:
    rng = np.random.default_rng(seed)
    boxes = tuple(Box(lo, lo + rng.uniform(0.2, 1.0, 3)) for lo in rng.uniform(0, 4, (4, 3)))
    cyls = tuple(Cylinder(c, 0.3, z_low=0.0, z_high=2.0) for c in rng.uniform(0, 5, (3, 2)))
    world = World([0, 0, 0], [5, 5, 3], boxes, cyls)
    pts = np.clip(rng.uniform(0, 5, 3) + np.cumsum(rng.normal(0, step, (n, 3)), axis=0), 0.01, 2.99)
    clear, k, obstacle = least_clearance(world, pts, stride=stride)
    sd, idx = world.nearest_obstacle(pts)
    env = world.bounds_distance(pts)
    full = np.minimum(sd, env)
    assert k == int(np.argmin(full)) and clear[k] == full[k]
    assert obstacle == (-1 if env[k] < sd[k] else idx[k])
    done = np.isfinite(clear)
    np.testing.assert_array_equal(clear[done], full[done])


def _ladder(src: QuadPieceSource, wp: np.ndarray, overlap: float, vmax: float, amax: float) -> tuple[float, np.ndarray]:
    """The maneuver as first written: every stretch from 1 up, the pieces summed one by one."""
    _, lo, hi = src.frame()
    pts = [wp[:1]]
    for a, b in itertools.pairwise(wp):
        d = b - a
        n = max(1, math.ceil(float(np.max(np.where(d >= 0, d / hi, d / lo))) - 1e-9))
        pts.append(a + d * (np.arange(1, n + 1) / n)[:, None])
    deltas = np.diff(np.concatenate(pts), axis=0)
    alpha = np.stack([src.weights(d)[1] for d in deltas])
    for stretch in STRETCHES:
        tab = src.tables(stretch)
        m = tab.shape[2]
        shift = round(overlap * stretch * src.duration / src.dt)
        out = np.zeros((5, shift * (len(deltas) - 1) + m, 3))
        piece = np.einsum("pi,ikmd->pkmd", alpha, tab)
        for k in range(len(deltas)):
            out[:, k * shift : k * shift + m] += piece[k]
            out[0, k * shift + m :] += piece[k, 0, -1]
        if (np.max(np.linalg.norm(out[1], axis=1)) <= vmax and np.max(np.linalg.norm(out[2], axis=1)) <= amax):
            return stretch, out
    raise AssertionError("no stretch")


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 10_000), k=st.integers(2, 6), overlap=st.sampled_from([0.3, 0.6, 1.0]),
       vmax=st.sampled_from([0.5, 1.0, 2.0]), amax=st.sampled_from([0.5, 1.5, 3.0]))
def test_maneuver_equals_the_plain_ladder(library: Library, seed: int, k: int, overlap: float, vmax: float,
                                          amax: float) -> None:
    src = QuadPieceSource(library)
    rng = np.random.default_rng(seed)
    wp = np.cumsum(rng.uniform(-2, 2, (k, 3)), axis=0)
    stretch, out = _ladder(src, wp, overlap, vmax, amax)
    m = build_quad_maneuver(src, wp, overlap=overlap, speed_limit=vmax, accel_limit=amax)
    assert m.stretch == stretch
    for got, want in zip((m.y, m.yd, m.ydd, m.yddd, m.ydddd), out, strict=True):
        np.testing.assert_allclose(got - wp[0] * (got is m.y), want, rtol=0, atol=1e-9 * max(1.0, np.abs(want).max()))


def test_planning_with_a_given_calibration_flies_nothing_and_repeats(library: Library,
                                                                     monkeypatch: pytest.MonkeyPatch) -> None:
    import aeroprim.sim

    def no_flight(*args: object, **kwargs: object) -> None:
        raise AssertionError("a RotorPy flight while planning")

    for name in ("fly", "fly_many", "fly_positions"):
        monkeypatch.setattr(aeroprim.sim, name, no_flight)
    s = QuadPlanSettings(uncertainty=QuadUncertainty(wind="none"))
    planner = QuadrotorPlanner(library, s)
    cal = TubeCalibration(radius=0.13, max_error=0.104, safety=1.25, flights=None, maneuver=None,
                          uncertainty=s.uncertainty)
    planner._calibrations[(s.uncertainty, s.params, s.overlap, s.speed_limit, s.accel_limit,
                           s.calibration_flights, s.safety)] = cal
    planner.warm()
    rng = np.random.default_rng(7)
    start, goal = np.array([1.0, 1.0, 1.2]), np.array([9.0, 9.0, 1.5])
    world = rotorpy_forest(3007, 30, keep_clear=[start, goal], clear_radius=1.0)
    a = planner.plan(world, start, goal, rng=3)
    b = planner.plan(world, start, goal, rng=3)
    np.testing.assert_array_equal(a.maneuver.y, b.maneuver.y)
    assert a.clearance >= s.margin and a.tube_radius == 0.13 and a.route.planner in ("rrtconnect", "straight")
    sd = np.minimum(world.signed_distance(a.maneuver.y), world.bounds_distance(a.maneuver.y))
    assert float(np.min(sd)) - 0.13 >= a.clearance - 1e-12  # the certified clearance is what every sample keeps
    moved = planner.plan(world, start, goal + rng.uniform(-0.3, 0.3, 3), rng=3)  # replanning: same warm planner
    assert moved.seconds["calibration"] < 0.01
    for p in (a, moved):  # the stages timed on both clocks; the stages add up to at most the total
        assert set(p.cpu_seconds) == set(p.seconds) == {"calibration", "route", "maneuver", "tube", "total"}
        for clock in (p.seconds, p.cpu_seconds):
            assert min(clock.values()) >= 0.0
            assert sum(v for k, v in clock.items() if k != "total") <= clock["total"] + 1e-9


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(1, 600), scale=st.floats(-6.0, 6.0))
def test_max_norm_is_the_largest_row_norm_bit_for_bit(seed: int, n: int, scale: float) -> None:
    v = np.random.default_rng(seed).normal(size=(n, 3)) * 10.0**scale
    assert max_norm(v) == float(np.max(np.linalg.norm(v, axis=1)))


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(2, 60), dt=st.sampled_from([0.01, 0.005, 0.02]))
def test_sampled_trajectory_table_is_update_at_every_time(seed: int, n: int, dt: float) -> None:
    """RotorPy's loop times (its float sums of dt: on the grid, just off it), times between samples, before the
    start and after the end: the table has update's numbers bit for bit."""
    from aeroprim.planning import QuadManeuver

    rng = np.random.default_rng(seed)
    cols = [rng.normal(size=(n, 3)) for _ in range(5)]
    m = QuadManeuver(t=dt * np.arange(n, dtype=np.float64), y=cols[0], yd=cols[1], ydd=cols[2], yddd=cols[3],
                     ydddd=cols[4], yaw=float(rng.uniform(-3, 3)), parts=(), stretch=1.0, overlap=1.0)
    acc, loop = 0.0, []
    for _ in range(n + 5):
        loop.append(acc)
        acc = acc + dt
    times = np.concatenate([loop, rng.uniform(-0.1, dt * (n + 2), 40), [m.duration, np.inf]])
    traj = m.trajectory()
    table = traj.table(times)
    for key in ("x", "x_dot", "x_ddot", "x_dddot", "x_ddddot", "yaw", "yaw_dot", "yaw_ddot"):
        want = np.array([traj.update(float(tk))[key] for tk in times], dtype=np.float64)
        np.testing.assert_array_equal(table[key], want, err_msg=key)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000), k=st.integers(2, 9), scale=st.sampled_from([0.3, 1.0, 3.0]))
def test_pieces_cut_the_route_as_segment_by_segment(library: Library, seed: int, k: int, scale: float) -> None:
    """The route's segments cut all at once: the pieces' origins and displacements are the segment-by-segment
    cut's, bit for bit (a repeated waypoint gives no piece)."""
    src = QuadPieceSource(library)
    _, lo, hi = src.frame()
    rng = np.random.default_rng(seed)
    wp = np.cumsum(rng.uniform(-scale, scale, (k, 3)), axis=0)
    wp[rng.integers(1, k)] = wp[rng.integers(0, k)] if k > 2 else wp[1]
    if np.all(np.linalg.norm(np.diff(wp, axis=0), axis=1) <= 1e-9):
        return
    pts = [wp[:1]]
    for a, b in itertools.pairwise(wp):
        d = b - a
        n = max(1, math.ceil(float(np.max(np.where(d >= 0, d / hi, d / lo))) - 1e-9))
        pts.append(a + d * (np.arange(1, n + 1) / n)[:, None])
    verts = np.concatenate(pts)
    deltas = np.diff(verts, axis=0)
    keep = np.linalg.norm(deltas, axis=1) > 1e-9
    m = build_quad_maneuver(src, wp, overlap=0.6, speed_limit=5.0, accel_limit=10.0)
    np.testing.assert_array_equal(np.array([p.delta for p in m.parts]), deltas[keep])
    np.testing.assert_array_equal(np.array([p.origin for p in m.parts]), verts[:-1][keep])


def test_the_maneuvers_last_sample_is_its_last_row_whatever_the_clocks_rounding() -> None:
    """A clock that sums its steps reads a little past t_end at the last sample (8e-13 s at 38.88 s): that is still
    the maneuver's last row (its derivatives too), and a step later the end at rest."""
    from aeroprim.planning import QuadManeuver

    n, dt = 3889, 0.01
    rng = np.random.default_rng(5)
    cols = [rng.normal(size=(n, 3)) for _ in range(5)]
    m = QuadManeuver(t=dt * np.arange(n, dtype=np.float64), y=cols[0], yd=cols[1], ydd=cols[2], yddd=cols[3],
                     ydddd=cols[4], yaw=0.3, parts=(), stretch=1.0, overlap=1.0)
    traj = m.trajectory()
    for t in (m.duration, m.duration + 8e-13):
        out = traj.update(t)
        for key, col in zip(("x", "x_dot", "x_ddot", "x_dddot", "x_ddddot"), cols, strict=True):
            np.testing.assert_array_equal(out[key], col[-1])
        np.testing.assert_array_equal(traj.table([t])["x_dot"][0], cols[1][-1])
    after = traj.update(m.duration + dt)
    np.testing.assert_array_equal(after["x"], cols[0][-1])
    assert not after["x_dot"].any()


def test_warm_runs_on_one_blas_thread_and_restores_the_callers(library: Library,
                                                               monkeypatch: pytest.MonkeyPatch) -> None:
    """warm()'s longest rollouts ran on every OpenBLAS thread, whose idle thread then spun for ~0.1 s on the other
    core during the first plan; inside warm() every BLAS library is at one thread, and the caller's count (here
    2) is back afterwards, and in plan() too."""
    from threadpoolctl import threadpool_limits  # type: ignore[import-untyped]

    import aeroprim.planning._quad_planner as qp
    from aeroprim._threads import blas_thread_counts

    seen: list[dict[str, int]] = []
    in_plan: list[dict[str, int]] = []
    build, by_order = qp.build_quad_maneuver, QuadPieceSource.by_order

    def spy_build(*args: object, **kwargs: object) -> object:
        in_plan.append(blas_thread_counts())
        return build(*args, **kwargs)  # type: ignore[arg-type]

    def spy_by_order(self: QuadPieceSource, stretch: float) -> object:
        seen.append(blas_thread_counts())
        return by_order(self, stretch)

    monkeypatch.setattr(qp, "build_quad_maneuver", spy_build)
    monkeypatch.setattr(QuadPieceSource, "by_order", spy_by_order)
    s = QuadPlanSettings(uncertainty=QuadUncertainty(wind="none"))
    planner = QuadrotorPlanner(library, s)
    planner._calibrations[(s.uncertainty, s.params, s.overlap, s.speed_limit, s.accel_limit,
                           s.calibration_flights, s.safety)] = TubeCalibration(
        radius=0.13, max_error=0.104, safety=1.25, flights=None, maneuver=None, uncertainty=s.uncertainty)
    start, goal = np.array([1.0, 1.0, 1.2]), np.array([9.0, 9.0, 1.5])
    world = rotorpy_forest(3007, 30, keep_clear=[start, goal], clear_radius=1.0)
    with threadpool_limits(limits=2, user_api="blas"):
        before = blas_thread_counts()
        assert 2 in before.values()  # numpy's OpenBLAS at least (another library may allow one thread only)
        planner.warm()
        in_warm = list(seen)
        assert blas_thread_counts() == before
        planner.plan(world, start, goal, rng=3)
    assert len(in_warm) >= len(STRETCHES) and all(set(c.values()) == {1} for c in in_warm)
    assert in_plan and all(c == before for c in in_plan)  # plan() leaves the caller's setting alone


@pytest.mark.parametrize("stretch,shift", [(1.0, 180), (1.25, 225), (1.0, 300), (2.0, 7)])
def test_banded_blocks_are_the_rollouts_blocks_stacked(library: Library, stretch: float, shift: int) -> None:
    src = QuadPieceSource(library)
    tab = src.by_order(stretch)  # (5, n, N * 3)
    band = src.banded(stretch, shift)
    n, w = tab.shape[1], 3 * shift
    q = band.shape[1] // n
    assert band.shape == (5, q * n, w) and (q - 1) * w < tab.shape[2] <= q * w
    for j in range(q):
        block = tab[:, :, j * w : (j + 1) * w]
        np.testing.assert_array_equal(band[:, j * n : (j + 1) * n, : block.shape[2]], block)
        assert not band[:, j * n : (j + 1) * n, block.shape[2] :].any()  # zeros past the rollouts' end
    assert src.banded(stretch, shift) is band and not band.flags.writeable
