"""The quadrotor planner: pieces from a library of 8 minimum-snap primitives, an OMPL route in 3-D, a tube
measured in RotorPy. Through a gap just wider than twice the tube radius plus the margin it certifies, just
narrower it refuses naming the passage; a certified plan's RotorPy flights stay in the tube and clear of the
wall; replanning reuses the calibration (no RotorPy flight); the same seed gives the same plan."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aeroprim.library import Library, open_library
from aeroprim.planning import (
    Box,
    NoPlanError,
    QuadPieceSource,
    QuadPlanSettings,
    QuadrotorPlanner,
    QuadUncertainty,
    World,
    build_quad_maneuver,
    fly_plan,
    judge_flights,
)
from aeroprim.planning._route import densify

pytestmark = [pytest.mark.slow,  # a module fixture calibrates the tube in RotorPy for ~30 s
              pytest.mark.filterwarnings("ignore::DeprecationWarning", "ignore::ResourceWarning")]

SETTINGS = QuadPlanSettings(margin=0.1, uncertainty=QuadUncertainty(wind="dryden:0.3,0,0,0.2,0.2,0.1"),
                            calibration_flights=1)


@pytest.fixture(scope="module")
def library(quad_pieces_library: Library) -> Library:
    return quad_pieces_library


@pytest.fixture(scope="module")
def planner(library: Library) -> QuadrotorPlanner:
    p = QuadrotorPlanner(library, SETTINGS)
    p.calibration()  # one RotorPy flight
    return p


def _wall(gap: float) -> World:
    """A wall at x in [2.5, 3] across a 6 x 5 x 3 m world, with a square opening ``gap`` wide at y = 2.5,
    z = 1.5."""
    a, b = 2.5 - gap / 2, 2.5 + gap / 2
    c, d = 1.5 - gap / 2, 1.5 + gap / 2
    boxes = (Box([2.5, 0, 0], [3, a, 3]), Box([2.5, b, 0], [3, 5, 3]), Box([2.5, a, 0], [3, b, c]),
             Box([2.5, a, d], [3, b, 3]))
    return World([0, 0, 0], [6, 5, 3], boxes, name="wall3d")


@settings(max_examples=30, deadline=None)
@given(delta=st.tuples(*[st.floats(-1.0, 1.0)] * 3))
def test_piece_weights_are_convex_and_reach_the_displacement(library: Library, delta: tuple[float, ...]) -> None:
    src = QuadPieceSource(library)
    start, _, hi = src.frame()
    d = np.asarray(delta) * hi
    names, alpha = src.weights(d)
    assert np.all(alpha >= 0) and alpha.sum() == pytest.approx(1.0, abs=1e-12)
    goals = np.array([library.get(n).dmp.goal[:3] for n in names])
    np.testing.assert_allclose(alpha @ goals - start[:3], d, atol=1e-12)


@pytest.mark.parametrize("overlap", [0.6, 1.0])
def test_maneuver_goes_from_start_to_goal_within_its_limits(library: Library, overlap: float) -> None:
    src = QuadPieceSource(library)
    wp = np.array([[1.0, 1.0, 1.0], [4.0, 1.0, 1.5], [4.0, 4.0, 2.0], [1.5, 2.0, 1.0]])
    m = build_quad_maneuver(src, wp, overlap=overlap, speed_limit=1.0, accel_limit=1.5)
    np.testing.assert_allclose(m.y[0], wp[0], atol=1e-9)
    np.testing.assert_allclose(m.y[-1], wp[-1], atol=2e-3)
    np.testing.assert_allclose(m.yd[0], 0.0, atol=1e-3)
    assert np.max(np.linalg.norm(m.yd, axis=1)) <= 1.0 and np.max(np.linalg.norm(m.ydd, axis=1)) <= 1.5
    np.testing.assert_allclose(np.diff(m.y, axis=0) / m.dt, 0.5 * (m.yd[1:] + m.yd[:-1]), atol=5e-3)
    if overlap == 1.0:  # at rest at every vertex: on the route's segments
        dense = densify(wp, 0.002)
        off = np.min(np.linalg.norm(m.y[:, None] - dense[None], axis=2), axis=1)
        assert float(np.max(off)) < 5e-3


def test_gap_wide_enough_is_certified_and_flights_stay_in_the_tube(planner: QuadrotorPlanner) -> None:
    r = planner.calibration().radius
    assert 0.05 < r < 0.3
    world = _wall(2 * (r + SETTINGS.margin) + 0.25)
    plan = planner.plan(world, [1, 2.5, 1.5], [5, 2.5, 1.5], rng=0)
    assert plan.clearance >= SETTINGS.margin and plan.tube_radius == r
    sd = np.minimum(world.signed_distance(plan.maneuver.y), world.bounds_distance(plan.maneuver.y))
    assert float(np.min(sd)) - r >= plan.clearance - 1e-9
    flights = fly_plan(plan.maneuver, SETTINGS.uncertainty, 1, rng=3)
    verdict = judge_flights(world, flights, plan.tube_radius, plan.goal)
    assert verdict["flights_outside_tube"] == 0 and verdict["flights_touching_obstacles"] == 0, verdict
    assert verdict["flights_reached_goal"] == 1, verdict


def test_gap_too_narrow_is_refused_naming_the_passage(planner: QuadrotorPlanner) -> None:
    r = planner.calibration().radius
    gap = 2 * (r + SETTINGS.margin) - 0.1
    with pytest.raises(NoPlanError, match=r"no certified plan: tightest passage 0\.\d\d m at \(2\.\d, 2\.\d, "
                                          r"1\.\d\), tube radius 0\.\d\d m") as err:
        planner.plan(_wall(gap), [1, 2.5, 1.5], [5, 2.5, 1.5], rng=0)
    assert err.value.stage == "route" and abs(2 * err.value.clearance - gap) < 0.1


def test_replanning_reuses_the_calibration_without_a_rotorpy_flight(planner: QuadrotorPlanner,
                                                                    monkeypatch: pytest.MonkeyPatch) -> None:
    import aeroprim.sim

    def no_flight(*args: object, **kwargs: object) -> None:
        raise AssertionError("a RotorPy flight while replanning")

    for name in ("fly", "fly_many", "fly_positions"):
        monkeypatch.setattr(aeroprim.sim, name, no_flight)
    world = _wall(1.2)
    first = planner.plan(world, [1, 2.5, 1.5], [5, 2.5, 1.5], rng=0)
    moved = planner.plan(world.with_obstacles(Box([4.0, 2.0, 0.0], [4.4, 3.0, 3.0])), [1, 2.5, 1.5],
                         [5, 1.0, 1.0], rng=0)
    assert moved.calibration is first.calibration and moved.seconds["calibration"] < 0.01
    np.testing.assert_allclose(moved.maneuver.y[-1], [5, 1.0, 1.0], atol=2e-3)


def test_same_seed_same_plan(planner: QuadrotorPlanner) -> None:
    world = _wall(1.2)
    a = planner.plan(world, [1, 2.5, 1.5], [5, 4.0, 2.0], rng=7)
    b = planner.plan(world, [1, 2.5, 1.5], [5, 4.0, 2.0], rng=7)
    np.testing.assert_array_equal(a.route.waypoints, b.route.waypoints)
    np.testing.assert_array_equal(a.maneuver.y, b.maneuver.y)


def test_library_without_quadrotor_pieces_is_refused(tmp_path: Path) -> None:
    from aeroprim._errors import ValidationError

    with open_library(tmp_path / "empty.sqlite") as lib, pytest.raises(ValidationError,
                                                                       match="store_planning_pieces"):
        QuadrotorPlanner(lib)
