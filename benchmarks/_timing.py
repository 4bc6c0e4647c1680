"""Small timing helpers shared by the benchmark modules."""

from __future__ import annotations

import os
import statistics
import time
from collections.abc import Callable

#: Set by ``python -m benchmarks --full``: the long sizes instead of the quick defaults.
FULL_ENV = "AEROPRIM_BENCH_FULL"


def full() -> bool:
    """Whether this run measures the full sizes (``--full``)."""
    return os.environ.get(FULL_ENV) == "1"


def median_seconds(fn: Callable[[], object], *, repeat: int = 21, min_time: float = 0.05) -> float:
    """Median wall time of one call of ``fn`` in seconds.

    Each of ``repeat`` samples calls ``fn`` as many times as needed to last ``min_time`` and divides.
    """
    fn()  # warm-up
    t0 = time.perf_counter()
    fn()
    once = max(time.perf_counter() - t0, 1e-9)
    inner = max(1, int(min_time / once))
    samples = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(inner):
            fn()
        samples.append((time.perf_counter() - t0) / inner)
    return statistics.median(samples)


def fmt_time(seconds: float) -> str:
    """Human format: ns, us, ms or s."""
    if seconds < 1e-6:
        return f"{seconds * 1e9:.0f} ns"
    if seconds < 1e-3:
        return f"{seconds * 1e6:.1f} us"
    if seconds < 1.0:
        return f"{seconds * 1e3:.2f} ms"
    return f"{seconds:.2f} s"


def per_call(fn: Callable[[], object], min_time: float) -> float:
    """Seconds per call of ``fn``, from as many calls as last ``min_time`` (at least one)."""
    t0 = time.perf_counter()
    fn()
    once = time.perf_counter() - t0
    inner = max(1, int(min_time / max(once, 1e-9)))
    if inner == 1:
        return once
    t0 = time.perf_counter()
    for _ in range(inner):
        fn()
    return (time.perf_counter() - t0) / inner


def interleaved(cases: dict[str, Callable[[], object]], *, rounds: int = 7,
                min_time: float = 0.05) -> dict[str, list[float]]:
    """Time several cases in alternation (A B C A B C ...), so that a change of load hits all of them alike.

    Each case is called once first (warm-up, not counted); then every round times each case once, as the
    seconds per call over ``min_time``. Returns the per-round samples of every case.
    """
    for fn in cases.values():
        fn()
    samples: dict[str, list[float]] = {name: [] for name in cases}
    for _ in range(rounds):
        for name, fn in cases.items():
            samples[name].append(per_call(fn, min_time))
    return samples


def summary(samples: list[float]) -> tuple[float, float]:
    """Median and relative spread ((max - min) / median) of timing samples."""
    med = statistics.median(samples)
    return med, (max(samples) - min(samples)) / med if med > 0 else 0.0


def ratio_of_medians(a: list[float], b: list[float]) -> float:
    """``median(a) / median(b)``."""
    return statistics.median(a) / statistics.median(b)
