"""DMP fit and rollout: aeroprim against movement_primitives and pydmps, same workload, one run.

Workload (issue 2): a 3-D demonstration of 1000 samples over 1 s, 50 basis functions; fit, one rollout
of 1000 steps, and batches of 1,000 and 10,000 rollouts (different weights) at once. The other libraries
have no batch API, so their batch figure is one rollout's time times the batch size (a lower bound).
"""

from __future__ import annotations

import numpy as np

from aeroprim.primitives import DMPParams, clear_operator_cache, fit_dmp, rollout_batch
from benchmarks._timing import fmt_time, median_seconds

N_SAMPLES, N_BASIS, DURATION = 1000, 50, 1.0
# Roofline for positions of a batch: one GEMM (n_steps x (n_basis+3)) @ ((n_basis+3) x R*3), bounded by
# writing 24 kB per rollout (positions, float64) at ~12 GB/s and ~2 x 150 GFLOP/s: ~500,000 rollouts/s.
ROOFLINE = 500_000.0


def demo() -> tuple[np.ndarray, np.ndarray]:
    t = np.linspace(0.0, DURATION, N_SAMPLES)
    s = t / DURATION
    y = np.stack([np.sin(2 * np.pi * s) + s, 1 - np.cos(np.pi * s), s**2], axis=1)
    return t, y


def bench_aeroprim(t: np.ndarray, y: np.ndarray) -> dict[str, float]:
    params = DMPParams(n_basis=N_BASIS)
    dt = DURATION / (N_SAMPLES - 1)
    out = {"fit": median_seconds(lambda: fit_dmp(t, y, params=params, evaluate=False))}  # trajectory space

    def fit_cold() -> None:
        clear_operator_cache()
        fit_dmp(t, y, params=params, evaluate=False)

    out["fit, operator rebuilt"] = median_seconds(fit_cold, repeat=7)
    out["fit (forcing regression)"] = median_seconds(
        lambda: fit_dmp(t, y, params=params, method="forcing", evaluate=False))
    out["fit + imitation error"] = median_seconds(lambda: fit_dmp(t, y, params=params))
    dmp = fit_dmp(t, y, params=params, evaluate=False).dmp
    out["rollout (y, yd, ydd, f)"] = median_seconds(lambda: dmp.rollout(dt=dt))
    out["rollout (positions)"] = median_seconds(lambda: rollout_batch(dmp, dt=dt, derivatives=False))

    def cold() -> None:
        clear_operator_cache()
        dmp.rollout(dt=dt)

    out["rollout, operator rebuilt"] = median_seconds(cold, repeat=7)
    rng = np.random.default_rng(0)
    for n in (1000, 10000):
        w = dmp.weights[None] + rng.normal(0.0, 1.0, size=(n, 3, N_BASIS))
        out[f"batch {n} (positions)"] = median_seconds(
            lambda w=w: rollout_batch(dmp, weights=w, dt=dt, derivatives=False), repeat=7, min_time=0.0)
        out[f"batch {n} (y, yd, ydd)"] = median_seconds(
            lambda w=w: rollout_batch(dmp, weights=w, dt=dt), repeat=5, min_time=0.0)
    return out


def bench_movement_primitives(t: np.ndarray, y: np.ndarray) -> dict[str, float] | None:
    try:
        from movement_primitives.dmp import DMP
    except ImportError:
        return None
    dmp = DMP(n_dims=3, execution_time=DURATION, dt=DURATION / (N_SAMPLES - 1), n_weights_per_dim=N_BASIS)
    out = {"fit": median_seconds(lambda: dmp.imitate(t, y), repeat=11)}
    dmp.imitate(t, y)
    dmp.configure(start_y=y[0], goal_y=y[-1])
    steps = ["rk4-cython", "euler-cython", "rk4", "euler"]
    best = min(median_seconds(lambda s=s: dmp.open_loop(step_function=s), repeat=5, min_time=0.0) for s in steps[:2])
    out["rollout (y, yd, ydd, f)"] = best
    out["rollout (positions)"] = best
    return out


def bench_pydmps(t: np.ndarray, y: np.ndarray) -> dict[str, float] | None:
    try:
        from pydmps.dmp_discrete import DMPs_discrete
    except ImportError:
        return None
    dmp = DMPs_discrete(n_dmps=3, n_bfs=N_BASIS, dt=1.0 / N_SAMPLES)
    out = {"fit": median_seconds(lambda: dmp.imitate_path(y.T.copy()), repeat=11)}
    dmp.imitate_path(y.T.copy())
    one = median_seconds(lambda: dmp.rollout(timesteps=N_SAMPLES), repeat=5, min_time=0.0)
    out["rollout (y, yd, ydd, f)"] = one
    out["rollout (positions)"] = one
    return out


def main() -> None:
    t, y = demo()
    ours = bench_aeroprim(t, y)
    others = {"movement_primitives": bench_movement_primitives(t, y), "pydmps": bench_pydmps(t, y)}
    names = [k for k, v in others.items() if v is not None]
    header = f"{'step':32s} {'aeroprim':>11s}" + "".join(f" {n:>20s} {'ratio':>8s}" for n in names)
    print(header)
    print("-" * len(header))
    for step, sec in ours.items():
        row = f"{step:32s} {fmt_time(sec):>11s}"
        for n in names:
            theirs = others[n]
            assert theirs is not None
            key = step
            if step.startswith("batch"):
                size = int(step.split()[1])
                base = theirs.get("rollout (positions)")
                other = None if base is None else base * size
            else:
                other = theirs.get(key)
            row += (f" {fmt_time(other):>20s} {other / sec:>7.0f}x" if other else f" {'-':>20s} {'-':>8s}")
        print(row)
    print()
    for n in (1000, 10000):
        for kind in ("positions", "y, yd, ydd"):
            rate = n / ours[f"batch {n} ({kind})"]
            print(f"batch {n:>5d} ({kind:10s}): {rate:12,.0f} rollouts/s  achieved/limit {rate / ROOFLINE:5.2f}"
                  f"  (limit ~{ROOFLINE:,.0f}/s for positions)")


if __name__ == "__main__":
    main()
