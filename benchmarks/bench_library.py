"""Maneuver library: synthesis of a new maneuver from a library of 1,000 primitives, including the rollout.

No other Python package keeps a DMP maneuver library, so the comparison is against the straightforward way of
doing the same in this process: load every stored primitive, then solve the convex-weight LP over all of them.
Also timed: the parts (goal table cold and cached, one record read, the rollout) and single writes.
Target: synthesis including the rollout under 10 ms (median). Every request is a fresh random goal.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
from scipy.optimize import linprog

from aeroprim.library import Library, open_library, synthesize
from aeroprim.primitives import DMP, DMPParams, combine_parallel
from benchmarks._record import record
from benchmarks._timing import fmt_time, median_seconds

N_PRIMITIVES = 1000
PARAMS = DMPParams(n_basis=30)


def _fill(path: Path, n: int, rng: np.random.Generator, durations: np.ndarray) -> None:
    with open_library(path) as lib:
        lib.conn.execute("PRAGMA synchronous = NORMAL")  # filling only: the benchmark times the reads
        for i in range(n):
            goal = np.array([rng.uniform(0.5, 2.0), rng.uniform(0.5, 2.0), rng.uniform(-0.5, 0.5)])
            dmp = DMP(weights=rng.normal(scale=30.0, size=(3, PARAMS.n_basis)), start=np.zeros(3), goal=goal,
                      duration=float(rng.choice(durations)), params=PARAMS, state_names=("x", "y", "beta"),
                      units=("m", "m", "rad"))
            lib.add(f"p{i:04d}", dmp, system="uav2d", provenance={"bench": True})


def _random_goal(rng: np.random.Generator) -> np.ndarray:
    """A fresh request every call (no two alike): inside the stored goals' box."""
    return np.array([rng.uniform(0.8, 1.7), rng.uniform(0.8, 1.7), rng.uniform(-0.3, 0.3)])


def _cases(lib: Library, rng: np.random.Generator, tag: str) -> list[tuple[str, float, str | None]]:
    def next_goal() -> np.ndarray:
        return _random_goal(rng)

    def synth() -> object:
        return synthesize(lib, next_goal(), system="uav2d")

    def synth_cold() -> object:
        lib._goal_cache.clear()
        return synthesize(lib, next_goal(), system="uav2d")

    return [
        (f"synthesize + rollout, {tag}", median_seconds(synth), f"synth-{tag}"),
        (f"  same, goal table read afresh, {tag}", median_seconds(synth_cold, repeat=11), f"cold-{tag}"),
    ]


def _baseline(lib: Library, rng: np.random.Generator) -> float:
    """Load every primitive, LP over all of them, combine and roll out."""

    def naive() -> object:
        recs = lib.list("uav2d")
        g_all = np.array([r.goal for r in recs])
        g = _random_goal(rng)
        n = len(recs)
        sol = linprog(np.zeros(n), A_eq=np.vstack([g_all.T, np.ones((1, n))]), b_eq=np.append(g, 1.0),
                      bounds=(0, None), method="highs")
        used = np.flatnonzero(sol.x > 1e-10)
        dmp = combine_parallel([recs[i].dmp for i in used], sol.x[used] / sol.x[used].sum(), duration="weighted")
        return dmp.rollout(0.01)

    return median_seconds(naive, repeat=5, min_time=0.0)


def main() -> None:
    rng = np.random.default_rng(0)
    rows: list[tuple[str, float, str | None]] = []
    with tempfile.TemporaryDirectory() as tmp:
        one, mpc = Path(tmp) / "one.sqlite", Path(tmp) / "mpc.sqlite"
        _fill(one, N_PRIMITIVES, rng, np.array([6.0]))
        _fill(mpc, N_PRIMITIVES, rng, np.round(np.arange(5.0, 7.01, 0.2), 1))
        with open_library(one) as lib:
            res = synthesize(lib, _random_goal(rng), system="uav2d")
            assert res.rollout is not None
            n_steps = res.rollout.n_steps
            rows += _cases(lib, rng, "one duration")
            rows.append(("load all + LP over all (baseline)", _baseline(lib, rng), "naive"))
            rows += [
                ("goal table, read afresh (1,000 rows)",
                 median_seconds(lambda: (lib._goal_cache.clear(), lib.goal_table("uav2d"))), None),
                ("get one record", median_seconds(lambda: lib.get("p0500")), None),
                ("rollout of the combination", median_seconds(lambda: res.dmp.rollout(0.01)), None),
                ("  same, a new duration (operator built)",
                 median_seconds(lambda: res.dmp.with_(duration=float(rng.uniform(5, 7))).rollout(0.01)), "op"),
                ("update (new revision, fsync'd)",
                 median_seconds(lambda: lib.update("p0001", learning={"costs": [1.0, 0.5]}), repeat=7), None),
            ]
        with open_library(mpc) as lib:
            rows += _cases(lib, rng, "retimed")
    times = {tag: sec for _, sec, tag in rows if tag}
    print(f"library of {N_PRIMITIVES} uav2d primitives, {PARAMS.n_basis} basis functions, rollout ~{n_steps} steps;")
    print("'one duration': all 6 s; 'retimed': durations 5.0-7.0 s in MPC steps of 0.2 s, so the combination")
    print("is retimed to the alpha-weighted duration (rounded to 0.01 s; its rollout operator is cached per duration)")
    print(f"{'case':<50}{'median':>12}")
    for name, sec, _ in rows:
        print(f"{name:<50}{fmt_time(sec):>12}")
        record("", name, sec)
    print(f"speed-up vs loading everything: {times['naive'] / times['synth-one duration']:.0f}x")
    for key in ("synth-one duration", "cold-one duration", "synth-retimed", "cold-retimed"):
        ok = "met" if times[key] < 0.01 else "MISSED"
        print(f"target: synthesis incl. rollout < 10 ms ({key}) -> {ok}")


if __name__ == "__main__":
    main()
