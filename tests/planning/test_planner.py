"""The certified-clearance planner on a wall with a gap: certified just above the needed width, refused just
below with the tightest passage named; Monte-Carlo flights stay in the tube; replanning makes no MPC solve;
the same seed gives the same plan."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from aeroprim.control.mpc import MPCSettings
from aeroprim.library import BuildSettings, Library, build_library, open_library, parse_grid
from aeroprim.planning import (
    Box,
    NoPlanError,
    Planner,
    PlanSettings,
    Uncertainty,
    World,
    fly,
    sample_conditions,
)

pytestmark = pytest.mark.filterwarnings("ignore::DeprecationWarning", "ignore::ResourceWarning")

#: Straight and turning primitives from the origin, heading 0 (the two at x = 0.5, y = +-0.5 are not reached).
GRID = parse_grid("x=0.5:1.5:2,y=-0.5:0.5:3,beta=0", ("x", "y", "beta"))
BUILD = BuildSettings(mpc=MPCSettings(horizon=20, q_terminal=(50.0, 50.0, 5.0)).to_dict())
SETTINGS = PlanSettings(margin=0.1, uncertainty=Uncertainty(wind=0.02), refine_updates=0, iterations=800)


@pytest.fixture(scope="module")
def library(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Library]:
    path = tmp_path_factory.mktemp("planlib") / "lib.sqlite"
    res = build_library(GRID, settings=BUILD, library=path, workers=1)
    assert res.n_stored >= 4
    with open_library(path, readonly=True) as lib:
        yield lib


def _wall(gap: float) -> World:
    """A wall at x in [3.5, 4] across a 7.5 x 6 m world with an opening ``gap`` wide centred at y = 3."""
    return World([0, 0], [7.5, 6], (Box([3.5, 0], [4.0, 3 - gap / 2]), Box([3.5, 3 + gap / 2], [4.0, 6])),
                 name="wall")


def test_gap_wide_enough_is_certified_and_flights_stay_in_the_tube(library: Library) -> None:
    planner = Planner(library, SETTINGS)
    r = planner.tube_radius(SETTINGS.start_speed)
    need = 2 * (r + SETTINGS.margin)
    world = _wall(need + 0.3)
    plan = planner.plan(world, [1.0, 3.0], [6.5, 3.0], rng=0)
    assert plan.clearance >= SETTINGS.margin
    assert plan.tube_radius <= r + 1e-12
    # the certificate is about the tube: every centre sample keeps clearance + radius from the wall
    on = plan.tube.t <= plan.horizon
    sd = np.minimum(world.signed_distance(plan.tube.center[on]), world.bounds_distance(plan.tube.center[on]))
    assert np.all(sd - np.hypot(*plan.tube.radius[on].T) >= plan.clearance - 1e-9)
    x0, wind = sample_conditions(plan.start, SETTINGS.uncertainty, 12, np.random.default_rng(1))
    flights = fly(plan.maneuver.reference(), x0, wind, gains=SETTINGS.gains)
    assert np.all(plan.tube.contains(flights.x[:, :, :2]))
    assert float(np.min(world.signed_distance(flights.x[:, :, :2]))) > 0.0
    assert float(np.min(np.linalg.norm(flights.x[:, -1, :2] - [6.5, 3.0], axis=1))) < 0.5


def test_gap_too_narrow_is_refused_naming_the_passage(library: Library) -> None:
    planner = Planner(library, SETTINGS)
    r = planner.tube_radius(SETTINGS.start_speed)
    gap = 2 * (r + SETTINGS.margin) - 0.06
    with pytest.raises(NoPlanError, match=r"no certified plan: tightest passage 0\.\d\d m at \(3\.\d, 3\.0\), "
                                          r"tube radius 0\.\d\d m") as info:
        planner.plan(_wall(gap), [1.0, 3.0], [6.5, 3.0], rng=0)
    assert info.value.stage == "route"
    assert 2 * info.value.clearance == pytest.approx(gap, abs=0.05)
    assert info.value.tube_radius == pytest.approx(r)


def test_replanning_reuses_the_library_without_an_mpc_solve(library: Library,
                                                            monkeypatch: pytest.MonkeyPatch) -> None:
    planner = Planner(library, SETTINGS)
    world = _wall(1.2)
    first = planner.plan(world, [1.0, 3.0], [6.5, 3.0], rng=0)

    def no_mpc(*args: object, **kwargs: object) -> None:
        raise AssertionError("replanning ran an MPC solve")

    import aeroprim.control.mpc._nlp as nlp
    import aeroprim.control.mpc._stabilize as stab
    import aeroprim.control.mpc._tracking as trk

    monkeypatch.setattr(nlp.MultipleShootingMPC, "__init__", no_mpc)
    monkeypatch.setattr(stab, "stabilize", no_mpc)
    monkeypatch.setattr(trk, "track_reference", no_mpc)
    k = int(first.maneuver.t.size // 3)
    current = np.array([*first.nominal.x[0, k, :3], first.nominal.x[0, k, 3]])
    moved = planner.plan(world, current, [6.5, 3.4], rng=0)  # moved goal, from the current state
    assert moved.clearance >= SETTINGS.margin
    np.testing.assert_allclose(moved.maneuver.y[0], current[:2])
    np.testing.assert_allclose(moved.nominal.x[0, 0], current)
    seen = world.with_obstacles(Box([5.0, 4.0], [5.4, 4.4]))  # a new obstacle near the new goal
    again = planner.plan(seen, current, [6.5, 3.4], rng=0)
    assert again.clearance >= SETTINGS.margin
    # its pieces are the library's primitives combined (read from the warm table of pieces, no new synthesis)
    stored = {r.name for r in library.list()}
    assert all(p.names and set(p.names) <= stored for p in again.maneuver.parts)
    assert planner.source.table(SETTINGS.dt) is not None


def test_same_seed_same_plan(library: Library) -> None:
    a = Planner(library, SETTINGS).plan(_wall(1.2), [1.0, 3.0], [6.5, 3.0], rng=5)
    b = Planner(library, SETTINGS).plan(_wall(1.2), [1.0, 3.0], [6.5, 3.0], rng=5)
    np.testing.assert_array_equal(a.maneuver.y, b.maneuver.y)
    np.testing.assert_array_equal(a.tube.radius, b.tube.radius)
    assert a.clearance == b.clearance


def test_library_without_straight_pieces_is_refused(tmp_path: Path) -> None:
    with open_library(tmp_path / "empty.sqlite") as lib, pytest.raises(Exception, match="library: no 3-dimensional"):
        Planner(lib, SETTINGS).plan(_wall(1.2), [1.0, 3.0], [6.5, 3.0])


def test_a_route_that_turns_back_is_refused_as_no_plan(library: Library, monkeypatch: pytest.MonkeyPatch) -> None:
    import aeroprim.planning._planner as planner_module
    from aeroprim.planning import Route

    def u_turn(world: World, start: object, goal: object, **kwargs: object) -> Route:
        pts = np.array([[1.0, 3.0], [3.0, 3.0], [1.2, 3.3], [6.5, 3.0]])
        return Route(waypoints=pts, length=0.0, inflate=0.0, clearance=0.0, planner="rrtstar", iterations=1,
                     seconds=0.0)

    monkeypatch.setattr(planner_module, "plan_route", u_turn)
    from dataclasses import replace

    uncut = replace(SETTINGS, max_turn=np.pi, retry_slacks=())  # no corner cutting, no second route
    with pytest.raises(NoPlanError, match="no certified plan: waypoints: the target .* lies behind") as info:
        Planner(library, uncut).plan(_wall(1.2), [1.0, 3.0, 0.0], [6.5, 3.0])
    assert info.value.stage == "maneuver"


def test_nominal_flight_read_from_the_maneuver_matches_the_integrated_one(library: Library) -> None:
    from aeroprim.planning._certify import NOMINAL_ALLOWANCE, nominal_on_reference

    plan = Planner(library, SETTINGS).plan(_wall(1.2), [1, 3], [6.5, 4.5], rng=0)
    exact = nominal_on_reference(plan.maneuver, plan.start)
    assert exact is not None
    integrated = fly(plan.maneuver.reference(), plan.start[None], np.zeros((1, 2)), gains=SETTINGS.gains)
    on = plan.tube.t <= plan.horizon  # after the horizon: the terminal ball around the goal
    gap = float(np.max(np.abs(integrated.x[0, on, :2] - exact.x[0, on, :2])))
    assert gap < NOMINAL_ALLOWANCE, gap
    np.testing.assert_allclose(plan.tube.center[on], exact.x[0, on, :2])


def test_a_slow_start_is_refused_with_a_hint_and_a_faster_one_certified(library: Library) -> None:
    """The tube's sound turn-rate bound grows like 1 / speed: from 0.05 m/s it passes the limit at once (the
    refusal says so and suggests a faster start), from 0.15 m/s the same wall's plan is certified."""
    planner = Planner(library, SETTINGS)
    with pytest.raises(NoPlanError) as info:
        planner.plan(_wall(1.2), [1.0, 3.0, 0.0, 0.05], [6.5, 3.0], rng=0)
    msg = str(info.value)
    assert "horizon ends at t = 0.0 s" in msg and "turn rate" in msg and "faster start speed" in msg, msg
    plan = planner.plan(_wall(1.2), [1.0, 3.0, 0.0, 0.15], [6.5, 3.0], rng=0)
    assert plan.clearance >= SETTINGS.margin
