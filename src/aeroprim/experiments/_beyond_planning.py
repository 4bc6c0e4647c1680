"""Beyond the paper: certified planning through a seeded forest, in 2-D (the UAV) and in 3-D (RotorPy's quadrotor).

Each scenario makes its own small library, plans once from a start to a goal across the forest, and flies the
plan under Monte-Carlo draws of the uncertainty it is certified for; the numbers are measured on those flights.

- :func:`planning_forest_2d`: a 12 x 12 m forest of 25 square trees (:func:`aeroprim.planning.random_forest`),
  a library of 6 MPC primitives (``x = 0.5:1.5:2``, ``y = -0.5:0.5:3``), margin 0.1 m, wind bound 0.02 m/s,
  flights of the closed loop under input-output linearization (box corners and wind draws).
- :func:`planning_forest_3d`: RotorPy's own ``World.random_forest`` (25 trees, seeded), the 8 minimum-snap
  planning pieces, Crazyflie in Dryden wind, the tube radius measured by RotorPy calibration flights (not
  rigorous), and RotorPy flights of the plan.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["PlanningForestResult", "planning_forest_2d", "planning_forest_3d"]

#: The 2-D library's goals (MPC primitives from the origin, heading 0).
GRID_2D = "x=0.5:1.5:2,y=-0.5:0.5:3,beta=0"
#: The 3-D scenario's wind.
WIND_3D = "dryden:0.5,0,0,0.3,0.3,0.1"


@dataclass(frozen=True, eq=False)
class PlanningForestResult:
    """A plan through a forest and its Monte-Carlo flights.

    Attributes
    ----------
    kind : {"2-D forest", "3-D forest"}
    world : World
    plan : Plan or QuadrotorPlan
    flights : Flights or QuadFlights
    numbers : dict of str to float
        ``certified_clearance_m``, ``tube_radius_m``, ``flown_clearance_min_m``, ``flights``,
        ``flights_outside_tube``, ``flights_touching_obstacles``, ``planning_seconds`` (warm: the library's pieces
        and, in 3-D, the tube's calibration done), ``path_seconds``, ``setup_seconds`` (library and calibration).
    """

    kind: str
    world: Any
    plan: Any
    flights: Any
    numbers: dict[str, float]


def planning_forest_2d(workdir: Path, *, seed: int = 0, flights: int = 20) -> PlanningForestResult:
    """Plan the 2-D UAV across a seeded forest and fly it; see the module docstring.

    Parameters
    ----------
    workdir : Path
        Where the library is built.
    seed : int
    flights : int
    """
    from aeroprim.control.mpc import MPCSettings
    from aeroprim.library import BuildSettings, build_library, open_library, parse_grid
    from aeroprim.planning import Planner, PlanSettings, Uncertainty, fly, random_forest, sample_conditions

    t0 = time.perf_counter()
    path = Path(workdir) / "planning-2d.sqlite"
    with open_library(path) as lib:
        have = len(lib.names(system="uav2d"))
    if have < 6:  # a library build resumes: the goals already stored are skipped
        build_library(parse_grid(GRID_2D, ("x", "y", "beta")), library=path, workers=1,
                      settings=BuildSettings(mpc=MPCSettings(horizon=20, q_terminal=(50.0, 50.0, 5.0)).to_dict()))
    rng = np.random.default_rng(1000 + seed)
    start, goal = rng.uniform(0.6, 1.6, 2), rng.uniform(10.4, 11.4, 2)
    world = random_forest([0, 0], [12, 12], 25, keep_clear=[start, goal], clear_radius=1.2, rng=rng,
                          name=f"forest-2d-{seed}")
    settings = PlanSettings(margin=0.1, uncertainty=Uncertainty(wind=0.02))
    with open_library(path, readonly=True) as lib:
        planner = Planner(lib, settings)
        planner.warm()  # what no query changes: the pieces' operators, the tube bound, OMPL's import
        setup = time.perf_counter() - t0
        t1 = time.perf_counter()
        plan = planner.plan(world, start, goal, rng=seed)
        planning = time.perf_counter() - t1
    x0, wind = sample_conditions(plan.start, settings.uncertainty, flights, np.random.default_rng(seed))
    flown = fly(plan.maneuver.reference(), x0, wind, gains=settings.gains)
    pos = flown.x[:, :, :2]
    clear = np.minimum(world.signed_distance(pos), world.bounds_distance(pos))
    numbers = {"certified_clearance_m": plan.clearance, "tube_radius_m": plan.tube_radius,
               "flown_clearance_min_m": float(np.min(clear)), "flights": float(flights),
               "flights_outside_tube": float(np.sum(~plan.tube.contains(pos))),
               "flights_touching_obstacles": float(np.sum(np.min(clear, axis=1) <= 0.0)),
               "planning_seconds": planning, "path_seconds": plan.maneuver.duration, "setup_seconds": setup}
    return PlanningForestResult(kind="2-D forest", world=world, plan=plan, flights=flown, numbers=numbers)


def planning_forest_3d(workdir: Path, *, seed: int = 0, flights: int = 2,
                       calibration_flights: int = 2) -> PlanningForestResult:
    """Plan RotorPy's Crazyflie across RotorPy's seeded forest and fly it in RotorPy; see the module docstring.

    Parameters
    ----------
    workdir : Path
        Where the library of planning pieces is written.
    seed : int
    flights : int
        RotorPy flights of the plan (each about 20 s of flight).
    calibration_flights : int
        RotorPy flights that measure the tube radius.
    """
    from aeroprim.library import open_library
    from aeroprim.planning import (
        QuadPlanSettings,
        QuadrotorPlanner,
        QuadUncertainty,
        fly_plan,
        judge_flights,
        rotorpy_forest,
        store_planning_pieces,
    )

    t0 = time.perf_counter()
    path = Path(workdir) / "planning-3d.sqlite"
    if not path.exists():
        with open_library(path) as lib:
            store_planning_pieces(lib)
    rng = np.random.default_rng(2000 + seed)
    start = np.concatenate([rng.uniform(0.6, 1.6, 2), rng.uniform(0.8, 2.0, 1)])
    goal = np.concatenate([rng.uniform(8.4, 9.4, 2), rng.uniform(0.8, 2.0, 1)])
    world = rotorpy_forest(3000 + seed, 25, keep_clear=[start, goal], clear_radius=1.0,
                           name=f"rotorpy-forest-{seed}")
    settings = QuadPlanSettings(margin=0.1, uncertainty=QuadUncertainty(wind=WIND_3D),
                                calibration_flights=calibration_flights)
    with open_library(path, readonly=True) as lib:
        planner = QuadrotorPlanner(lib, settings)
        planner.calibration()
        setup = time.perf_counter() - t0
        t1 = time.perf_counter()
        plan = planner.plan(world, start, goal, rng=seed)
        planning = time.perf_counter() - t1
    flown = fly_plan(plan.maneuver, settings.uncertainty, flights, rng=seed)
    v = judge_flights(world, flown, plan.tube_radius, plan.goal)
    numbers = {"certified_clearance_m": plan.clearance, "tube_radius_m": plan.tube_radius,
               "flown_clearance_min_m": v["flown_clearance_min_m"], "flights": float(flights),
               "flights_outside_tube": float(v["flights_outside_tube"]),
               "flights_touching_obstacles": float(v["flights_touching_obstacles"]),
               "flown_error_max_m": v["flown_error_max_m"], "planning_seconds": planning,
               "path_seconds": plan.maneuver.duration, "setup_seconds": setup}
    return PlanningForestResult(kind="3-D forest", world=world, plan=plan, flights=flown, numbers=numbers)
