"""Plans from a slow start with the README's library (the default MPC preset): its short first piece brakes the
UAV (0.15 -> 0.05 m/s), the tube's turn-rate bound (~ 1 / speed) ends the horizon near the start, and the planner
then aims the first piece at the library's reach, which certifies the README's gap example from the default
start speed; from any start a plan is certified (its flights stay in the tube) or refused saying why."""

from __future__ import annotations

import math
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aeroprim.library import Library, build_library, open_library, parse_grid
from aeroprim.planning import NoPlanError, Plan, Planner, PlanSettings, Uncertainty, fly, sample_conditions
from aeroprim.planning._certify import assess
from aeroprim.planning._maneuver import build_maneuver
from aeroprim.planning._world_io import load_world

pytestmark = pytest.mark.filterwarnings("ignore::DeprecationWarning", "ignore::ResourceWarning")

ROOT = Path(__file__).resolve().parents[2]
#: The README's planning library (``aeroprim library build --system uav2d --goals ...``, the default preset).
GRID = parse_grid("x=0.5:1.5:3,y=-0.5:0.5:3,beta=0", ("x", "y", "beta"))
SETTINGS = PlanSettings(uncertainty=Uncertainty(wind=0.02))  # the README's --wind 0.02, every other default
WORLD = load_world(ROOT / "examples" / "worlds" / "gap.json")


@pytest.fixture(scope="module")
def library(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Library]:
    path = tmp_path_factory.mktemp("readmelib") / "plan.sqlite"
    assert build_library(GRID, library=path, workers=1).n_stored == 9
    with open_library(path, readonly=True) as lib:
        yield lib


def _flown_inside(plan: Plan, n: int) -> bool:
    """``n`` Monte-Carlo flights of the plan (the box's and the wind's corners first) stay in its tube and clear."""
    x0, wind = sample_conditions(plan.start, SETTINGS.uncertainty, n, np.random.default_rng(0))
    pos = fly(plan.maneuver.reference(), x0, wind, gains=SETTINGS.gains).x[:, :, :2]
    clear = np.minimum(WORLD.signed_distance(pos), WORLD.bounds_distance(pos))
    return bool(np.all(plan.tube.contains(pos)) and np.all(clear > 0.0))


def test_the_readme_gap_plan_from_the_default_start_speed_is_certified(library: Library) -> None:
    planner = Planner(library, SETTINGS)
    plan = planner.plan(WORLD, [1.0, 4.0], [9.0, 6.0], rng=0)
    assert plan.start[3] == SETTINGS.start_speed == 0.15
    assert plan.clearance >= SETTINGS.margin and plan.maneuver.lead
    assert _flown_inside(plan, 64)  # the start box's and the wind's corners
    # why: the pieces from the first cut (0.3 m ahead, short of the library's goals) brake the UAV, at every speed
    # limit the planner tries, and the tube's horizon ends within the first seconds
    wp, v0 = plan.route.waypoints, 0.15 * np.array([math.cos(plan.start[2]), math.sin(plan.start[2])])
    for slower in (1.0, 0.6, 0.35):
        m = build_maneuver(planner.source, wp, v0, dt=SETTINGS.dt, handover=SETTINGS.handover,
                           speed_limit=0.45 * slower, accel_limit=0.3 * slower**2)
        speed = np.hypot(m.yd[:, 0], m.yd[:, 1])
        assert float(speed[: round(3.0 / SETTINGS.dt)].min()) < 0.07  # braked from 0.15 m/s
        first = assess(WORLD, m, plan.start, plan.goal, SETTINGS)
        assert first.clearance < SETTINGS.margin and first.horizon < 3.0 and "turn rate" in first.horizon_reason
    speed = np.hypot(plan.maneuver.yd[:, 0], plan.maneuver.yd[:, 1])
    assert float(speed[: round(3.0 / SETTINGS.dt)].min()) >= 0.14


@settings(max_examples=8, deadline=None)
@given(speed=st.floats(0.05, 0.3), turn=st.floats(-0.4, 0.4), dx=st.floats(-0.3, 0.3), dy=st.floats(-0.3, 0.3))
def test_a_plan_from_a_slow_start_is_certified_or_refused_saying_why(library: Library, speed: float, turn: float,
                                                                     dx: float, dy: float) -> None:
    planner = Planner(library, SETTINGS)
    start = [1.0 + dx, 4.0 + dy, 0.285 + turn, speed]  # 0.285 rad: along the route's first segment
    try:
        plan = planner.plan(WORLD, start, [9.0, 6.0], rng=0)
    except NoPlanError as exc:
        msg = str(exc)
        assert msg.startswith("no certified plan: ")
        if exc.stage == "tube":
            assert exc.clearance < SETTINGS.margin
            assert f"{exc.clearance:.2f} m, less than the margin 0.10 m" in msg
            if "horizon ends" in msg and "turn rate" in msg:
                assert "faster start speed" in msg
        return
    assert plan.clearance >= SETTINGS.margin
    assert _flown_inside(plan, 16)
