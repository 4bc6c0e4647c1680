"""aeroprim's calls with and without a background process that keeps one core busy, in alternating rounds.

Each round times every call once without the load generator ("quiet": only whatever else runs on the machine),
once with it (one pure-Python spinner from :mod:`benchmarks._load`, started and stopped here, bounded in
time, in a session of its own as another program's process is) and once with the spinner in the benchmark's
own session (the kernel's autogroup scheduler then takes its CPU from this process's share: on an otherwise idle
machine 1.5x is the floor for a product that uses both cores, and on a busy one even single-threaded calls
slow down by up to 2x). Target: no call more than 1.5x slower under the other session's load.

Ratios are taken round by round (a round's loaded time over the same round's quiet time); a row's ratio is their
median, printed with the rounds' quartiles. The verdict is "met" when the worst aeroprim row's third quartile is
at most 1.5x, "MISSED" when its first quartile is above 1.5x, "not settled" otherwise. Right before every row, in
every pass, a pure-Python loop is timed for :data:`PAIRED_CONTROL_SECONDS`: its ratio in the same rounds
("ctrl") is what the machine did to any single-threaded code at that moment, and the row's ratio over it round by
round ("/ctrl") is the part that is aeroprim's own. On this VM a spinner on the other vCPU slows a single
thread by itself (the controls: 1.0-1.7x in one run or another), so "/ctrl" is the comparison that says whether
aeroprim's threading holds; the raw ratio is the goal as the issue states it.
For contrast, the same products as main did them before (NumPy's product with OpenBLAS at its default thread
count) are timed alike.

Two kinds of reference rows say what the machine allows:

- ``[control]`` rows are not aeroprim's: a pure-Python loop and a one-thread NumPy product that fits in cache.
  They use one core and nothing else, so how much they slow down under the load is this machine's own floor for
  any single-threaded call. They are timed first in each pass: timed right after the ``[main before]`` rows (as
  until 2026-12-22) they shared the machine with OpenBLAS's still-spinning idle thread as well (:data:`SETTLE`)
  and came out 1.74-1.98x slower, which is not the machine's floor: with a spinner pinned to the other core, a
  pinned pure-Python loop of 2e6 steps took 70.8-73.1 ms of CPU (wall 71-81 ms) against 72.0-75.2 ms (wall
  72-75 ms) without it (2026-12-22, load about 1: no frequency or shared-physical-core effect between the two
  vCPUs).
- ``on one core`` rows run the large batches with the process pinned to one core (so aeroprim's own block
  split uses one thread): the one-core time T1 against the quiet two-core time T2. With one core busy, the
  large batches' two threads run on disjoint CPUs (:func:`aeroprim._threads.parallel_blocks`), one of them
  beside the spinner. Linux's autogroup scheduler shares each CPU between sessions first: aeroprim's session
  splits its weight between its two CPUs, so beside another session's spinner its thread gets a third of that
  core (weight 1/2 against 1) and the process 4/3 of a core; a spinner in aeroprim's own session has the weight
  of one of its threads, and the process gets 3/2 of a core. The loaded time is therefore bound below by
  T1 / (4/3) (a ratio of 0.75 T1 / T2 to the quiet time) and the same-session time by T1 / (3/2) (0.67 T1 / T2),
  printed and recorded beside each row. As two threads at most double the speed (T1 / T2 <= 2), the bound is at
  most 1.5x; what a measured ratio has above it is lost to the shared core's time slices (a block held by the
  thread there waits for its next slice).

For the large batches the run also prints what :func:`aeroprim._threads.parallel_blocks` did: how many calls ran
their threads on disjoint CPUs, the share of blocks the pool thread took, and where the spinner was.
"""

from __future__ import annotations

import contextlib
import os
import statistics
import threading
import time
from collections.abc import Callable

import numpy as np
from threadpoolctl import threadpool_limits

import aeroprim._threads as threads
from aeroprim._threads import n_cores
from aeroprim.learning import Eq47Cost, PI2Settings, learn
from aeroprim.primitives import DMP, DMPParams, rollout_batch, rollout_buffer, rollout_operator
from benchmarks._load import background_load
from benchmarks._record import record
from benchmarks._timing import fmt_time, per_call

#: Rounds of (quiet, loaded, same-session) passes; ratios are taken round by round (the load of the machine
#: drifts between rounds, not within one) and their median is the verdict (two runs of 5 rounds disagreed by
#: up to 0.2x on the 1,000-rollout row on 2026-12-22).
ROUNDS = 7
#: Seconds of the pure-Python control timed right before every row in every pass.
PAIRED_CONTROL_SECONDS = 0.02
DT = 1.0 / 999
CONTROL = "[control] "
ONE_CORE = "on one core: "
#: Pause after each pass, s. After a product on more than one thread, OpenBLAS's idle threads keep spinning for
#: 2**28 TSC cycles (0.11 s at 2.45 GHz; measured here: 45-61 ms of CPU, the last 102-108 ms after the product),
#: so a call timed right after a "[main before]" row shares the machine with one more busy thread.
SETTLE = 0.3
#: With one core busy, the cores' worth this process gets at most, against 2 quiet (see the module docstring):
#: with the spinner in another session, and in this one.
FAIR_SHARE = {"one core busy": 4.0 / 3.0, "one core busy, same session": 1.5}
_BLOCKS: dict[str, list[threads.BlockStats]] = {}  # per-call block statistics of the large batches, this pass


def _dmp(n_basis: int, duration: float = 1.0) -> DMP:
    rng = np.random.default_rng(0)
    return DMP(weights=rng.normal(scale=50.0, size=(3, n_basis)), start=np.zeros(3), goal=np.array([1.0, 1.5, 0.5]),
               duration=duration, params=DMPParams(n_basis=n_basis))


def _default_threads_product(dmp: DMP, n: int) -> Callable[[], object]:
    """The rollout product of ``n`` rollouts as a bare NumPy product with OpenBLAS's default threads."""
    op = rollout_operator(dmp.duration, dmp.params, dt=DT, n_steps=1000)
    stacked = op.stacked[:1000]
    cols = np.random.default_rng(0).normal(size=(n * 3, dmp.n_basis + 3)).T
    cols = np.ascontiguousarray(cols) if cols.shape[1] < 64 else cols

    def run() -> object:
        with threadpool_limits(limits=n_cores(), user_api="blas"):
            return stacked @ cols

    return run


def _python_loop() -> int:
    """A pure-Python loop of about 5 ms: one core, no memory traffic."""
    total = 0
    for i in range(200_000):
        total += i
    return total


def _one_thread_product() -> Callable[[], object]:
    """A one-thread NumPy product whose operands and result fit in the 1 MiB L2 cache."""
    rng = np.random.default_rng(2)
    a, b = rng.normal(size=(200, 53)), rng.normal(size=(53, 400))
    out = np.empty((200, 400))

    def run() -> object:
        with threadpool_limits(limits=1, user_api="blas"):
            return np.matmul(a, b, out=out)

    return run


def _on_one_core(fn: Callable[[], object]) -> Callable[[], object]:
    """``fn`` with the calling thread pinned to one core (so aeroprim's block split runs inline)."""

    def run() -> object:
        mask = os.sched_getaffinity(0)
        os.sched_setaffinity(0, {min(mask)})
        try:
            return fn()
        finally:
            os.sched_setaffinity(0, mask)

    return run


def _last_cpu(pid: int, tid: int) -> int:
    """The CPU a thread last ran on (field 39 of /proc/PID/task/TID/stat), -1 if it is gone."""
    try:
        with open(f"/proc/{pid}/task/{tid}/stat") as f:
            return int(f.read().rsplit(")", 1)[1].split()[36])
    except (OSError, IndexError, ValueError):
        return -1


def _placement(spinner: int) -> tuple[bool, bool]:
    """Whether the spinner's CPU is the calling thread's, and a pool thread's (where each last ran)."""
    cpu = _last_cpu(spinner, spinner)
    me = _last_cpu(os.getpid(), threading.get_native_id())
    pool = {_last_cpu(os.getpid(), t.native_id) for t in threading.enumerate()
            if t.name.startswith("aeroprim-blas") and t.native_id is not None}
    return cpu == me, cpu in pool


def _cases() -> dict[str, Callable[[], object]]:
    """The calls in the order each pass times them: the controls first, main's old products last (OpenBLAS's idle
    threads spin after them, see :data:`SETTLE`)."""
    dmp = _dmp(50)
    rng = np.random.default_rng(1)
    cases: dict[str, Callable[[], object]] = {
        f"{CONTROL}pure-Python loop": _python_loop,
        f"{CONTROL}1-thread product 200x53 @ 53x400": _one_thread_product(),
        "rollout, 1 (positions)": lambda: rollout_batch(dmp, dt=DT, derivatives=False),
        "rollout, 1 (y, y', y'', f)": lambda: dmp.rollout(dt=DT),
    }
    for n in (10, 100, 1000, 10_000):
        w = dmp.weights[None] + rng.normal(size=(n, 3, 50))
        if n >= 1000:
            buf = rollout_buffer(n, 1000, 3)
            name = f"rollout, {n:,} (positions, out=)"

            def batch(label: str, w: np.ndarray = w, b: np.ndarray = buf) -> Callable[[], object]:
                def call() -> object:
                    before = threads.last_block_stats
                    out = rollout_batch(dmp, weights=w, dt=DT, derivatives=False, out=b)
                    if threads.last_block_stats is not before:  # the product was split over the cores
                        _BLOCKS.setdefault(label, []).append(threads.last_block_stats)
                    return out

                return call

            cases[name] = batch(name)
            if hasattr(os, "sched_setaffinity") and n_cores() > 1:
                cases[f"{ONE_CORE}{name}"] = _on_one_core(batch(f"{ONE_CORE}{name}"))
        else:
            cases[f"rollout, {n:,} (positions)"] = lambda w=w: rollout_batch(dmp, weights=w, dt=DT, derivatives=False)
    cost = Eq47Cost()
    for n_basis, k in ((50, 100), (200, 10)):
        d = _dmp(n_basis, duration=2.0)
        s = PI2Settings(n_updates=20, n_rollouts=k, n_reuse=min(5, k // 2), dt=0.01)
        cases[f"PI^2, {n_basis} bases x {k} rollouts, 20 updates"] = lambda d=d, s=s: learn(d, cost, s, rng=0)
    for n in (10, 100):
        cases[f"[main before] product of {n}, default threads"] = _default_threads_product(dmp, n)
    return cases


def _quartiles(values: list[float]) -> tuple[float, float, float]:
    """First quartile, median and third quartile."""
    q1, med, q3 = np.percentile(values, [25, 50, 75])
    return float(q1), float(med), float(q3)


def _paired(loaded: list[float], quiet: list[float]) -> list[float]:
    """Per-round ratios: round i's loaded time over round i's quiet time."""
    return [lo / q for lo, q in zip(loaded, quiet, strict=True)]


def main() -> None:
    cases = _cases()
    for fn in cases.values():
        fn()
    passes = {"quiet": None, "one core busy": False, "one core busy, same session": True}
    times: dict[str, dict[str, list[float]]] = {p: {k: [] for k in cases} for p in passes}
    control: dict[str, dict[str, list[float]]] = {p: {k: [] for k in cases} for p in passes}
    blocks: dict[str, dict[str, list[threads.BlockStats]]] = {p: {} for p in passes}
    places: dict[str, dict[str, list[tuple[bool, bool]]]] = {p: {} for p in passes}
    for _ in range(ROUNDS):
        for label, same in passes.items():
            with contextlib.ExitStack() as stack:
                spinners: list[int] = []
                if same is not None:
                    spinners = stack.enter_context(background_load(1, max_seconds=120.0, same_session=same))
                    time.sleep(0.2)  # let the spinner take its core
                _BLOCKS.clear()
                for name, fn in cases.items():
                    if not name.startswith(CONTROL):  # the machine's floor right before this very row
                        control[label][name].append(per_call(_python_loop, PAIRED_CONTROL_SECONDS))
                    times[label][name].append(per_call(fn, 0.05))
                    if spinners and name in _BLOCKS:
                        places[label].setdefault(name, []).append(_placement(spinners[0]))
                    if name.startswith("[main"):
                        time.sleep(SETTLE)  # OpenBLAS's idle threads spin after a default-threads product
                for name, seen in _BLOCKS.items():
                    blocks[label].setdefault(name, []).extend(seen)
                time.sleep(SETTLE)
    loaded_passes = [p for p in passes if passes[p] is not None]
    print(f"{ROUNDS} rounds; 'loaded' = one extra process spinning on one of the {n_cores()} cores, in a session\n"
          "of its own (besides whatever else runs here); 'same sess.' = that spinner in this benchmark's session.\n"
          "ratio = median over the rounds of (round's loaded time / round's quiet time), [quartiles]; ctrl = the\n"
          "same for a pure-Python loop timed right before the row in every pass; /ctrl = the row's ratio over it")
    print(f"{'call':<46s}{'quiet':>10s}{'loaded':>10s}{'ratio [quartiles]':>20s}{'ctrl':>6s}{'/ctrl':>6s}"
          f"{'same sess.':>11s}{'ctrl':>6s}{'/ctrl':>6s}")
    worst: tuple[str, tuple[float, float, float]] = ("", (0.0, 0.0, 0.0))
    worst_rel = ("", 0.0)
    floor = 0.0
    medians = {name: tuple(statistics.median(times[p][name]) for p in passes) for name in cases}
    for name in cases:
        q = medians[name][0]
        cells, notes = [], {}
        for group in loaded_passes:
            ratios = _paired(times[group][name], times["quiet"][name])
            q1, med, q3 = _quartiles(ratios)
            if name.startswith(CONTROL):
                ctrl = rel = float("nan")
            else:
                ctrl = statistics.median(_paired(control[group][name], control["quiet"][name]))
                rel = statistics.median([r / c for r, c in zip(ratios, _paired(control[group][name],
                                                                               control["quiet"][name]),
                                                               strict=True)])
            cells.append((q1, med, q3, ctrl, rel))
            notes[group] = (f"{med:.2f}x quiet (rounds' quartiles {q1:.2f}-{q3:.2f})"
                            + ("" if ctrl != ctrl else f"; pure-Python control {ctrl:.2f}x, row/control {rel:.2f}"))
        (q1, med, q3, ctrl, rel), (_, ss, _, sctrl, srel) = cells
        if name.startswith(CONTROL):
            floor = max(floor, med)
        elif not name.startswith("[main"):
            worst = max(worst, (name, (q1, med, q3)), key=lambda x: x[1][1])
            worst_rel = max(worst_rel, (name, rel), key=lambda x: x[1])
        c1 = "" if ctrl != ctrl else f"{ctrl:>5.2f}x{rel:>6.2f}"
        c2 = "" if sctrl != sctrl else f"{sctrl:>5.2f}x{srel:>6.2f}"
        print(f"{name:<46s}{fmt_time(q):>10s}{fmt_time(medians[name][1]):>10s}"
              f"{f'{med:.2f}x [{q1:.2f}-{q3:.2f}]':>20s}{c1:>12s}{f'{ss:.2f}x':>11s}{c2:>12s}")
        record("quiet", name, q)
        t1 = medians[f"{ONE_CORE}{name}"][0] if f"{ONE_CORE}{name}" in medians else None
        for group, value in zip(loaded_passes, medians[name][1:], strict=True):
            bound = "" if t1 is None else (f"; bound {t1 / q / FAIR_SHARE[group]:.2f}x (one-core time "
                                           f"{t1 / q:.2f}x quiet, over {FAIR_SHARE[group]:.3g} cores)")
            record(group, name, value, note=notes[group] + bound)
    name, (q1, med, q3) = worst
    verdict = "met" if q3 <= 1.5 else ("MISSED" if q1 > 1.5 else "not settled (the rounds' quartiles straddle 1.5)")
    print(f"worst aeroprim ratio loaded/quiet: {med:.2f}x [{q1:.2f}-{q3:.2f}], {name} (target <= 1.5x) -> {verdict}")
    print(f"worst aeroprim ratio over the pure-Python control of the same rounds: {worst_rel[1]:.2f}, {worst_rel[0]}")
    print(f"this machine's floor: a single-threaded call that is not aeroprim's runs {floor:.2f}x slower")
    for name, (t1, _, _) in medians.items():
        if name.startswith(ONE_CORE):
            both = name[len(ONE_CORE):]
            q2, lo2, ss2 = medians[both]
            busy, same = (t1 / q2 / share for share in FAIR_SHARE.values())
            print(f"{both}: quiet T2 {fmt_time(q2)}, on one core T1 {fmt_time(t1)} (T1/T2 {t1 / q2:.2f}); one core "
                  f"busy {lo2 / q2:.2f}x ({lo2 / t1:.2f} T1, bound 0.75 T1/T2 = {busy:.2f}x), same session "
                  f"{ss2 / q2:.2f}x ({ss2 / t1:.2f} T1, bound 0.67 T1/T2 = {same:.2f}x)")
    for label in passes:
        for name, seen in blocks[label].items():
            where = places[label].get(name, [])
            shared = (f"; right after the timing the spinner was on the caller's CPU in {sum(c for c, _ in where)} "
                      f"and on a pool thread's in {sum(p for _, p in where)} of {len(where)} rounds") if where else ""
            tails = [_tail(b) for b in seen if b.trace]
            tail = f"; threads' last ends apart by {statistics.median(tails) * 1e3:.2f} ms (median)" if tails else ""
            print(f"{label}: {name}: {len(seen)} calls, {sum(b.apart for b in seen)} with the threads on disjoint "
                  f"CPUs, pool blocks {sum(b.by_pool for b in seen)} of {sum(b.by_pool + b.by_caller for b in seen)}"
                  f"{shared}{tail}")


def _tail(stats: threads.BlockStats) -> float:
    """Seconds between the first and the last thread's last block end (0 with one thread)."""
    ends: dict[int, float] = {}
    for who, _, end in stats.trace:
        ends[who] = max(ends.get(who, 0.0), end)
    return max(ends.values()) - min(ends.values())


if __name__ == "__main__":
    main()
