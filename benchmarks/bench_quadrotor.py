"""Quadrotor maneuvers in RotorPy: aeroprim primitives against RotorPy's own minimum-snap planner.

On the same start, goals and duration (3 s; MinSnap's average speed set so that its trajectory lasts as long),
both flown by RotorPy's Multirotor (Crazyflie parameters) under its SE3Control:

- time to produce a new maneuver to a new goal, interleaved A B C D, the same fresh goal sequence for every
  case, each call ending with an object whose ``update(t)`` RotorPy can fly: aeroprim's library synthesis from
  a warm SQLite library (``synthesize(...).maneuver()``: the barycentric weights of the goal's Delaunay simplex
  among 8 minimum-snap primitives, and a lazy maneuver, exact, evaluated when asked), solving a new MinSnap QP
  (RotorPy's cvxopt), the same in memory (:class:`~aeroprim.sim.QuadrotorSynthesizer`), and the eager way
  (the combined primitive built and rolled out with jerk and snap, :class:`~aeroprim.sim.PrimitiveTrajectory`);
- the adapter's cost per ``update(t)`` (eager table, and the lazy maneuver) against MinSnap's ``update(t)``;
- flown maneuvers per second (one process; and two processes in a pool);
- tracking RMSE, peak thrust and peak tilt in RotorPy for 6 held-out goals, without and with Dryden wind, both
  measured over the same window (0 to the primitive's end, 1.25 x the duration, then RotorPy's settle test);
- the table of 20 flights (with ``--full``, or :func:`flights_table`): the real PX4 hop (as flown by the pilot,
  and re-targeted) and synthesized maneuvers, each without and with wind, every number measured in RotorPy,
  each beside RotorPy's MinSnap on the same waypoints and duration, in the same wind (a markdown table).

The issue's goals: within 10 % of MinSnap's tracking error, at >= 100x less time to produce a new maneuver.
"""

from __future__ import annotations

import math
import statistics
import tempfile
import time
from collections.abc import Iterator
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from aeroprim.io import minsnap_trajectory
from aeroprim.library import open_library, synthesize
from aeroprim.sim import (
    PrimitiveTrajectory,
    QuadrotorSynthesizer,
    fly,
    minsnap_primitives,
    parse_wind,
    store_quadrotor_primitives,
)
from benchmarks._record import record
from benchmarks._timing import fmt_time, full, interleaved, ratio_of_medians

START = np.array([0.0, 0.0, 1.0, 0.0])
CORNERS = np.array([[x, y, z, 0.4] for x in (1.0, 2.0) for y in (-1.0, 1.0) for z in (0.5, 2.0)])
DURATION = 3.0
DT = 0.01
WIND = "dryden:1,0,0,0.5,0.5,0.2"
PX4_LOG = Path(__file__).resolve().parents[1] / ".." / "shared" / "data" / "px4" / "sample_px4_events.ulg"


def _goals(rng: np.random.Generator, n: int) -> np.ndarray:
    lo, hi = CORNERS.min(axis=0), CORNERS.max(axis=0)
    g = lo + (hi - lo) * (0.15 + 0.7 * rng.random((n, 4)))
    g[:, 3] = rng.uniform(-0.3, 0.3, n)
    return g


def _minsnap(goal: np.ndarray) -> object:
    v_avg = float(np.linalg.norm(goal[:3] - START[:3])) / DURATION
    return minsnap_trajectory(np.vstack([START[:3], goal[:3]]), np.array([START[3], goal[3]]), v_avg=v_avg)


def _flown(flight: object) -> tuple[float, float, float, str]:
    m = flight.metrics()  # type: ignore[attr-defined]
    return m["rmse"], m["peak_thrust"], m["max_tilt"], m["exit_status"]


def _fly_minsnap(goal: np.ndarray, wind: str | None, seed: int) -> tuple[float, float, float, str]:
    """MinSnap flown and measured over the same window as a primitive (0 to its end, 1.25 x the duration)."""
    end = 1.25 * DURATION  # PrimitiveTrajectory's t_end
    return _flown(fly(_minsnap(goal), "crazyflie", wind=parse_wind(wind), dt=DT, maneuver_end=end,
                      t_final=end + 3.0, rng=seed))


def _fly_dmp(dmp: object, wind: str | None, seed: int, goal: np.ndarray | None = None) -> object:
    traj = PrimitiveTrajectory(dmp, DT, goal=goal)  # type: ignore[arg-type]
    return fly(traj, "crazyflie", wind=parse_wind(wind), dt=DT, rng=seed)


def _row(name: str, a: list[float], b: list[float], unit: str = "") -> None:
    ma, mb = statistics.median(a), statistics.median(b)
    print(f"  {name:<38} aeroprim {ma:10.4g}{unit}   MinSnap {mb:10.4g}{unit}   ratio {ma / mb:6.3f}")


def new_maneuver_times(lib: object, synthesizer: QuadrotorSynthesizer, rng: np.random.Generator,
                       rounds: int = 7) -> dict[str, list[float]]:
    """Time a new maneuver to a new goal: the warm library path, MinSnap, in memory, eager (interleaved)."""
    seed = int(rng.integers(2**32))

    def fresh() -> Iterator[np.ndarray]:
        """An endless stream of goals, the same for every case (a fast case makes ~10^5 calls on a quiet machine)."""
        stream = np.random.default_rng(seed)
        while True:
            yield from _goals(stream, 4096)

    draws = {k: fresh() for k in ("library", "memory", "eager", "minsnap")}  # one new goal per call

    def library() -> object:  # what a user of a warm library gets: weights, and a lazy, exact maneuver
        return synthesize(lib, next(draws["library"]), system="quadrotor", rollout=False).maneuver(DT)

    def memory() -> object:
        return synthesizer.maneuver(next(draws["memory"]))

    def eager() -> object:
        res = synthesize(lib, next(draws["eager"]), system="quadrotor", rollout=False)
        return PrimitiveTrajectory(res.dmp, DT)

    def plan() -> object:
        return _minsnap(next(draws["minsnap"]))

    print(f"time to produce a new maneuver to a new goal (interleaved A B C D, {rounds} rounds, the same goals for "
          "every case):")
    s = interleaved({"library": library, "minsnap": plan, "memory": memory, "eager": eager}, rounds=rounds,
                    min_time=0.2)
    med = {k: statistics.median(v) for k, v in s.items()}
    print(f"  aeroprim synthesize(...).maneuver(), warm library (lazy, exact)  {fmt_time(med['library'])}")
    print(f"  RotorPy MinSnap QP solve                                        {fmt_time(med['minsnap'])}")
    print(f"  aeroprim QuadrotorSynthesizer.maneuver (in memory, lazy)        {fmt_time(med['memory'])}")
    print(f"  aeroprim synthesize + res.dmp + eager PrimitiveTrajectory       {fmt_time(med['eager'])}")
    labels = {"library": "library path", "minsnap": "RotorPy MinSnap QP", "memory": "in memory", "eager": "eager"}
    for k, label in labels.items():
        record("new maneuver", label, med[k], note="" if k == "minsnap" else
               f"MinSnap / this {ratio_of_medians(s['minsnap'], s[k]):.1f}x")
    print(f"  ratio MinSnap / library path: {ratio_of_medians(s['minsnap'], s['library']):.1f}x (goal 100x); "
          f"MinSnap / in-memory: {ratio_of_medians(s['minsnap'], s['memory']):.1f}x; "
          f"MinSnap / eager: {ratio_of_medians(s['minsnap'], s['eager']):.1f}x")
    return s


def main() -> None:
    rng = np.random.default_rng(18)
    fits = minsnap_primitives(START, CORNERS, v_avg=1.0, n_basis=30, duration=DURATION)
    tmp = Path(tempfile.mkdtemp(prefix="bench-quadrotor-"))
    with open_library(tmp / "lib.sqlite") as lib:
        store_quadrotor_primitives(lib, fits, [f"corner-{i}" for i in range(len(fits))])
        synthesizer = QuadrotorSynthesizer([f.dmp for f in fits], DT)
        new_maneuver_times(lib, synthesizer, rng)
        goal = _goals(rng, 1)[0]
        res = synthesize(lib, goal, system="quadrotor", rollout=False)
        traj, ms, lz = PrimitiveTrajectory(res.dmp, DT), _minsnap(goal), res.maneuver(DT)
        ts = np.arange(0, round(DURATION / DT)) * DT
        it = {k: iter(np.tile(ts, 10_000)) for k in ("adapter", "lazy", "minsnap")}
        u = interleaved({"adapter": lambda: traj.update(next(it["adapter"])),
                         "lazy": lambda: lz.update(next(it["lazy"])),
                         "minsnap": lambda: ms.update(next(it["minsnap"]))}, rounds=7, min_time=0.1)
        for k, label in (("adapter", "adapter"), ("lazy", "lazy maneuver"), ("minsnap", "MinSnap")):
            record("update(t)", label, statistics.median(u[k]))
        print(f"cost per update(t): adapter {fmt_time(statistics.median(u['adapter']))}, lazy maneuver "
              f"{fmt_time(statistics.median(u['lazy']))}, MinSnap {fmt_time(statistics.median(u['minsnap']))} "
              f"(MinSnap / adapter {ratio_of_medians(u['minsnap'], u['adapter']):.2f}x, MinSnap / lazy "
              f"{ratio_of_medians(u['minsnap'], u['lazy']):.2f}x)")

        held_out = _goals(rng, 6)
        dmps = [synthesize(lib, g, system="quadrotor", rollout=False).dmp for g in held_out]
    t0 = time.perf_counter()
    flights = [_fly_dmp(d, None, 0) for d in dmps[:2]]
    serial = (time.perf_counter() - t0) / 2
    t0 = time.perf_counter()
    with ProcessPoolExecutor(2) as ex:
        list(ex.map(_fly_dmp, dmps[2:6], [None] * 4, [0] * 4))
    pooled = (time.perf_counter() - t0) / 4
    span = float(flights[0].t[-1])
    record("flights", "one process", 1 / serial, unit="flights/s", note=f"{span:.1f} s of flight at 100 Hz")
    record("flights", "two processes", 1 / pooled, unit="flights/s")
    print(f"flown maneuvers per second ({span:.1f} s of flight each at 100 Hz): one process "
          f"{1 / serial:.3f}/s ({serial:.2f} s each), two processes {1 / pooled:.3f}/s")
    for wind in (None, WIND):
        a = [_flown(_fly_dmp(d, wind, k)) for k, d in enumerate(dmps)]
        b = [_fly_minsnap(g, wind, k) for k, g in enumerate(held_out)]
        print(f"same 6 goals and duration {DURATION:g} s, {wind or 'no wind'} (Crazyflie, SE3Control):")
        _row("tracking RMSE [m]", [x[0] for x in a], [x[0] for x in b])
        ma, mb = statistics.median(x[0] for x in a), statistics.median(x[0] for x in b)
        where = "no wind" if wind is None else "Dryden wind"
        record("tracking", f"RMSE, {where}", ma, unit="m", note=f"MinSnap {mb:.4g} m, ratio {ma / mb:.3f}")
        _row("peak thrust [N]", [x[1] for x in a], [x[1] for x in b])
        _row("peak tilt [deg]", [math.degrees(x[2]) for x in a], [math.degrees(x[2]) for x in b])
        print(f"  exit: aeroprim {[x[3] for x in a]}, MinSnap {[x[3] for x in b]}")
    if full():
        flights_table()
    else:
        print("(the table of 20 RotorPy flights runs with --full, or flights_table() directly)")


def _minsnap_through(points: np.ndarray, yaws: np.ndarray, duration: float) -> object:
    """RotorPy's MinSnap through ``points`` (m, 3) with headings ``yaws`` (m,), lasting ``duration`` (its time
    allocation: segment lengths over v_avg, so v_avg = the polyline's length / duration)."""
    keep = [0] + [i for i in range(1, len(points)) if np.linalg.norm(points[i] - points[i - 1]) > 0.1]
    pts, yw = points[keep], yaws[keep]
    length = float(np.sum(np.linalg.norm(np.diff(pts, axis=0), axis=1)))
    return minsnap_trajectory(pts, yw, v_avg=length / duration)


def _waypoints(traj: PrimitiveTrajectory, apex: bool) -> tuple[np.ndarray, np.ndarray]:
    """MinSnap's waypoints for a commanded maneuver (x, y, z and yaw): its start, [its highest point,] its goal."""
    y = traj.rollout.y
    p, k = traj.pos_idx, traj.yaw_idx
    goal = np.asarray(traj.rollout.goal, dtype=np.float64)
    rows = [y[0]]
    top = int(np.argmax(y[:, p[2]]))
    if apex and 0 < top < y.shape[0] - 1:
        rows.append(y[top])
    rows.append(goal)
    w = np.array(rows)
    return w[:, p], (w[:, k] if k is not None else np.zeros(len(rows)))


def flights_table() -> list[dict[str, object]]:
    """The 20 flights: PX4 hop and synthesized maneuvers, without and with wind, measured in RotorPy.

    Beside each, RotorPy's MinSnap on the same waypoints (the maneuver's start, highest point and end; start and
    goal for the synthesized ones, whose library was made from MinSnap start -> corner) and the same duration,
    flown in the same wind (same seed); both tracking errors over the same window (0 to the primitive's end,
    1.25 x its duration, then RotorPy's settle test). Prints a markdown table and returns its rows.
    """
    from aeroprim.io import load_px4_quadrotor
    from aeroprim.primitives import DMPParams, fit_dmp, retarget_smoothly

    rows: list[tuple[str, object, object, float | None]] = []
    if PX4_LOG.is_file():
        demo = load_px4_quadrotor(PX4_LOG, window="18.5:27.5")
        hop = fit_dmp(demo.t, demo.y, params=DMPParams(n_basis=30), state_names=demo.state_names,
                      units=demo.units).dmp
        y0 = np.asarray(hop.start)
        shifts = {"PX4 hop to +1 m east, +1 m up": (1.0, 0, 1.0, 0), "PX4 hop to (-1, 1) m, yaw -1 rad":
                  (-1.0, 1.0, 0.5, -1.0), "PX4 hop to 2 m north": (0, 2.0, 0, 0)}
        rows.append(("PX4 hop as flown", hop, None, None))
        rows += [(k, hop, y0 + np.array(v), None) for k, v in shifts.items()]
        rows.append(("PX4 hop, 6 s instead of 8.9 s", hop, None, 6.0))
    else:
        print(f"(PX4 log not found at {PX4_LOG}: its rows are left out)")
    fits = minsnap_primitives(START, CORNERS, v_avg=1.0, n_basis=30, duration=DURATION)
    tmp = Path(tempfile.mkdtemp(prefix="bench-quadrotor-table-"))
    with open_library(tmp / "lib.sqlite") as lib:
        store_quadrotor_primitives(lib, fits, [f"corner-{i}" for i in range(len(fits))])
        for g in ([1.5, 0.0, 1.25, 0.0], [1.2, 0.8, 1.8, 0.3], [1.8, -0.6, 0.7, -0.3], [1.1, -0.2, 1.9, 0.2],
                  [1.6, 0.5, 0.9, 0.0]):
            res = synthesize(lib, np.array(g), system="quadrotor", rollout=False)
            rows.append((f"synthesized to ({g[0]:g}, {g[1]:g}, {g[2]:g}) m, yaw {g[3]:g}", res.dmp, None, None))
    print("\n20 flights in RotorPy (Crazyflie, SE3Control, 100 Hz; wind " + WIND + ", seed 0); MinSnap on the "
          "same waypoints and duration, same wind and seed; RMSE and max over the same window:")
    print("| maneuver | wind | exit | RMSE cm | max cm | tilt deg | thrust N | sat s | MinSnap RMSE cm | "
          "MinSnap max cm | RMSE ratio | MinSnap exit |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    out: list[dict[str, object]] = []
    for label, dmp, goal, duration in rows:
        if goal is not None:  # re-targeted as `simulate quadrotor --goal` does: no step in the start's acceleration
            dmp = retarget_smoothly(dmp, goal)  # type: ignore[arg-type]
        traj = PrimitiveTrajectory(dmp, DT, duration=duration)  # type: ignore[arg-type]
        pts, yaws = _waypoints(traj, apex=label.startswith("PX4"))  # the hop goes up and comes down
        ms = _minsnap_through(pts, yaws, float(duration if duration is not None else dmp.duration))  # type: ignore[attr-defined]
        for wind in (None, WIND):
            m = fly(traj, "crazyflie", wind=parse_wind(wind), dt=DT, rng=0).metrics()
            b = fly(ms, "crazyflie", wind=parse_wind(wind), dt=DT, maneuver_end=traj.t_end, t_final=traj.t_end + 3.0,
                    rng=0).metrics()
            row = {"maneuver": label, "wind": "dryden" if wind else "none", "aeroprim": m, "minsnap": b,
                   "waypoints": pts.tolist(), "ratio": m["rmse"] / b["rmse"]}
            out.append(row)
            print(f"| {label} | {row['wind']} | {m['exit_status']} | {100 * m['rmse']:.2f} | "
                  f"{100 * m['max_error']:.2f} | {math.degrees(m['max_tilt']):.2f} | {m['peak_thrust']:.3f} | "
                  f"{m['saturation_time']:.2f} | {100 * b['rmse']:.2f} | {100 * b['max_error']:.2f} | "
                  f"{row['ratio']:.3f} | {b['exit_status']} |", flush=True)
    worst = max(out, key=lambda r: float(r["ratio"]))  # type: ignore[arg-type]
    within = sum(float(r["ratio"]) <= 1.10 for r in out)  # type: ignore[arg-type]
    print(f"within 10 % of MinSnap's RMSE: {within} of {len(out)} flights; worst ratio {worst['ratio']:.3f} "
          f"({worst['maneuver']}, {worst['wind']})")
    return out


if __name__ == "__main__":
    main()
