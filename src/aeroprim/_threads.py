"""BLAS threads under control: aeroprim's products run on one BLAS thread, the caller's setting is restored.

OpenBLAS splits every product over all its threads and spins waiting for them. On a busy machine a thread
whose core another process holds stalls the whole product: small and skinny products (a rollout of 10
trajectories, a PI^2 update) then take milliseconds instead of microseconds. Inside aeroprim's numerical calls
the BLAS libraries therefore run single-threaded (:func:`single_threaded_blas`, through threadpoolctl); large
batches are split by aeroprim itself into blocks that a small thread pool takes one at a time
(:func:`parallel_blocks`; row ranges sized by each thread's measured speed, :func:`parallel_ranges`), so a busy
core only slows the block it happens to hold.

When another process keeps one core busy, Linux's autogroup scheduler (which shares the CPU between sessions
first) tends to place both of aeroprim's threads on the other core, where they are time-sliced and do less than
one thread alone would; :func:`parallel_blocks` therefore keeps the calling thread and its pool threads on
disjoint CPUs for the length of a product. During such a product (a batch of rollouts above about 5e7 flops, as
:func:`aeroprim.primitives.rollout_batch` splits over the cores) the calling thread's CPU mask is narrowed to the
one CPU it is on, and restored before the call returns (also on an error). ``AEROPRIM_PIN_THREADS=0`` leaves every
mask alone (the threads still split the product); ``AEROPRIM_THREADS=1`` runs every product on the calling thread
alone, with no pool and no pinning.

The BLAS thread count is a process-wide setting of the library, so the scope is shared by every thread of the
process while any aeroprim call is running: the first call to enter records the caller's setting and sets one
thread, the last to leave restores it (nested and concurrent calls are counted).
"""

from __future__ import annotations

import contextlib
import functools
import os
import sys
import threading
import time
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any, ParamSpec, TypeVar

__all__ = [
    "PIN_ENV_VAR", "THREADS_ENV_VAR", "BlockStats", "blas_thread_counts", "current_cpu", "n_cores",
    "parallel_blocks", "parallel_map", "parallel_ranges", "pin_threads", "single_threaded", "single_threaded_blas",
]

P = ParamSpec("P")
R = TypeVar("R")
T = TypeVar("T")

_lock = threading.Lock()
_depth = 0
_saved: list[tuple[Any, int]] = []  # (threadpoolctl LibController, its thread count before the scope)
_controller: Any = None
_n_modules = 0
_pool: ThreadPoolExecutor | None = None


THREADS_ENV_VAR = "AEROPRIM_THREADS"
PIN_ENV_VAR = "AEROPRIM_PIN_THREADS"


def n_cores() -> int:
    """Threads aeroprim's own parallel products may use: the cores this process may run on (its CPU affinity),
    at most ``$AEROPRIM_THREADS`` when that is set (a positive integer; ``1`` keeps every call on one core, the
    steadiest figures on a machine that other processes share)."""
    try:
        cores = max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        cores = max(1, os.cpu_count() or 1)
    text = os.environ.get(THREADS_ENV_VAR, "").strip()
    if not text:
        return cores
    if not text.isdigit() or int(text) < 1:
        from aeroprim._errors import ValidationError

        raise ValidationError(f"${THREADS_ENV_VAR}: expected a positive whole number of threads, got {text!r}")
    return min(cores, int(text))


def pin_threads() -> bool:
    """Whether :func:`parallel_blocks` may narrow its threads' CPU masks: unless ``$AEROPRIM_PIN_THREADS`` is
    ``0`` (``1`` or unset: yes)."""
    text = os.environ.get(PIN_ENV_VAR, "").strip()
    if text not in ("", "0", "1"):
        from aeroprim._errors import ValidationError

        raise ValidationError(f"${PIN_ENV_VAR}: expected 0 (leave CPU masks alone) or 1, got {text!r}")
    return text != "0"


def _blas_libraries() -> list[Any]:
    """threadpoolctl's controllers of the BLAS libraries loaded now (looked up again after new imports)."""
    global _controller, _n_modules
    from threadpoolctl import ThreadpoolController  # type: ignore[import-untyped]

    if _controller is None or len(sys.modules) != _n_modules:
        _controller = ThreadpoolController()
        _n_modules = len(sys.modules)
    return [lib for lib in _controller.lib_controllers if lib.user_api == "blas"]


def blas_thread_counts() -> dict[str, int]:
    """The current thread count of every BLAS library loaded in the process, by file path."""
    from threadpoolctl import threadpool_info

    return {info["filepath"]: int(info["num_threads"]) for info in threadpool_info() if info["user_api"] == "blas"}


@contextmanager
def single_threaded_blas() -> Iterator[None]:
    """Run the block with every BLAS library at one thread; the previous counts come back on exit."""
    global _depth
    with _lock:
        if _depth == 0:
            _saved.clear()
            for lib in _blas_libraries():
                n = int(lib.get_num_threads())
                if n != 1:
                    lib.set_num_threads(1)
                    _saved.append((lib, n))
        _depth += 1
    try:
        yield
    finally:
        with _lock:
            _depth -= 1
            if _depth == 0:
                for lib, n in _saved:
                    lib.set_num_threads(n)
                _saved.clear()


def single_threaded(fn: Callable[P, R]) -> Callable[P, R]:
    """Decorator: ``fn`` runs inside :func:`single_threaded_blas`."""

    @functools.wraps(fn)
    def wrapper(*args: P.args, **kwargs: P.kwargs) -> R:
        with single_threaded_blas():
            return fn(*args, **kwargs)

    return wrapper


def parallel_map(fn: Callable[[T], object], items: Iterable[T], *, workers: int) -> None:
    """Call ``fn`` on every item, with up to ``workers`` threads taking the next item as each one finishes
    (:func:`parallel_blocks` without its statistics)."""
    parallel_blocks(fn, items, workers=workers)


@dataclass(frozen=True)
class BlockStats:
    """What one :func:`parallel_blocks` call did (for tests and benchmarks; nothing depends on it).

    Attributes
    ----------
    by_caller, by_pool : int
        Items done by the calling thread and by pool threads.
    apart : bool
        Whether the calling thread and the pool threads ran on disjoint CPUs (:func:`parallel_blocks`).
    trace : tuple of (int, float, float)
        Every item as ``(thread, start, end)``: thread 0 is the caller; seconds from the call's start.
    """

    by_caller: int = 0
    by_pool: int = 0
    apart: bool = False
    trace: tuple[tuple[int, float, float], ...] = ()


last_block_stats = BlockStats()


def _load_sched_getcpu() -> Callable[[], int] | None:
    try:
        import ctypes

        fn = ctypes.CDLL(None, use_errno=True).sched_getcpu
        fn.restype = ctypes.c_int
        fn.argtypes = []
        return fn if fn() >= 0 else None
    except (OSError, AttributeError, TypeError):  # pragma: no cover - no glibc/musl (TypeError: Windows)
        return None


_sched_getcpu = _load_sched_getcpu()


def current_cpu() -> int | None:
    """The CPU the calling thread runs on at this moment (the C library's ``sched_getcpu``), None where unknown."""
    if _sched_getcpu is None:  # pragma: no cover - no glibc/musl
        return None
    cpu = int(_sched_getcpu())
    return cpu if cpu >= 0 else None


@contextmanager
def _pinned(cpus: set[int] | None) -> Iterator[set[int] | None]:
    """The calling thread restricted to ``cpus`` while the block runs, its own CPU mask restored afterwards.

    Yields the mask it had before (None when it is not pinned: for ``None``, or where the mask cannot be set)."""
    if cpus is None:
        yield None
        return
    try:
        before = os.sched_getaffinity(0)
        os.sched_setaffinity(0, cpus)
    except (AttributeError, OSError, ValueError):  # pragma: no cover - not Linux, or CPUs gone
        yield None
        return
    try:
        yield before
    finally:
        os.sched_setaffinity(0, before)


def _release(tid: int, mask: set[int]) -> None:
    """Give thread ``tid`` of this process its CPU mask ``mask`` back (nothing if it is gone)."""
    with contextlib.suppress(OSError, ValueError):  # the thread ended meanwhile
        os.sched_setaffinity(tid, mask)


def parallel_blocks(fn: Callable[[T], object], items: Iterable[T], *, workers: int) -> BlockStats:
    """Call ``fn`` on every item once, with up to ``workers`` threads taking the next item as each one finishes;
    the calling thread and the pool threads run on disjoint CPUs meanwhile.

    Meant for blocks of one large product that release the GIL (NumPy's ``matmul`` into ``out=``), each on one
    BLAS thread (inside :func:`single_threaded_blas`). The calling thread is one of the workers (only
    ``workers - 1`` pool threads are woken, and it is already running when the last block ends).

    For the call, the calling thread is restricted to the CPU it is on and the pool threads to the other CPUs of
    its mask (each thread's own mask comes back afterwards). Without that, when another process keeps one core
    busy, Linux often puts both of this process's threads on the free core: its autogroup scheduler shares the
    CPU between sessions first, and one core each for "the other program" and "this one" looks balanced to it.
    Time-sliced there they do less than one thread alone. Kept apart, one thread has the free core and the other
    a share of the busy one, and blocks go to whichever thread is free (measured 2026-12-22 on 2 cores, 10,000
    rollouts: 168-180 ms apart against 211-225 ms left to the scheduler, 114 ms quiet; with the spinner in the
    caller's own session 151-154 ms against 180-196 ms). On a quiet machine the threads run on different cores
    anyway (114 ms either way). ``AEROPRIM_PIN_THREADS=0`` (:func:`pin_threads`) leaves the masks alone.

    The first thread that has nothing left to take gives the threads still working their own masks back before it
    waits or leaves: a thread stalled beside another process's spinner may then move to the CPU that just went
    idle. With rate-guided row ranges (:func:`parallel_ranges`) beside a spinner, 1,000 rollouts took 23.0-28.1 ms
    (medians of alternating runs, 2026-12-22) so against 24.1-30.6 ms kept pinned to the end, 10.8 against 14.9 ms
    in float32.

    With ``workers <= 1`` (or one item) everything runs inline. The first exception is re-raised after the running
    blocks have finished.

    Parameters
    ----------
    fn : callable
        ``fn(item)`` computes one block.
    items : iterable
    workers : int
        Threads at most, the calling thread included (also at most :func:`n_cores` and the number of items).

    Returns
    -------
    BlockStats
    """
    todo = list(items)
    queue = iter(todo)

    def take(who: int, now: float) -> object:
        return next(queue, _END)

    return _run(fn, take, None, len(todo), todo, workers)


def parallel_ranges(fn: Callable[[tuple[int, int]], object], n: int, *, workers: int, min_size: int,
                    grain: int = 1) -> BlockStats:
    """Call ``fn((r0, r1))`` on contiguous ranges covering ``[0, n)`` once, sized by each thread's measured speed
    (:class:`aeroprim._ranges.RateGuided`), with threads as in :func:`parallel_blocks`.

    A thread on a core that another process holds takes smaller ranges and leaves the last ones to a faster
    thread, so the call does not wait at its end for a range held by a thread that gets a third of its core.

    Parameters
    ----------
    fn : callable
        ``fn((r0, r1))`` computes rows ``r0`` to ``r1 - 1``.
    n : int
        Rows.
    workers : int
        Threads at most, the calling thread included (also at most :func:`n_cores`).
    min_size : int
        Rows per range at least (the last one may be smaller).
    grain : int
        Every range but the last starts and ends at a multiple of ``grain`` rows.

    Returns
    -------
    BlockStats
    """
    from aeroprim._ranges import RateGuided

    workers = max(1, min(workers, n_cores(), -(-n // max(1, min_size))))
    plan = RateGuided(n, workers, min_size=min_size, grain=grain)

    def take(who: int, now: float) -> object:
        got = plan.take(who, now)
        return _END if got is None else got

    return _run(fn, take, plan.finish, n, [(0, n)], workers)


def _run(fn: Callable[[T], object], take: Callable[[int, float], object],
         finish: Callable[[int, float], None] | None, size: int, inline: list[T], workers: int) -> BlockStats:
    """Threads ``0 .. workers - 1`` (0 is the caller) each call ``fn(take(who, now))`` until it returns ``_END``,
    ``finish(who, now)`` after each item; with one worker, ``fn`` on each of ``inline`` on the caller."""
    global last_block_stats
    workers = min(workers, n_cores(), size)
    if workers <= 1:
        for item in inline:
            fn(item)
        last_block_stats = BlockStats(by_caller=len(inline))
        return last_block_stats
    try:
        mask = os.sched_getaffinity(0)
    except AttributeError:  # pragma: no cover - not Linux
        mask = set()
    cpu = current_cpu() if pin_threads() else None
    apart = cpu is not None and cpu in mask and len(mask) > 1
    pool = _get_pool()
    lock = threading.Lock()
    failed = threading.Event()
    counts = [0, 0]  # items done by the calling thread, by pool threads
    pinned = [0]  # threads that are pinned
    held: dict[int, tuple[int, set[int]]] = {}  # pinned threads still working: thread id, mask before
    trace: list[tuple[int, float, float]] = []
    t0 = time.perf_counter()

    def work(who: int, cpus: set[int] | None) -> None:
        with _pinned(cpus if apart else None) as before:
            with lock:
                if before is not None:
                    pinned[0] += 1
                    held[who] = (threading.get_native_id(), before)
            while not failed.is_set():
                with lock:
                    start = time.perf_counter()
                    item = take(who, start - t0)
                    if item is _END:  # done: the threads still working may run on this one's CPU too
                        held.pop(who, None)
                        for tid, mask_before in held.values():
                            _release(tid, mask_before)
                        held.clear()
                        return
                try:
                    fn(item)  # type: ignore[arg-type]
                except BaseException:
                    failed.set()
                    raise
                with lock:
                    end = time.perf_counter() - t0
                    if finish is not None:
                        finish(who, end)
                    counts[min(who, 1)] += 1
                    trace.append((who, start - t0, end))

    others = mask - {cpu} if apart else None
    futures = [pool.submit(work, who, others) for who in range(1, workers)]
    mine: BaseException | None = None
    try:
        work(0, {cpu} if apart and cpu is not None else None)
    except BaseException as exc:  # the pool's blocks still finish before anything is raised
        mine = exc
    errors = [mine] + [f.exception() for f in futures]
    for err in errors:
        if err is not None:
            raise err
    last_block_stats = BlockStats(by_caller=counts[0], by_pool=counts[1], apart=pinned[0] == workers,
                                  trace=tuple(trace))
    return last_block_stats


_END = object()


def _get_pool() -> ThreadPoolExecutor:
    global _pool
    with _lock:
        if _pool is None:
            _pool = ThreadPoolExecutor(max_workers=n_cores(), thread_name_prefix="aeroprim-blas")
        return _pool
