"""Library builds on Dask, synthesis in dense libraries, and what density buys.

1. A 1,000-goal grid built on 1 worker and on 2 workers in one run: speed-up, tasks per second, where the time
   goes (MPC, fit, feasibility, certificate in the workers; write in the client). The two builds are interleaved
   in chunks on two LocalClusters kept alive side by side (their start-up is not timed), so that load from
   other processes falls on both alike; the load average is printed with each chunk. Target: >= 1.8x on 2 cores.
   The two libraries are then compared: equal content bit for bit.
2. Synthesis time against library size (10^2 ... 10^5 primitives, goals uniform in the box; synthetic weights:
   the search does not look at them), with and without the rollout, and opening a library of 10^5.
   Target: under 10 ms at 10^5.
3. Synthesis quality against density: for 100 held-out goals, the synthesized maneuver's end-point error and
   its distance to an MPC demonstration flown directly to that goal, for libraries of 100 and 1,000 goals.

By default (``make bench``) the build has 48 goals (4 x 4 x 3), the quality comparison 10 held-out goals and
libraries of 18 and 48; ``python -m benchmarks --full`` measures the reported sizes (1,000 goals; 100 held out;
100 and 1,000).
``AEROPRIM_BENCH_GOALS=n`` builds an n-goal grid instead.
"""

from __future__ import annotations

import logging
import os
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from aeroprim.library import BuildSettings, build_library, open_library, synthesize
from aeroprim.library._build_store import write_batch
from aeroprim.library._codec import encode_array, encode_json
from aeroprim.primitives import DMP, DMPParams, dmp_to_record
from benchmarks._record import record
from benchmarks._timing import fmt_time, full, median_seconds

STATES = ("x", "y", "beta")
LOW, HIGH = np.array([-1.5, -1.5, -np.pi]), np.array([1.5, 1.5, np.pi])
#: Library sizes of the synthesis timing, held-out goals and small library of the quality comparison.
SIZES = (100, 1_000, 10_000, 100_000)
N_HELD_OUT = 100
N_SMALL = 100


def _grid(n: int) -> np.ndarray:
    """About ``n`` goals on a regular grid over the box (10 x 10 x 10 for 1,000; 5 x 5 x 4 for 100); the
    origin, the start, is left out."""
    k = max(2, round(n ** (1 / 3)))
    counts = (k, k, k) if k ** 3 <= 1.1 * n else (k, k, max(2, round(n / k ** 2)))
    axes = [np.linspace(lo, hi, c) for lo, hi, c in zip(LOW, HIGH, counts, strict=True)]
    g = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    return g[np.linalg.norm(g, axis=1) > 1e-9]


def _chunks(goals: np.ndarray, n_chunks: int) -> list[np.ndarray]:
    return [c for c in np.array_split(goals, n_chunks) if c.size]


def _build_speedup(tmp: Path, n_goals: int) -> dict[str, Any]:
    from dask.distributed import LocalCluster

    goals = _grid(n_goals)
    settings = BuildSettings(certify=True)
    kw: dict[str, Any] = {"threads_per_worker": 1, "processes": True, "dashboard_address": "127.0.0.1:0",
                          "silence_logs": logging.ERROR}
    seconds = {1: 0.0, 2: 0.0}
    stages: dict[int, dict[str, float]] = {1: {}, 2: {}}
    loads = []
    with LocalCluster(n_workers=1, **kw) as one, LocalCluster(n_workers=2, **kw) as two:
        clusters = {1: one, 2: two}
        for i, chunk in enumerate(_chunks(goals, 8)):
            order = (1, 2) if i % 2 == 0 else (2, 1)
            for w in order:
                load = os.getloadavg()[0]
                res = build_library(chunk, settings=settings, library=tmp / f"w{w}.sqlite",
                                    scheduler=clusters[w].scheduler_address)
                seconds[w] += res.seconds
                for k, v in res.stage_seconds.items():
                    stages[w][k] = stages[w].get(k, 0.0) + v
                loads.append((i, w, chunk.shape[0], res.seconds, load))
    with open_library(tmp / "w1.sqlite") as a, open_library(tmp / "w2.sqlite") as b:
        same = all(x.name == y.name and x.dmp.weights.tobytes() == y.dmp.weights.tobytes()
                   and x.certificate == y.certificate for x, y in zip(a.list(), b.list(), strict=True))
        same = same and len(a) == len(b)
        from aeroprim.library import read_tasks

        tasks = read_tasks(a.conn)
    kinds: dict[str, int] = {}
    for t in tasks:
        if t.status == "failed":
            kinds[str(t.kind)] = kinds.get(str(t.kind), 0) + 1
    factors = [t.details.get("feasibility", {}).get("retime_factor") for t in tasks if t.status == "stored"]
    return {"n": goals.shape[0], "seconds": seconds, "stages": stages, "loads": loads, "same": same,
            "n_stored": sum(t.status == "stored" for t in tasks), "failures": kinds,
            "retime": np.percentile([f for f in factors if f], [0, 50, 90, 100]) if factors else None,
            "library": tmp / "w1.sqlite"}


def _fill_synthetic(path: Path, n: int, rng: np.random.Generator) -> None:
    """``n`` uav2d primitives with goals uniform in the box, written in batches like a build does."""
    params = DMPParams(n_basis=10)
    settings = {"mpc": {}, "n_basis": 10, "formulation": params.formulation}
    with open_library(path) as lib:
        lib.conn.execute("PRAGMA synchronous = NORMAL")  # filling only
        batch = []
        for i in range(n):
            goal = rng.uniform(LOW, HIGH)
            dmp = DMP(weights=rng.normal(scale=30.0, size=(3, 10)), start=np.zeros(3), goal=goal, duration=6.0,
                      params=params, state_names=STATES, units=("m", "m", "rad"))
            meta, arrays = dmp_to_record(dmp)
            batch.append({"key": f"synthetic-{i:06d}", "name": f"synthetic/{i:06d}", "status": "stored",
                          "start": [0.0, 0.0, 0.0], "goal": goal.tolist(), "dmp_meta": encode_json(meta, "dmp"),
                          "arrays": {k: encode_array(v, k) for k, v in arrays.items()}})
            if len(batch) == 5000:
                write_batch(lib.conn, "uav2d", settings, batch)
                batch = []
        write_batch(lib.conn, "uav2d", settings, batch)


def _synthesis_scaling(tmp: Path) -> list[tuple[int, float, float, float, float]]:
    rng = np.random.default_rng(1)
    rows = []
    for n in SIZES:
        path = tmp / f"syn{n}.sqlite"
        _fill_synthetic(path, n, rng)
        t_open = median_seconds(lambda p=path: open_library(p).close(), repeat=11, min_time=0.0)
        with open_library(path) as lib:
            t0 = time.perf_counter()
            synthesize(lib, np.zeros(3) + 0.1, system="uav2d", rollout=False)  # goal table + index, cold
            cold = time.perf_counter() - t0
            inner = rng.uniform(0.6 * LOW, 0.6 * HIGH, size=(500, 3))
            it = iter(inner)
            t_plain = median_seconds(lambda lib=lib, it=it: synthesize(lib, next(it), system="uav2d", rollout=False),
                                     repeat=21, min_time=0.0)
            t_roll = median_seconds(lambda lib=lib, it=it: synthesize(lib, next(it), system="uav2d"), repeat=21,
                                    min_time=0.0)
        rows.append((n, t_plain, t_roll, cold, t_open))
    return rows


def _trajectory_distance(t_a: np.ndarray, y_a: np.ndarray, t_b: np.ndarray, y_b: np.ndarray) -> float:
    """Mean distance in (x, y) between two paths at equal fractions of their durations (200 samples)."""
    s = np.linspace(0.0, 1.0, 200)
    pa = np.stack([np.interp(s, t_a / t_a[-1], y_a[:, i]) for i in (0, 1)], axis=1)
    pb = np.stack([np.interp(s, t_b / t_b[-1], y_b[:, i]) for i in (0, 1)], axis=1)
    return float(np.mean(np.linalg.norm(pa - pb, axis=1)))


def _quality(tmp: Path, big: Path) -> dict[str, Any]:
    from aeroprim.control.mpc import stabilize, stabilize_preset

    rng = np.random.default_rng(7)
    n_held_out, n_small = (N_HELD_OUT, N_SMALL) if full() else (10, 16)  # --full: the reported sizes
    held_out = rng.uniform(0.8 * LOW, 0.8 * HIGH, size=(n_held_out, 3))
    small = tmp / "small.sqlite"
    build_library(_grid(n_small), settings=BuildSettings(certify=True), library=small)
    mpc = stabilize_preset("default")
    direct = [stabilize(np.zeros(3), g, mpc) for g in held_out]
    out: dict[str, Any] = {}
    for tag, path in (("small", small), ("large", big)):
        end, head, dist, outside = [], [], [], 0
        with open_library(path) as lib:
            n_lib = len(lib)
            for g, run in zip(held_out, direct, strict=True):
                try:
                    res = synthesize(lib, g, system="uav2d")
                except ValueError:
                    outside += 1
                    continue
                ro = res.rollout
                assert ro is not None
                end.append(float(np.linalg.norm(ro.y[-1, :2] - g[:2])))
                head.append(float(abs(np.angle(np.exp(1j * (ro.y[-1, 2] - g[2]))))))
                dist.append(_trajectory_distance(np.asarray(ro.t), np.asarray(ro.y), run.plant_t, run.plant_states))
        out[tag] = {"n_primitives": n_lib, "outside": outside, "end": np.percentile(end, [50, 90, 100]),
                    "heading": np.percentile(head, [50, 90, 100]),
                    "dist": np.percentile(dist, [50, 90, 100])}
    out["mpc_reached"] = sum(r.reached for r in direct)
    out["held_out"] = held_out
    return out


def main() -> None:
    n_goals = int(os.environ.get("AEROPRIM_BENCH_GOALS", "1000" if full() else "48"))
    with tempfile.TemporaryDirectory() as tmp_name:
        tmp = Path(tmp_name)
        b = _build_speedup(tmp, n_goals)
        t1, t2 = b["seconds"][1], b["seconds"][2]
        print(f"build of {b['n']} goals (default MPC preset, certify), interleaved in 8 chunks on a 1-worker and a "
              f"2-worker LocalCluster; {os.cpu_count()} cores shared with other processes")
        print(f"{'chunk':>5} {'workers':>7} {'goals':>5} {'seconds':>8} {'load avg':>8}")
        for i, w, n, sec, load in b["loads"]:
            print(f"{i:>5} {w:>7} {n:>5} {sec:>8.1f} {load:>8.2f}")
        print(f"1 worker : {t1:7.1f} s, {b['n'] / t1:.2f} tasks/s")
        print(f"2 workers: {t2:7.1f} s, {b['n'] / t2:.2f} tasks/s")
        ok = "met" if t1 / t2 >= 1.8 else "MISSED"
        print(f"speed-up 2 vs 1 worker: {t1 / t2:.2f}x (target >= 1.8x -> {ok})")
        record(f"build of {b['n']} goals", "1 worker", t1, note=f"{b['n'] / t1:.2f} tasks/s")
        record(f"build of {b['n']} goals", "2 workers", t2, note=f"{t1 / t2:.2f}x faster")
        for w in (1, 2):
            parts = ", ".join(f"{k} {v:.1f} s" for k, v in b["stages"][w].items())
            print(f"where the time goes, {w} worker(s) (summed over tasks): {parts}")
        print(f"stored {b['n_stored']}, failed {b['failures'] or 'none'}; libraries equal bit for bit: {b['same']}")
        if b["retime"] is not None:
            print("retime factor of the stored primitives (min, median, 90 %, max): "
                  + ", ".join(f"{v:.2f}" for v in b["retime"]))
        print()
        print(f"{'primitives':>10} {'synthesize':>12} {'+ rollout':>12} {'first (cold)':>13} {'open':>10}")
        scaling = _synthesis_scaling(tmp)
        for n, plain, roll, cold, op in scaling:
            print(f"{n:>10} {fmt_time(plain):>12} {fmt_time(roll):>12} {fmt_time(cold):>13} {fmt_time(op):>10}")
            record(f"library of {n:,}", "synthesize + rollout", roll)
            record(f"library of {n:,}", "open", op)
        ok = "met" if scaling[-1][1] < 0.01 else "MISSED"
        print(f"target: synthesis under 10 ms at 10^5 -> {ok}")
        print()
        q = _quality(tmp, b["library"])
        print(f"synthesis quality, {len(q['held_out'])} held-out goals uniform in 80 % of the box "
              f"(MPC reached {q['mpc_reached']}):")
        print("(median / 90th percentile / max; end: position and heading at the maneuver's end vs the goal;")
        print(" path: mean (x, y) distance to the MPC flown directly, at equal fractions of the two durations)")
        for tag in ("small", "large"):
            r = q[tag]
            e, h, d = (" / ".join(f"{v:.3g}" for v in r[k]) for k in ("end", "heading", "dist"))
            record(f"quality, library of {r['n_primitives']}", "end position error, median", r["end"][0], "m")
            record(f"quality, library of {r['n_primitives']}", "path distance to the MPC, median", r["dist"][0], "m")
            print(f"library of {r['n_primitives']} primitives: outside the hull {r['outside']}; end position {e} m; "
                  f"end heading {h} rad; path distance {d} m")


if __name__ == "__main__":
    main()
