"""Imitation fit time: the classic forcing-term regression against the trajectory-space fit, interleaved.

Workload (issue 13's goal: "trajectory-space fit still under 1 ms for 1000 samples, 3-D, 50 bases"): the 3-D
demonstration of :mod:`benchmarks.bench_dmp` (1000 samples over 1 s), 50 basis functions, ``fit_dmp`` with
``evaluate=False`` (the weights and the stored primitive; no rollout to score it) and with the default
``evaluate=True`` (plus the rollout that reports the imitation error). The cases alternate A B A B ... in every
round, so that a change of load hits all alike.

- ``forcing``: ``method="forcing"``, the regression of the forcing term (a normal matrix solved on every call);
- ``trajectory``: the default, least squares of the exact rollout; its factored normal matrix is cached per time
  grid (:mod:`aeroprim.primitives._fit_design`), as a library build or repeated imitation on one clock sees it;
- ``trajectory, cold``: the same with every cache cleared before each call (operator built and factored anew).

Each row gives the median wall time and the median CPU time of the process per call (CPU time is what a
loaded machine does not inflate) and the spread of the wall time.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable

import numpy as np

from aeroprim.primitives import DMPParams, clear_operator_cache, fit_dmp
from benchmarks._record import record
from benchmarks._timing import fmt_time, full

N_SAMPLES, N_BASIS, DURATION, N_DIMS = 1000, 50, 1.0, 3
GOAL_SECONDS = 1e-3


def demo() -> tuple[np.ndarray, np.ndarray]:
    """The demonstration of bench_dmp: t (1000,), y (1000, 3)."""
    t = np.linspace(0.0, DURATION, N_SAMPLES)
    s = t / DURATION
    return t, np.stack([np.sin(2 * np.pi * s) + s, 1 - np.cos(np.pi * s), s**2], axis=1)


def _per_call(fn: Callable[[], object], min_time: float) -> tuple[float, float]:
    """Wall and CPU seconds per call over as many calls as last ``min_time``."""
    w0, c0 = time.perf_counter(), time.process_time()
    fn()
    once = time.perf_counter() - w0
    inner = max(1, int(min_time / max(once, 1e-9)))
    w0, c0 = time.perf_counter(), time.process_time()
    for _ in range(inner):
        fn()
    return (time.perf_counter() - w0) / inner, (time.process_time() - c0) / inner


def _interleaved(cases: dict[str, Callable[[], object]], rounds: int,
                 min_time: float) -> dict[str, tuple[list[float], list[float]]]:
    for fn in cases.values():  # warm-up (and the caches' first build), not counted
        fn()
    out: dict[str, tuple[list[float], list[float]]] = {name: ([], []) for name in cases}
    for _ in range(rounds):
        for name, fn in cases.items():
            wall, cpu = _per_call(fn, min_time)
            out[name][0].append(wall)
            out[name][1].append(cpu)
    return out


def _cases(evaluate: bool) -> dict[str, Callable[[], object]]:
    t, y = demo()
    params = DMPParams(n_basis=N_BASIS)

    def cold() -> object:
        clear_operator_cache()
        return fit_dmp(t, y, params=params, evaluate=evaluate)

    return {"forcing": lambda: fit_dmp(t, y, params=params, method="forcing", evaluate=evaluate),
            "trajectory": lambda: fit_dmp(t, y, params=params, evaluate=evaluate),
            "trajectory, cold": cold}


def main() -> None:
    rounds = 15 if full() else 7
    print(f"fit_dmp, {N_SAMPLES} samples, {N_DIMS}-D, {N_BASIS} bases; {rounds} interleaved rounds; "
          f"goal < {fmt_time(GOAL_SECONDS)} for the trajectory fit")
    print(f"{'case':<34}{'wall median':>12}{'cpu median':>12}{'spread':>8}{'vs forcing':>12}")
    for evaluate in (False, True):
        group = f"fit ({N_SAMPLES} samples, {N_DIMS}-D, {N_BASIS} bases, evaluate={evaluate})"
        samples = _interleaved(_cases(evaluate), rounds, 0.05)
        base = statistics.median(samples["forcing"][1])
        for name, (wall, cpu) in samples.items():
            w, c = statistics.median(wall), statistics.median(cpu)
            spread = (max(wall) - min(wall)) / w if w > 0 else 0.0
            label = f"{name}{'' if evaluate else ', no evaluation'}"
            print(f"{label:<34}{fmt_time(w):>12}{fmt_time(c):>12}{spread:>8.2f}{c / base:>11.2f}x")
            record(group, f"{name} wall", w, note=f"spread {spread:.2f}")
            record(group, f"{name} cpu", c)
        cpu = statistics.median(samples["trajectory"][1])
        wall = statistics.median(samples["trajectory"][0])
        verdict = "met" if max(cpu, wall) < GOAL_SECONDS else ("met in CPU time" if cpu < GOAL_SECONDS else "missed")
        print(f"  trajectory fit{'' if evaluate else ' (no evaluation)'}: goal < 1 ms {verdict}")
