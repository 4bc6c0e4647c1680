"""What keeps the 2-D planner fast without weakening it: the cached tube radius, the slowed pieces' durations, the
time-bounded refinement and the retry with a route further from the obstacles (a plan counts only through its
tube's clearance, whichever way it was found)."""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import replace
from typing import Any

import numpy as np
import pytest
from _synthlib import grid_library
from hypothesis import given, settings
from hypothesis import strategies as st

from aeroprim.library import Library
from aeroprim.planning import Box, NoPlanError, Planner, PlanSettings, Route, Uncertainty, World
from aeroprim.planning._iol_tube import error_radius, grid_error_radius
from aeroprim.planning._maneuver import PieceSource, build_maneuver, slower_duration
from aeroprim.planning._refine import refine_offsets

SETTINGS = PlanSettings(uncertainty=Uncertainty(wind=0.02), iterations=400)


@pytest.fixture(scope="module")
def lib(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Library]:
    with grid_library(tmp_path_factory.mktemp("budget") / "lib.sqlite") as library:
        yield library


def _wall(gap: float) -> World:
    return World([0, 0], [8, 6], (Box([3.5, 0], [4.0, 3 - gap / 2]), Box([3.5, 3 + gap / 2], [4.0, 6])),
                 name="wall")


@settings(max_examples=25, deadline=None)
@given(n=st.integers(2, 3000), speed=st.floats(0.0, 0.5))
def test_the_cached_tube_radius_is_the_error_bound_on_its_grid(n: int, speed: float) -> None:
    s = SETTINGS
    pos, vel = grid_error_radius(s.dt, n, s.gains, s.uncertainty, speed)
    m = 600
    while m < n:
        m *= 2
    want_pos, want_vel = error_radius(s.dt * np.arange(m), s.gains, s.uncertainty, speed)
    np.testing.assert_array_equal(pos, want_pos[:n])
    np.testing.assert_array_equal(vel, want_vel[:n])
    assert pos.shape == (n, 2) and not pos.flags.writeable
    if n == 600:  # the grid it is computed on: the uncached bound exactly
        np.testing.assert_array_equal(pos, error_radius(s.dt * np.arange(n), s.gains, s.uncertainty, speed)[0])


@settings(max_examples=200, deadline=None)
@given(tau=st.floats(0.05, 200.0), dt=st.sampled_from([0.01, 0.05, 0.1, 0.2]))
def test_a_slowed_duration_is_longer_on_the_steps_grid(tau: float, dt: float) -> None:
    d = slower_duration(tau, dt)
    assert d >= tau - 1e-9
    assert abs(d / dt - round(d / dt)) < 1e-6
    assert d <= max(tau * 1.02 + dt, dt) + 1e-9  # at most one step of 2 % (or of dt) slower


def test_slowed_durations_are_few() -> None:
    seen = set()
    tau = 3.0
    while tau < 100.0:
        tau = slower_duration(tau * 1.0001, 0.1)
        seen.add(round(tau, 6))
    assert len(seen) < 200


def test_refinement_with_no_time_returns_the_first_maneuver(lib: Library) -> None:
    src = PieceSource(lib)
    wp = np.array([[1.0, 3.0], [6.5, 3.0]])
    first = build_maneuver(src, wp, np.array([0.15, 0.0]), dt=0.1, handover=0.8)
    got, used = refine_offsets(_wall(1.0), src, wp, np.array([0.15, 0.0]), first, need=10.0, a_lim=0.1,
                               updates=4, rollouts=4, noise=0.1, dt=0.1, handover=0.8,
                               rng=np.random.default_rng(0), time_limit=0.0)
    assert got is first and used == 0


@settings(max_examples=6, deadline=None)
@given(gap=st.floats(0.6, 1.6), limit=st.sampled_from([1e-4, 0.05, 0.3]))
def test_a_time_bounded_refinement_never_certifies_below_the_margin(lib: Library, gap: float, limit: float) -> None:
    s = replace(SETTINGS, refine_updates=3, refine_rollouts=3, refine_time_limit=limit, retry_slacks=())
    world = _wall(gap)
    try:
        plan = Planner(lib, s).plan(world, [1.0, 3.0], [6.5, 3.3], rng=0)
    except NoPlanError as exc:
        assert exc.stage == "route" or exc.clearance < s.margin
        return
    assert plan.clearance >= s.margin
    on = plan.tube.t <= plan.horizon  # the certificate is the tube's: recompute it from the tube
    sd = np.minimum(world.signed_distance(plan.tube.center[on]), world.bounds_distance(plan.tube.center[on]))
    assert float(np.min(sd - np.hypot(*plan.tube.radius[on].T))) >= plan.clearance - 1e-9


def test_a_tube_short_on_the_first_route_is_certified_on_a_further_one(lib: Library,
                                                                       monkeypatch: pytest.MonkeyPatch) -> None:
    import aeroprim.planning._planner as planner_module

    world = World([0, 0], [8, 6], (Box([3.0, 3.2], [4.0, 6.0]),), name="block")
    real = planner_module.global_route
    calls: list[float] = []

    def hugging(w: World, start: Any, goal: Any, *, radius: float, margin: float, **kwargs: Any) -> Route:
        inflate = radius + margin
        calls.append(inflate)
        near = 0.2 * inflate  # a first route that grazes the block's corner, closer than it should
        corner = np.array([3.0, 3.2]) + near * np.array([-math.sqrt(0.5), -math.sqrt(0.5)])
        pts = np.array([start, corner, [4.5, 3.2 - near], goal], dtype=float)
        return Route(waypoints=pts, length=float(np.sum(np.linalg.norm(np.diff(pts, axis=0), axis=1))),
                     inflate=inflate, clearance=near, planner="test", iterations=1, seconds=0.0)

    def counted(w: World, start: Any, goal: Any, *, inflate: float, **kwargs: Any) -> Route:
        calls.append(inflate)
        return real(w, start, goal, inflate=inflate, **kwargs)

    monkeypatch.setattr(planner_module, "plan_route", hugging)
    monkeypatch.setattr(planner_module, "global_route", counted)
    s = replace(SETTINGS, route_slack=0.0, retry_slacks=(0.3,))
    planner = Planner(lib, s)
    r = planner.tube_radius(s.start_speed)
    plan = planner.plan(world, [1.0, 3.0], [7.0, 3.0], rng=0)
    assert len(calls) == 2 and calls[1] == pytest.approx(r + s.margin + 0.3)
    assert plan.clearance >= s.margin and "retry" in plan.seconds
    no_retry = Planner(lib, replace(s, retry_slacks=()))
    calls.clear()
    with pytest.raises(NoPlanError, match=r"1 route\(s\)") as info:
        no_retry.plan(world, [1.0, 3.0], [7.0, 3.0], rng=0)
    assert info.value.stage == "tube" and info.value.clearance < s.margin


def test_a_horizon_ended_by_a_saturated_input_is_refused_saying_which_and_when(lib: Library) -> None:
    world = World([0, 0], [8, 6], (Box([3.5, 0], [4.0, 1.0]), Box([3.5, 5.0], [4.0, 6])), name="wall")
    # every maneuver tried (the pieces from the first cut and from the library's reach, each at three speed
    # limits) leaves 2 % of its turn-rate or acceleration limit within the first second (at 5 % the slowest
    # led one is certified)
    s = replace(SETTINGS, input_fraction=0.02)
    with pytest.raises(NoPlanError, match=r"horizon ends at t = [\d.]+ s of the [\d.]+ s maneuver \(the nominal "
                       r"flight's (turn rate|acceleration) reaches .* at t = [\d.]+ s, beyond 2% of its limit") as info:
        Planner(lib, s).plan(world, [1.0, 3.0], [6.5, 3.0], rng=0)
    assert "ball of radius" in str(info.value) and info.value.stage == "tube"


def test_refinement_builds_its_candidates_at_the_first_maneuvers_limits(lib: Library) -> None:
    world = _wall(1.2)
    src = PieceSource(lib)
    wp, v0 = np.array([[1.0, 3.0], [6.5, 3.0]]), np.array([0.15, 0.0])
    first = build_maneuver(src, wp, v0, dt=0.1, handover=0.8, speed_limit=0.2, accel_limit=0.05)
    assert first.limits == (0.2, 0.05)
    best, used = refine_offsets(world, src, wp, v0, first, need=10.0, a_lim=1.0, updates=1, rollouts=2, noise=0.1,
                                dt=0.1, handover=0.8, rng=np.random.default_rng(0))
    assert used == 1 and best is not first  # need = 10 m: every candidate scores, some lower than the first
    assert best.limits == first.limits
    assert float(np.max(np.hypot(best.yd[:, 0], best.yd[:, 1]))) <= 0.2 * (1 + 1e-9)
