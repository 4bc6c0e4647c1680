"""Planning through seeded random forests: the certified-clearance planner against OMPL RRT* flown the same way.

2-D: ``AEROPRIM_PLAN_WORLDS`` worlds (default 4; ``--full``: 100, the issue's size) of 12 x 12 m with square trees
(0.5 m, RotorPy's ``random_forest`` construction, :func:`aeroprim.planning.random_forest`), from sparse (5
trees) to dense (45), a random start near (1, 1) and goal near (11, 11) each. Both methods get the same world,
start, goal and OMPL budget (``iterations``):

* **aeroprim**: :meth:`Planner.plan` (warm library, margin 0.1 m, wind bound 0.02 m/s, start box +-5 cm,
  +-2 deg, +-2 cm/s) in a world it has not seen (the headline times), then ``AEROPRIM_PLAN_FLIGHTS`` (default 10)
  Monte-Carlo flights (box corners and wind draws) of its maneuver under input-output linearization; then once
  more in the same world between a new start and goal (its free grids kept: the seen-world time, not flown);
* **baseline**: OMPL RRT* on the free space inflated by the margin only, its path simplified and flown at a
  constant 0.2 m/s (the reference's derivatives by finite differences) by the same controller, under the same
  draws.

Reported: success (every flight ends within 0.3 m of the goal and never touches a tree), certified rate (a tube
was issued), planning time median and p99 (s; the machine is shared and loaded: compare ratios), flown
clearance minimum, path time (s), and the certified plans whose flights ever left their tube or touched an
obstacle (goal 0). The library: ``AEROPRIM_PLAN_LIBRARY`` (a file), else a 6-goal grid is built first (MPC).
``AEROPRIM_PLAN_BASELINE=0`` leaves the baseline out (its RRT* takes seconds a world; aeroprim's rows only).

3-D (:mod:`benchmarks._planning_3d`): RotorPy's own seeded ``World.random_forest`` worlds, the quadrotor
planner (warm library, cached tube calibration) against OMPL RRT* + RotorPy ``MinSnap``, both flown in
RotorPy with Dryden wind; ``AEROPRIM_PLAN3D_WORLDS``, ``AEROPRIM_PLAN3D_FLIGHTS``, ``AEROPRIM_PLAN3D_WORKERS``.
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
from benchmarks._planning_3d import main_3d
from benchmarks._planning_row import plan_row
from benchmarks._record import record
from benchmarks._timing import full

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
    return plan_row(name, r, r["ok"])


def _record_rows(kind: str, name: str, r: dict[str, Any]) -> None:
    n = max(1, r["n"])
    times = np.array(r["times"]) if r["times"] else np.array([np.nan])
    record(f"planning {kind}", f"{name} success", r["ok"] / n, "fraction")
    record(f"planning {kind}", f"{name} certified", r["cert"] / n, "fraction")
    record(f"planning {kind}", f"{name} planning time median", float(np.median(times)))
    record(f"planning {kind}", f"{name} planning time p99", float(np.quantile(times, 0.99)))
    if r["clear"]:
        record(f"planning {kind}", f"{name} flown clearance min", min(r["clear"]), "m")
    if r["path"]:
        record(f"planning {kind}", f"{name} path time median", float(np.median(r["path"])))
    record(f"planning {kind}", f"{name} certified plans violated", r["violated"], "plans")


def main() -> None:
    part = os.environ.get("AEROPRIM_PLAN_PART", "both")
    if part in ("both", "2d"):
        main_2d()
    if part in ("both", "3d"):
        main_3d()


def main_2d() -> None:
    n_worlds = int(os.environ.get("AEROPRIM_PLAN_WORLDS", "100" if full() else "4"))
    n_flights = int(os.environ.get("AEROPRIM_PLAN_FLIGHTS", "100" if full() else "10"))
    with_baseline = os.environ.get("AEROPRIM_PLAN_BASELINE", "1") != "0"  # 0: aeroprim's rows only
    lib_path = _library()
    ours: dict[str, Any] = {"n": 0, "ok": 0, "cert": 0, "times": [], "clear": [], "path": [], "violated": 0}
    base: dict[str, Any] = {"n": 0, "ok": 0, "cert": 0, "times": [], "clear": [], "path": [], "violated": 0}
    seen: dict[str, Any] = {"n": 0, "cert": 0, "cpu": []}  # a second start/goal in a world already planned in
    with open_library(lib_path, readonly=True) as lib:
        planner = Planner(lib, SETTINGS)
        t_warm = time.perf_counter()
        built = planner.warm()  # what no query changes: the pieces' rollout operators, the tube's error bound
        print(f"  warm library: {built} rollout operators in {time.perf_counter() - t_warm:.2f} s", flush=True)
        for i, (world, start, goal) in enumerate(_worlds(n_worlds)):
            gen = np.random.default_rng(i)
            # heading offsets around 0: added to the plan's (or the route's) initial heading below
            x0, wind = sample_conditions(np.array([*start, 0.0, SETTINGS.start_speed]), SETTINGS.uncertainty,
                                         n_flights, gen)
            t0 = time.perf_counter()  # the progress line below times planning and flights together
            plan = _timed_plan(planner, world, start, goal, i, ours)
            if plan is not None:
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
            _seen_world_plan(planner, world, i, seen)
            if not with_baseline:
                continue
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
    if with_baseline:
        print(_row("RRT*", base))
    _print_stages(ours)
    if seen["cpu"]:
        cpu = np.array(seen["cpu"])
        print(f"aeroprim CPU time per plan, a new start and goal in a world planned in before (its grids kept): "
              f"median {1e3 * np.median(cpu):.1f} ms, p99 {1e3 * np.quantile(cpu, 0.99):.1f} ms; "
              f"{seen['cert']} of {seen['n']} certified")
        record("planning 2-D", "aeroprim planning CPU time median, seen world", float(np.median(cpu)))
    _record_rows("2-D", "aeroprim", ours)
    if with_baseline:
        _record_rows("2-D", "RRT*", base)


def _print_stages(r: dict[str, Any]) -> None:
    """The planner's CPU time (median, p99) and the median and p99 of each stage's wall time over its plans."""
    if r.get("cpu"):
        cpu = np.array(r["cpu"])
        print(f"aeroprim CPU time per plan: median {1e3 * np.median(cpu):.1f} ms, p99 "
              f"{1e3 * np.quantile(cpu, 0.99):.1f} ms")
        record("planning 2-D", "aeroprim planning CPU time median", float(np.median(cpu)))
    stages = r.get("stages") or []
    names = sorted({k for st in stages for k in st}, key=lambda k: (k == "total", k))
    for k in names:
        v = np.array([st.get(k, 0.0) for st in stages])
        print(f"  stage {k:<9} median {1e3 * np.median(v):8.1f} ms   p99 {1e3 * np.quantile(v, 0.99):8.1f} ms")
        record("planning 2-D", f"aeroprim stage {k} median", float(np.median(v)))


def _seen_world_plan(planner: Any, world: World, seed: int, seen: dict[str, Any]) -> None:
    """Plan once more in ``world`` (its free grids already built) between a new start and goal drawn as the
    first ones were, timed (CPU) into ``seen``; not flown."""
    rng = np.random.default_rng(5000 + seed)
    start, goal = rng.uniform(0.6, 1.6, 2), rng.uniform(10.4, 11.4, 2)
    if float(world.signed_distance(start)) < 1.0 or float(world.signed_distance(goal)) < 1.0:
        return  # the forest was drawn clear of the first start and goal only
    seen["n"] += 1
    c0 = time.process_time()
    try:
        planner.plan(world, start, goal, rng=seed)
        seen["cert"] += 1
    except AeroprimError:
        pass
    seen["cpu"].append(time.process_time() - c0)


def _timed_plan(planner: Any, world: Any, start: Any, goal: Any, seed: int, ours: dict[str, Any]) -> Any:
    """``planner.plan(...)`` timed into ``ours`` (``n``, ``times``, ``cert``); None, said on stdout, if refused."""
    ours["n"] += 1
    t0, c0 = time.perf_counter(), time.process_time()
    try:
        plan = planner.plan(world, start, goal, rng=seed)
    except AeroprimError as exc:
        print(f"  {world.name}: aeroprim refused: {exc}", flush=True)
        plan = None
    ours["times"].append(time.perf_counter() - t0)
    ours.setdefault("cpu", []).append(time.process_time() - c0)  # this process's CPU time: less load-bound
    if plan is not None:
        ours.setdefault("stages", []).append(dict(plan.seconds))
    ours["cert"] += plan is not None
    return plan

if __name__ == "__main__":
    main()
