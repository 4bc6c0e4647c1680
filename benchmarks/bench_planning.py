"""Planning through seeded random forests: the certified-clearance planner against OMPL RRT* flown the same way.

2-D: ``AEROPRIM_PLAN_WORLDS`` worlds (default 4; the issue's full size is 100) of 12 x 12 m with square trees
(0.5 m, RotorPy's ``random_forest`` construction, :func:`aeroprim.planning.random_forest`), from sparse (5
trees) to dense (45), a random start near (1, 1) and goal near (11, 11) each. Both methods get the same world,
start, goal and OMPL budget (``iterations``):

* **aeroprim**: :meth:`Planner.plan` (warm library, margin 0.1 m, wind bound 0.02 m/s, start box +-5 cm,
  +-2 deg, +-2 cm/s), then ``AEROPRIM_PLAN_FLIGHTS`` (default 10) Monte-Carlo flights (box corners and wind
  draws) of its maneuver under input-output linearization;
* **baseline**: OMPL RRT* on the free space inflated by the margin only, its path simplified and flown at a
  constant 0.2 m/s (the reference's derivatives by finite differences) by the same controller, under the same
  draws.

Reported: success (every flight ends within 0.3 m of the goal and never touches a tree), certified rate (a tube
was issued), planning time median and p99 (s; the machine is shared and loaded: compare ratios), flown
clearance minimum, path time (s), and the certified plans whose flights ever left their tube or touched an
obstacle (goal 0). The library: ``AEROPRIM_PLAN_LIBRARY`` (a file), else a 6-goal grid is built first (MPC).
"""

from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from aeroprim._errors import AeroprimError
from aeroprim.control import Reference
from aeroprim.library import BuildSettings, build_library, open_library, parse_grid
from aeroprim.planning import (
    Planner,
    PlanSettings,
    Uncertainty,
    World,
    fly,
    global_route,
    random_forest,
    sample_conditions,
)
from aeroprim.planning._route import densify

GRID = "x=0.5:1.5:3,y=-0.5:0.5:3,beta=0"
SETTINGS = PlanSettings(margin=0.1, uncertainty=Uncertainty(wind=0.02), iterations=1500)


def _library() -> Path:
    given = os.environ.get("AEROPRIM_PLAN_LIBRARY")
    if given:
        return Path(given)
    from aeroprim.control.mpc import MPCSettings

    path = Path(tempfile.mkdtemp(prefix="bench-planning-")) / "lib.sqlite"
    build_library(parse_grid(GRID, ("x", "y", "beta")), library=path, workers=1,
                  settings=BuildSettings(mpc=MPCSettings(horizon=20, q_terminal=(50.0, 50.0, 5.0)).to_dict()))
    return path


def _worlds(n: int) -> list[tuple[World, np.ndarray, np.ndarray]]:
    out = []
    for i, trees in enumerate(np.linspace(5, 45, n).round().astype(int)):
        rng = np.random.default_rng(1000 + i)
        start, goal = rng.uniform(0.6, 1.6, 2), rng.uniform(10.4, 11.4, 2)
        world = random_forest([0, 0], [12, 12], int(trees), keep_clear=[start, goal], clear_radius=1.2, rng=rng,
                              name=f"forest-{i}-{trees}")
        out.append((world, start, goal))
    return out


def _judge(world: World, xs: np.ndarray, goal: np.ndarray) -> tuple[bool, float]:
    pos = xs[:, :, :2]
    clear = np.minimum(world.signed_distance(pos), world.bounds_distance(pos))
    ok = bool(np.all(clear > 0.0) and np.all(np.linalg.norm(pos[:, -1] - goal, axis=1) <= 0.3))
    return ok, float(np.min(clear))


def _baseline_reference(points: np.ndarray, speed: float, dt: float) -> Reference:
    dense = densify(points, speed * dt / 4)
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(dense, axis=0), axis=1))])
    t = np.arange(0.0, s[-1] / speed + dt / 2, dt)
    y = np.stack([np.interp(speed * t, s, dense[:, k]) for k in range(2)], axis=1)
    return Reference.from_samples(t, y, names=("x", "y"))


def _row(name: str, r: dict[str, Any]) -> str:
    times = np.array(r["times"]) if r["times"] else np.array([np.nan])
    n = max(1, r["n"])
    clear = min(r["clear"]) if r["clear"] else float("nan")
    path = float(np.median(r["path"])) if r["path"] else float("nan")
    return (f"{name:<10}{r['ok'] / n:>9.0%}{r['cert'] / n:>11.0%}{np.median(times):>10.3g}"
            f"{np.quantile(times, 0.99):>9.3g}{clear:>11.3f}{path:>10.1f}{r['violated']:>10d}")


def main() -> None:
    n_worlds = int(os.environ.get("AEROPRIM_PLAN_WORLDS", "4"))
    n_flights = int(os.environ.get("AEROPRIM_PLAN_FLIGHTS", "10"))
    lib_path = _library()
    ours: dict[str, Any] = {"n": 0, "ok": 0, "cert": 0, "times": [], "clear": [], "path": [], "violated": 0}
    base: dict[str, Any] = {"n": 0, "ok": 0, "cert": 0, "times": [], "clear": [], "path": [], "violated": 0}
    with open_library(lib_path, readonly=True) as lib:
        planner = Planner(lib, SETTINGS)
        for i, (world, start, goal) in enumerate(_worlds(n_worlds)):
            gen = np.random.default_rng(i)
            # heading offsets around 0: added to the plan's (or the route's) initial heading below
            x0, wind = sample_conditions(np.array([*start, 0.0, SETTINGS.start_speed]), SETTINGS.uncertainty,
                                         n_flights, gen)
            ours["n"] += 1
            t0 = time.perf_counter()
            try:
                plan = planner.plan(world, start, goal, rng=i)
            except AeroprimError as exc:
                ours["times"].append(time.perf_counter() - t0)
                print(f"  {world.name}: aeroprim refused: {exc}", flush=True)
                plan = None
            if plan is not None:
                ours["times"].append(time.perf_counter() - t0)
                ours["cert"] += 1
                xa = x0.copy()
                xa[:, 2] += plan.start[2]
                flights = fly(plan.maneuver.reference(), xa, wind, gains=SETTINGS.gains)
                ok, clear = _judge(world, flights.x, goal)
                inside = bool(np.all(plan.tube.contains(flights.x[:, :, :2])))
                ours["ok"] += ok
                ours["clear"].append(clear)
                ours["path"].append(plan.maneuver.duration)
                ours["violated"] += (not inside) or clear <= 0.0
                print(f"  {world.name}: aeroprim certified {plan.clearance:.3f} m, flown {clear:.3f} m, "
                      f"inside tube {inside}, {time.perf_counter() - t0:.1f} s", flush=True)
            base["n"] += 1
            t0 = time.perf_counter()
            try:
                route = global_route(world, start, goal, inflate=SETTINGS.margin, iterations=SETTINGS.iterations,
                                     time_limit=SETTINGS.time_limit, rng=i)
            except AeroprimError as exc:
                base["times"].append(time.perf_counter() - t0)
                print(f"  {world.name}: baseline found no route: {exc}", flush=True)
                continue
            base["times"].append(time.perf_counter() - t0)
            ref = _baseline_reference(route.waypoints, 0.2, SETTINGS.dt)
            d = route.waypoints[1] - route.waypoints[0]
            xb = x0.copy()
            xb[:, 2] += np.arctan2(d[1], d[0])
            flights = fly(ref, xb, wind, gains=SETTINGS.gains)
            ok, clear = _judge(world, flights.x, goal)
            base["ok"] += ok
            base["clear"].append(clear)
            base["path"].append(float(ref.t[-1]))
            print(f"  {world.name}: baseline flown {clear:.3f} m, success {ok}", flush=True)
    print(f"\n{n_worlds} worlds, {n_flights} flights each (machine shared and loaded: compare ratios)")
    print(f"{'method':<10}{'success':>9}{'certified':>11}{'median s':>10}{'p99 s':>9}{'clear min':>11}"
          f"{'path s':>10}{'violated':>10}")
    print(_row("aeroprim", ours))
    print(_row("RRT*", base))


if __name__ == "__main__":
    main()
