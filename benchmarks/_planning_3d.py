"""The 3-D half of ``bench_planning``: RotorPy's seeded forests, the quadrotor planner against RRT* + MinSnap.

Worlds: ``AEROPRIM_PLAN3D_WORLDS`` (default 2; ``--full``: 100) of RotorPy's own ``World.random_forest`` (10 x 10
x 4 m, trees 0.5 m square and 3 m tall, from 10 to 40 trees, seeded; trees within 1 m of the start or the goal
removed), a random start near (1, 1) and goal near (9, 9) at 0.8-2 m height. Crazyflie parameters, Dryden wind
``dryden:0.5,0,0,0.3,0.3,0.1``, start box +-5 cm, +-5 cm/s; ``AEROPRIM_PLAN3D_FLIGHTS`` (default 2; ``--full``:
100) RotorPy flights of each plan under SE3Control, the same draws (initial offset, gust seed) for both methods.

* **aeroprim**: :class:`QuadrotorPlanner` with a library of 8 minimum-snap pieces, warm (:meth:`warm`: the
  pieces' rollouts, and the tube's calibration, read from the calibration cache when it holds it, else
  measured by ``AEROPRIM_PLAN3D_CALIBRATION`` (default 3) RotorPy flights before any timing), margin 0.1 m.
  Timed, CPU (this process's) and wall: the first plan on each world (a world the planner has not seen: its
  inflated grid built inside), a plan for a new random start and goal in that world (seen: the grid reused),
  and a replan to the goal moved by up to 0.3 m. The process's context switches over the planning loop are
  printed: voluntary ones would be waits (sleep, I/O, threads), involuntary ones are preemption by other
  processes, which is what makes the wall time exceed the CPU time on a loaded machine.
* **baseline**: OMPL RRT* on the free space inflated by the margin only (same iterations and time limit), OMPL's
  path simplifier, RotorPy's ``MinSnap`` through its waypoints at 1 m/s average. Timed: route and MinSnap.

Reported per method: success (every flight reached the goal within 0.3 m, RotorPy's exit not a failure, and
never touched a tree), certified rate, planning time median and p99 (s), flown clearance minimum, path time
median (s), certified plans whose flights left their tube or touched a tree (goal 0); for aeroprim also the
success on the worlds where the baseline succeeded (goal >= 99 %). Flights are flown together
(:func:`aeroprim.sim.fly_positions`, backend ``AEROPRIM_PLAN3D_BACKEND``, default ``auto``: RotorPy's equations
batched in numpy), ``AEROPRIM_PLAN3D_BATCH`` (default 2000) flights a batch, each batch cut into one part per worker
process (``AEROPRIM_PLAN3D_WORKERS``, default 1); one RotorPy flight of a 10 m route alone is several seconds of CPU.
The flights' CPU time printed includes the worker processes'.
"""

from __future__ import annotations

import os
import resource
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from aeroprim._errors import AeroprimError
from aeroprim.library import open_library
from aeroprim.planning import World, global_route
from benchmarks._planning_row import plan_row
from benchmarks._record import record
from benchmarks._timing import full

__all__ = ["WIND_3D", "main_3d", "worlds_3d"]

WIND_3D = "dryden:0.5,0,0,0.3,0.3,0.1"
_SETTLE = 3.0


def worlds_3d(n: int) -> list[tuple[World, np.ndarray, np.ndarray]]:
    """``n`` seeded RotorPy forests with their start and goal (see the module docstring)."""
    from aeroprim.planning import rotorpy_forest

    out = []
    for i, trees in enumerate(np.linspace(10, 40, n).round().astype(int)):
        rng = np.random.default_rng(2000 + i)
        start = np.concatenate([rng.uniform(0.6, 1.6, 2), rng.uniform(0.8, 2.0, 1)])
        goal = np.concatenate([rng.uniform(8.4, 9.4, 2), rng.uniform(0.8, 2.0, 1)])
        out.append((rotorpy_forest(3000 + i, int(trees), keep_clear=[start, goal], clear_radius=1.0), start, goal))
    return out


def _minsnap_path(points: np.ndarray) -> np.ndarray:
    """The route's vertices without those within 0.15 m of the previous one (RotorPy's MinSnap merges them)."""
    keep = [points[0]]
    for p in points[1:-1]:
        if np.linalg.norm(p - keep[-1]) > 0.15:
            keep.append(p)
    if len(keep) > 1 and np.linalg.norm(points[-1] - keep[-1]) <= 0.15:
        keep.pop()
    return np.array([*keep, points[-1]])


def _cpu() -> float:
    """CPU seconds of this process and of its finished children (the flights' worker processes)."""
    return time.process_time() + sum(getattr(resource.getrusage(resource.RUSAGE_CHILDREN), k)
                                     for k in ("ru_utime", "ru_stime"))


def _new() -> dict[str, Any]:
    return {"n": 0, "ok": [], "cert": 0, "times": [], "cpu": [], "replan": [], "replan_cpu": [], "seen": [],
            "seen_cpu": [], "clear": [], "path": [], "violated": 0, "flights": 0, "outside": 0, "touching": 0,
            "error_max": 0.0, "stages": []}


def _row(name: str, r: dict[str, Any]) -> str:
    return plan_row(name, r, sum(r["ok"]))


def _record(name: str, r: dict[str, Any]) -> None:
    n = max(1, r["n"])
    times = np.array(r["times"]) if r["times"] else np.array([np.nan])
    group = "planning 3-D"
    record(group, f"{name} success", sum(r["ok"]) / n, "fraction")
    record(group, f"{name} certified", r["cert"] / n, "fraction")
    record(group, f"{name} planning time median", float(np.median(times)))
    record(group, f"{name} planning time p99", float(np.quantile(times, 0.99)))
    if r["cpu"]:
        record(group, f"{name} planning CPU time median", float(np.median(r["cpu"])))
    if r["replan"]:
        record(group, f"{name} replanning time median", float(np.median(r["replan"])))
        record(group, f"{name} replanning CPU time median", float(np.median(r["replan_cpu"])))
    if r["seen"]:
        record(group, f"{name} planning time median, new start and goal in a seen world", float(np.median(r["seen"])))
        record(group, f"{name} planning CPU time median, new start and goal in a seen world",
               float(np.median(r["seen_cpu"])))
    if r["clear"]:
        record(group, f"{name} flown clearance min", min(r["clear"]), "m")
    if r["path"]:
        record(group, f"{name} path time median", float(np.median(r["path"])))
    record(group, f"{name} certified plans violated", r["violated"], "plans")


def main_3d() -> None:
    from aeroprim.io import minsnap_trajectory
    from aeroprim.planning import (
        QuadPlanSettings,
        QuadrotorPlanner,
        QuadUncertainty,
        judge_flights,
        start_offsets,
        store_planning_pieces,
    )

    n_worlds = int(os.environ.get("AEROPRIM_PLAN3D_WORLDS", "100" if full() else "2"))
    n_flights = int(os.environ.get("AEROPRIM_PLAN3D_FLIGHTS", "100" if full() else "2"))
    workers = int(os.environ.get("AEROPRIM_PLAN3D_WORKERS", "1"))
    backend = os.environ.get("AEROPRIM_PLAN3D_BACKEND", "auto")
    settings = QuadPlanSettings(margin=0.1, uncertainty=QuadUncertainty(wind=WIND_3D),
                                calibration_flights=int(os.environ.get("AEROPRIM_PLAN3D_CALIBRATION", "3")))
    lib_path = Path(tempfile.mkdtemp(prefix="bench-planning-3d-")) / "lib.sqlite"
    with open_library(lib_path) as lib:
        store_planning_pieces(lib)
    ours, base = _new(), _new()
    worlds = worlds_3d(n_worlds)
    plans: list[Any] = []
    routes: list[Any] = []
    t_ends: list[float] = []
    with open_library(lib_path, readonly=True) as lib:
        planner = QuadrotorPlanner(lib, settings, cache=True)
        t0 = time.perf_counter()
        cal = planner.warm().calibration()
        print(f"  tube calibration ({cal.origin}, {cal.cache_file}): {settings.calibration_flights} RotorPy "
              f"flights, max error {cal.max_error:.3f} m, radius {cal.radius:.3f} m (x{settings.safety:g}; not "
              f"rigorous); warm in {time.perf_counter() - t0:.1f} s", flush=True)
        record("planning 3-D", "tube radius (calibrated)", cal.radius, "m")
        load0 = os.getloadavg()[0]
        ctx = [0, 0]  # voluntary, involuntary context switches during aeroprim's plans
        seen_cert = 0
        ru0 = resource.getrusage(resource.RUSAGE_SELF)
        c_plan = 0.0
        for i, (world, start, goal) in enumerate(worlds):
            ours["n"] += 1
            t0, c0 = time.perf_counter(), time.process_time()
            try:
                plan = planner.plan(world, start, goal, rng=i)
            except AeroprimError as exc:
                plan = None
                print(f"  {world.name}: aeroprim refused: {exc}", flush=True)
            ours["times"].append(time.perf_counter() - t0)
            ours["cpu"].append(time.process_time() - c0)
            c_plan += ours["cpu"][-1]
            pair = np.random.default_rng(5000 + i)  # a new start and goal in this world, drawn as the first were
            s2 = np.concatenate([pair.uniform(0.6, 1.6, 2), pair.uniform(0.8, 2.0, 1)])
            g2 = np.concatenate([pair.uniform(8.4, 9.4, 2), pair.uniform(0.8, 2.0, 1)])
            if min(float(world.signed_distance(s2)), float(world.signed_distance(g2))) > 0.5:  # not in a tree
                t0, c0 = time.perf_counter(), time.process_time()
                try:
                    planner.plan(world, s2, g2, rng=i)
                    seen_cert += 1
                except AeroprimError:
                    pass
                ours["seen"].append(time.perf_counter() - t0)  # refusals too, as for the first plans
                ours["seen_cpu"].append(time.process_time() - c0)
                c_plan += ours["seen_cpu"][-1]
            if plan is not None:
                ours["cert"] += 1
                ours["stages"].append(plan.cpu_seconds)
                moved = goal + np.random.default_rng(i).uniform(-0.3, 0.3, 3)
                t0, c0 = time.perf_counter(), time.process_time()
                try:
                    planner.plan(world, start, moved, rng=i)
                    ours["replan"].append(time.perf_counter() - t0)
                    ours["replan_cpu"].append(time.process_time() - c0)
                except AeroprimError:
                    pass
                c_plan += time.process_time() - c0
            ru1 = resource.getrusage(resource.RUSAGE_SELF)
            ctx[0] += ru1.ru_nvcsw - ru0.ru_nvcsw
            ctx[1] += ru1.ru_nivcsw - ru0.ru_nivcsw
            plans.append(plan)
            base["n"] += 1
            t0, c0 = time.perf_counter(), time.process_time()
            try:
                route = global_route(world, start, goal, inflate=settings.margin, iterations=settings.iterations,
                                     time_limit=settings.time_limit, rng=i)
                pts = _minsnap_path(route.waypoints)
                t_ends.append(float(minsnap_trajectory(pts, v_avg=1.0).t_keyframes[-1]))
            except AeroprimError as exc:
                pts = None
                t_ends.append(float("nan"))
                print(f"  {world.name}: baseline found no route: {exc}", flush=True)
            base["times"].append(time.perf_counter() - t0)
            base["cpu"].append(time.process_time() - c0)
            routes.append(pts)
            ru0 = resource.getrusage(resource.RUSAGE_SELF)  # the next world's aeroprim plans count from here
            if plan is not None:
                print(f"  {world.name}: aeroprim certified {plan.clearance:.3f} m in {ours['times'][-1] * 1e3:.1f} ms"
                      f" ({plan.route.planner}, {', '.join(f'{k} {v * 1e3:.1f}' for k, v in plan.seconds.items())}"
                      f" ms), replan {ours['replan'][-1] * 1e3 if ours['replan'] else float('nan'):.1f} ms",
                      flush=True)
        print(f"  new start and goal in a seen world: {seen_cert} of {len(ours['seen'])} certified", flush=True)
        print(f"  aeroprim's plans: {c_plan:.2f} s CPU, {ctx[0]} voluntary and {ctx[1]} involuntary context "
              f"switches (load average {load0:.1f} -> {os.getloadavg()[0]:.1f})", flush=True)
    from aeroprim.planning import QuadFlights
    from aeroprim.sim import FlightJob, fly_positions, parse_wind

    wind = parse_wind(WIND_3D)
    t0 = time.perf_counter()
    c0 = _cpu()
    n_flown = 0
    per_batch = max(1, int(os.environ.get("AEROPRIM_PLAN3D_BATCH", "2000")) // max(1, 2 * n_flights))
    print(f"  flying {n_flights} RotorPy draws of every plan, {per_batch} worlds per batch ({backend} backend)",
          flush=True)
    for w0 in range(0, n_worlds, per_batch):
        jobs: list[Any] = []
        owners: list[tuple[str, int]] = []
        offsets_of: dict[int, np.ndarray] = {}
        for i in range(w0, min(n_worlds, w0 + per_batch)):
            gen = np.random.default_rng(i)  # the draws fly_plan(rng=i) makes
            offsets = start_offsets(settings.uncertainty, n_flights, gen)
            seeds = gen.integers(0, 2**31 - 1, n_flights)
            offsets_of[i] = offsets
            for kind in ("aeroprim", "baseline"):
                if kind == "aeroprim":
                    if plans[i] is None:
                        continue
                    traj, t_end = plans[i].maneuver.trajectory(), plans[i].maneuver.duration
                else:
                    if routes[i] is None:
                        continue
                    traj = minsnap_trajectory(routes[i], v_avg=1.0)
                    t_end = float(traj.t_keyframes[-1])
                for k in range(n_flights):
                    jobs.append(FlightJob(traj, t_end + _SETTLE, t_end, wind=wind, seed=int(seeds[k]),
                                          start_offset=offsets[k]))
                    owners.append((kind, i))
        if not jobs:
            continue
        # the batch cut into one part per worker process (numpy backend), each part a batch of its own
        part = -(-len(jobs) // workers) if backend in ("auto", "numpy") else 2048
        flown = fly_positions(jobs, "crazyflie", dt=0.01, backend=backend, workers=workers, batch_size=part)
        n_flown += len(jobs)
        own = np.array([f"{k}:{i}" for k, i in owners])
        for i in range(w0, min(n_worlds, w0 + per_batch)):
            world, _, goal = worlds[i]
            for kind, r in (("aeroprim", ours), ("baseline", base)):
                rows = np.flatnonzero(own == f"{kind}:{i}")
                if rows.size == 0:
                    r["ok"].append(False)
                    continue
                fl = QuadFlights(t=flown.t, position=flown.position[rows], reference=flown.reference[rows],
                                 exit_status=tuple(flown.exit_status[j] for j in rows), offsets=offsets_of[i],
                                 seconds=0.0)
                radius = plans[i].tube_radius if kind == "aeroprim" else np.inf
                v = judge_flights(world, fl, radius, goal)
                ok = v["flights_reached_goal"] == v["flights"] and v["flights_touching_obstacles"] == 0
                r["ok"].append(ok)
                r["clear"].append(v["flown_clearance_min_m"])
                r["flights"] += v["flights"]
                r["touching"] += v["flights_touching_obstacles"]
                if kind == "aeroprim":
                    r["path"].append(plans[i].maneuver.duration)
                    r["violated"] += (v["flights_outside_tube"] + v["flights_touching_obstacles"]) > 0
                    r["outside"] += v["flights_outside_tube"]
                    r["error_max"] = max(r["error_max"], v["flown_error_max_m"] / radius)
                    extra = (f", max error {v['flown_error_max_m']:.3f} m (tube {radius:.3f}), "
                             f"{v['flights_outside_tube']} outside")
                else:
                    r["path"].append(t_ends[i])
                    extra = ""
                print(f"  {world.name}: {kind} flown {v['flown_clearance_min_m']:.3f} m{extra}, "
                      f"{v['flights_touching_obstacles']} touching, success {ok}", flush=True)
        print(f"  {n_flown} flights so far in {time.perf_counter() - t0:.0f} s wall, "
              f"{_cpu() - c0:.0f} s CPU (this process and its workers), load average {os.getloadavg()[0]:.1f}",
              flush=True)
    wall = time.perf_counter() - t0
    print(f"  flights done: {n_flown} RotorPy flights in {wall:.0f} s wall ({n_flown / max(wall, 1e-9):.1f} "
          f"flights/s), {_cpu() - c0:.0f} s CPU on {workers} worker process(es)", flush=True)
    both = [a for a, b in zip(ours["ok"], base["ok"], strict=True) if b]
    print(f"\n3-D: {n_worlds} RotorPy forests, {n_flights} RotorPy flights each (Crazyflie, {WIND_3D}); load "
          f"average now {os.getloadavg()[0]:.1f}")
    print(f"{'method':<10}{'success':>9}{'certified':>11}{'median s':>10}{'p99 s':>9}{'clear min':>11}"
          f"{'path s':>10}{'violated':>10}")
    print(_row("aeroprim", ours))
    print(_row("RRT*+MS", base))
    for name, r in (("aeroprim", ours), ("RRT*+MS", base)):
        print(f"{name} planning CPU time (this process's, not the wall clock): median "
              f"{np.median(r['cpu']) * 1e3:.1f} ms, p99 {np.quantile(r['cpu'], 0.99) * 1e3:.1f} ms")
    if ours["stages"]:
        by = {k: float(np.median([st.get(k, 0.0) for st in ours["stages"]])) for k in ours["stages"][0]}
        print("aeroprim planning CPU time by stage, new worlds' certified plans (medians): "
              + ", ".join(f"{k} {v * 1e3:.2f} ms" for k, v in by.items() if k != "calibration"))
        for k, v in by.items():
            record("planning 3-D", f"aeroprim planning CPU time median, stage {k}", v)
    if ours["seen"]:
        print(f"aeroprim planning a new start and goal in a world it has seen ({len(ours['seen'])} worlds): CPU "
              f"median {np.median(ours['seen_cpu']) * 1e3:.1f} ms, p99 {np.quantile(ours['seen_cpu'], 0.99) * 1e3:.1f}"
              f" ms; wall median {np.median(ours['seen']) * 1e3:.1f} ms")
    print(f"aeroprim flights: {ours['flights']} RotorPy flights of {ours['cert']} certified plans, {ours['outside']} "
          f"left their tube, {ours['touching']} touched a tree (largest error {ours['error_max']:.2f} x the tube "
          f"radius); baseline: {base['touching']} of {base['flights']} flights touched a tree")
    if ours["replan"]:
        print(f"aeroprim replanning (moved goal, same world): median {np.median(ours['replan']) * 1e3:.1f} ms, "
              f"p99 {np.quantile(ours['replan'], 0.99) * 1e3:.1f} ms; CPU median "
              f"{np.median(ours['replan_cpu']) * 1e3:.1f} ms")
    if both:
        print(f"aeroprim success where the baseline succeeded: {sum(both)}/{len(both)} ({sum(both) / len(both):.0%})")
        record("planning 3-D", "aeroprim success where the baseline succeeds", sum(both) / len(both), "fraction")
    _record("aeroprim", ours)
    _record("RRT*+MinSnap", base)
