"""This machine's own limits, measured before anything else: write bandwidth and product rates.

The roofline of a batched rollout (one product ``(n_steps x K) @ (K x R*D)`` with K = n_basis + 3, written to
memory) is built from these numbers, not from a datasheet:

- first-touch write bandwidth: filling fresh memory (each page faulted in), what a new output array costs;
- rewrite bandwidth: filling memory already touched, what a reused ``out=`` buffer costs;
- DGEMM/SGEMM rate on square matrices, and the rate of the skinny K = 53 product itself,
  each at 1 thread and at every core, in float64 and float32.

The limit is a roofline: ``1 / max(flops / peak flop rate, bytes written / write bandwidth)`` per rollout, the
peak being the best the machine was measured to do: the square product's rate (more flops per byte moved than
any other product) on every core, or every core at the one-thread rate, whichever is larger (the skinny
product's figures are printed beside, never larger in practice). Until 2026-12-22 the limit used the skinny
product's best rate alone: when the two-thread figure was measured while something else held a core (OpenBLAS
split over a core it did not get), it came out at the one-thread rate and the batch ran at 1.5-1.6 of its
"limit"; a batch on ``n`` cores cannot beat ``n`` cores at the best one-thread rate, measured on a core of its own.
"""

from __future__ import annotations

import functools
import os
import time
from dataclasses import dataclass

import numpy as np
from threadpoolctl import threadpool_limits

from aeroprim._threads import n_cores

_BYTES = 256 * 2**20
_SQUARE = 1500
SKINNY = (1000, 53, 30_000)  # 10,000 rollouts x 3 dims, 1000 steps, 50 bases + 3


@dataclass(frozen=True)
class Machine:
    """Measured figures (bytes/s and flop/s); ``gemm[(dtype, threads)]``, ``skinny[(dtype, threads)]``."""

    cores: int
    first_touch: float
    rewrite: float
    gemm: dict[tuple[str, int], float]
    skinny: dict[tuple[str, int], float]
    load: tuple[float, float, float]

    def best_skinny(self, dtype: str) -> float:
        """The skinny product's best rate over thread counts, flop/s."""
        return max(v for (d, _), v in self.skinny.items() if d == dtype)

    def peak_flops(self, dtype: str) -> float:
        """The machine's peak product rate, flop/s: the best of the square and the skinny product, each on every
        core at once or on one core times the number of cores."""
        rates = [v * (self.cores if t == 1 else 1) for table in (self.gemm, self.skinny)
                 for (d, t), v in table.items() if d == dtype]
        return max(rates)

    def rollouts_limit(self, n_steps: int, n_dims: int, n_basis: int, dtype: str, *, reused: bool) -> float:
        """Upper bound on positions-only rollouts per second: the product's flops at :meth:`peak_flops` or the
        output's bytes at the write bandwidth (rewrite for a reused buffer, first touch for new memory)."""
        item = 8 if dtype == "float64" else 4
        flops = 2.0 * n_steps * (n_basis + 3) * n_dims
        bw = self.rewrite if reused else self.first_touch
        return 1.0 / max(flops / self.peak_flops(dtype), n_steps * n_dims * item / bw)


def _best(fn: object, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()  # type: ignore[operator]
        times.append(time.perf_counter() - t0)
    return min(times)


def _bandwidth(repeat: int = 5) -> tuple[float, float]:
    first, again = [], []
    for _ in range(repeat):
        a = np.empty(_BYTES // 8)  # fresh pages (a large allocation is a new mapping)
        t0 = time.perf_counter()
        a.fill(1.0)
        first.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        a.fill(2.0)
        again.append(time.perf_counter() - t0)
        del a
    return _BYTES / min(first), _BYTES / min(again)


@functools.cache
def measure() -> Machine:
    """Measure once per process (a few seconds)."""
    rng = np.random.default_rng(0)
    first, rewrite = _bandwidth()
    gemm: dict[tuple[str, int], float] = {}
    skinny: dict[tuple[str, int], float] = {}
    m, k, n = SKINNY
    for dtype in ("float64", "float32"):
        a = rng.standard_normal((_SQUARE, _SQUARE)).astype(dtype)
        s = rng.standard_normal((m, k)).astype(dtype)
        c = rng.standard_normal((n, k)).astype(dtype).T  # the layout rollout_batch hands to BLAS
        out = np.empty((m, n), dtype=dtype)
        np.matmul(s, c, out=out)
        for threads in sorted({1, n_cores()}):
            with threadpool_limits(limits=threads, user_api="blas"):
                gemm[(dtype, threads)] = 2.0 * _SQUARE**3 / _best(lambda a=a: a @ a, 5)
                skinny[(dtype, threads)] = 2.0 * m * k * n / _best(lambda s=s, c=c, o=out: np.matmul(s, c, out=o), 5)
    load = os.getloadavg() if hasattr(os, "getloadavg") else (float("nan"),) * 3
    return Machine(cores=n_cores(), first_touch=first, rewrite=rewrite, gemm=gemm, skinny=skinny, load=load)


def report() -> Machine:
    """Measure and print the machine's figures."""
    mach = measure()
    print(f"machine: {mach.cores} cores, load average {mach.load[0]:.2f} {mach.load[1]:.2f} {mach.load[2]:.2f} "
          "(other processes share this machine)")
    print(f"  write bandwidth: first touch {mach.first_touch / 1e9:.2f} GB/s, rewrite {mach.rewrite / 1e9:.2f} GB/s "
          f"({_BYTES >> 20} MiB, best of 5)")
    threads = sorted({t for _, t in mach.gemm})
    head = "".join(f"{f'{t} thread' + ('s' if t > 1 else ''):>12s}" for t in threads)
    print(f"  {'GFLOP/s':<36s}{head}")
    for dtype in ("float64", "float32"):
        g = "".join(f"{mach.gemm[(dtype, t)] / 1e9:>12.1f}" for t in threads)
        print(f"  {f'GEMM {_SQUARE}^3, {dtype}':<36s}{g}")
        m, k, n = SKINNY
        sk = "".join(f"{mach.skinny[(dtype, t)] / 1e9:>12.1f}" for t in threads)
        print(f"  {f'skinny {m}x{k} @ {k}x{n}, {dtype}':<36s}{sk}")
    return mach

