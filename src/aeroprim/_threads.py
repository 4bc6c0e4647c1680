"""BLAS threads under control: aeroprim's products run on one BLAS thread, the caller's setting is restored.

OpenBLAS splits every product over all its threads and spins waiting for them. On a busy machine a thread
whose core another process holds stalls the whole product: small and skinny products (a rollout of 10
trajectories, a PI^2 update) then take milliseconds instead of microseconds. Inside aeroprim's numerical calls
the BLAS libraries therefore run single-threaded (:func:`single_threaded_blas`, through threadpoolctl); large
batches are split by aeroprim itself into blocks of rollouts that a small thread pool takes one at a time
(:func:`parallel_map`), so a busy core only slows the block it happens to hold.

On a core that another process also wants, Linux shares the core in slices of a scheduler tick (4 ms here,
CONFIG_HZ=250): a pool thread can be stopped in the middle of a block and resume only a tick later, and a
product of a few milliseconds then waits for that one block. :func:`parallel_blocks` therefore lets the
calling thread take such a block over: once a recent product has seen a pool thread that late, pool threads
compute their blocks into memory of their own and copy them into the output only if the calling thread has not
claimed the block meanwhile; the calling thread writes its blocks, and the ones it takes over, directly. A
block is written into the output exactly once, by one thread, before the call returns.

The BLAS thread count is a process-wide setting of the library, so the scope is shared by every thread of the
process while any aeroprim call is running: the first call to enter records the caller's setting and sets one
thread, the last to leave restores it (nested and concurrent calls are counted).
"""

from __future__ import annotations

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
    "THREADS_ENV_VAR", "BlockStats", "blas_thread_counts", "n_cores", "parallel_blocks", "parallel_map",
    "single_threaded", "single_threaded_blas", "takeover_active",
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
    """Call ``fn`` on every item, with up to ``workers`` threads taking the next item as each one finishes.

    Meant for blocks of one large product that release the GIL (NumPy's ``matmul`` into ``out=``); each block
    runs on one BLAS thread when called inside :func:`single_threaded_blas`. The calling thread is one of the
    workers (it takes blocks too, so only ``workers - 1`` pool threads are woken, and it is already running when
    the last block ends). With ``workers <= 1`` (or one item) everything runs inline. The first exception is
    re-raised after the running blocks have finished.
    """
    todo = list(items)
    workers = min(workers, n_cores(), len(todo))
    if workers <= 1:
        for item in todo:
            fn(item)
        return
    pool = _get_pool()
    queue = iter(todo)
    take = threading.Lock()
    failed = threading.Event()

    def worker() -> None:
        while not failed.is_set():
            with take:
                item = next(queue, _END)
            if item is _END:
                return
            try:
                fn(item)  # type: ignore[arg-type]
            except BaseException:
                failed.set()
                raise

    futures = [pool.submit(worker) for _ in range(workers - 1)]
    mine: BaseException | None = None
    try:
        worker()
    except BaseException as exc:  # the pool's blocks still finish before anything is raised
        mine = exc
    errors = [mine] + [f.exception() for f in futures]
    for err in errors:
        if err is not None:
            raise err


_END = object()


#: A product whose pool thread was this late (s) is taken as a sign that a core is shared with another process.
_LATE_FLOOR = 0.0005
#: For this long (s) after such a sign, parallel products let the calling thread take late blocks over.
_TAKEOVER_MEMORY = 1.0
#: The calling thread waits this many of its own mean block times for a late pool block before taking it over.
_PATIENCE = 1.5
#: A late pool thread turns takeover on only when the calling thread itself ran at least this share of the wall
#: time of its blocks (its core was free: there is a free core to take the work over on; on a machine where every
#: core is contended, takeover's copies and duplicated blocks would only cost CPU time).
_FREE_SHARE = 0.8


@dataclass
class BlockStats:
    """What one :func:`parallel_blocks` call did (for tests and benchmarks; nothing depends on it).

    Attributes
    ----------
    takeover : bool
        Whether the call ran with takeover (pool threads computing into memory of their own).
    by_caller, by_pool, taken_over : int
        Blocks written by the calling thread (its own and taken-over ones), by pool threads, and of those
        the calling thread took over from a late pool thread.
    late : bool
        Whether a pool thread was late (the calling thread waited for it longer than its patience).
    caller_share : float
        CPU time over wall time of the calling thread's blocks (1 when its core was its own).
    """

    takeover: bool = False
    by_caller: int = 0
    by_pool: int = 0
    taken_over: int = 0
    late: bool = False
    caller_share: float = 1.0


_last_late = -float("inf")  # time.monotonic() of the last late pool thread seen
last_block_stats = BlockStats()


def _note_late(now: float) -> None:
    global _last_late
    _last_late = now


#: None: takeover as :func:`takeover_active` decides; True or False: always on or off (for A/B benchmarks).
force_takeover: bool | None = None


def takeover_active() -> bool:
    """Whether a parallel product now would let the calling thread take late blocks over (a pool thread was late
    less than :data:`_TAKEOVER_MEMORY` seconds ago, or :data:`force_takeover`)."""
    if force_takeover is not None:
        return force_takeover
    return time.monotonic() - _last_late < _TAKEOVER_MEMORY


def parallel_blocks(direct: Callable[[T], None], private: Callable[[T], Callable[[], None]], items: Iterable[T],
                    *, workers: int, takeover: bool | None = None) -> BlockStats:
    """Write every item's block once, over up to ``workers`` threads; a late pool thread's block is taken over.

    Parameters
    ----------
    direct : callable
        ``direct(item)`` computes the item's block straight into the output.
    private : callable
        ``private(item)`` computes the same block into memory of the calling thread's own (nothing the caller
        can see is written) and returns a function that copies it into the output. It must give the same values
        as ``direct``.
    items : iterable
    workers : int
        Threads at most, the calling thread included (also at most :func:`n_cores` and the number of items).
    takeover : bool, optional
        Force takeover on or off; by default it is on for :data:`_TAKEOVER_MEMORY` seconds after a call whose pool
        thread was late while the calling thread had its core (:data:`_FREE_SHARE`), so a quiet machine writes
        every block directly, at no extra cost.

    Returns
    -------
    BlockStats

    Notes
    -----
    Without takeover this is :func:`parallel_map` of ``direct``. With it, pool threads run ``private`` and then
    claim the block; the calling thread runs ``direct`` on the blocks it takes from the queue and, once the queue is
    empty, waits for each block still in a pool thread's hands for :data:`_PATIENCE` times its own mean block time,
    then claims it and computes it itself. A block is claimed once: the loser's result is dropped, and a pool
    thread that loses has written nothing the caller can see. A pool thread that was stopped mid-block may still
    finish computing into its own memory after this returns; a pool thread that is copying its claimed block is
    always waited for.
    """
    global last_block_stats
    todo = list(items)
    workers = min(workers, n_cores(), len(todo))
    stats = BlockStats()
    if workers <= 1:
        for item in todo:
            direct(item)
        stats.by_caller = len(todo)
        last_block_stats = stats
        return stats
    if takeover is None:
        takeover = takeover_active()
    stats.takeover = takeover
    pool = _get_pool()
    n = len(todo)
    owner = [0] * n  # 0 not claimed, 1 claimed by the calling thread, 2 by a pool thread
    written = [threading.Event() for _ in range(n)]
    lock = threading.Lock()
    nxt = 0
    failed = threading.Event()
    counts = [0, 0]  # blocks written by pool threads, taken over

    def take(by_pool: bool) -> int:
        nonlocal nxt
        with lock:
            if nxt >= n or failed.is_set():
                return -1
            k, nxt = nxt, nxt + 1
            if not by_pool:
                owner[k] = 1
            return k

    def claim(k: int, who: int) -> bool:
        with lock:
            if owner[k]:
                return False
            owner[k] = who
            return True

    def pool_worker() -> None:
        while (k := take(True)) >= 0:
            try:
                if takeover:
                    if owner[k]:  # the calling thread has claimed it already
                        continue
                    copy = private(todo[k])
                    if not claim(k, 2):
                        continue
                    copy()
                else:
                    owner[k] = 2
                    direct(todo[k])
                with lock:
                    counts[0] += 1
                written[k].set()
            except BaseException:
                failed.set()
                written[k].set()
                raise

    futures = [pool.submit(pool_worker) for _ in range(workers - 1)]
    mine: BaseException | None = None
    spent, spent_cpu, done_here = 0.0, 0.0, 0
    try:
        while (k := take(False)) >= 0:
            t0, c0 = time.perf_counter(), time.thread_time()
            direct(todo[k])
            spent += time.perf_counter() - t0
            spent_cpu += time.thread_time() - c0
            done_here += 1
            written[k].set()
        patience = _PATIENCE * spent / done_here if done_here else _LATE_FLOOR
        for k in range(n):
            if written[k].is_set() or failed.is_set():
                continue
            if written[k].wait(max(patience, _LATE_FLOOR)):
                continue
            stats.late = True
            if takeover and claim(k, 1):
                direct(todo[k])
                counts[1] += 1
                written[k].set()
            else:
                written[k].wait()
    except BaseException as exc:  # the pool's blocks still finish before anything is raised
        mine = exc
        failed.set()
    if not takeover or mine is not None or failed.is_set():
        errors = [mine] + [f.exception() for f in futures]
        for err in errors:
            if err is not None:
                raise err
    stats.caller_share = spent_cpu / spent if spent > 0 else 1.0
    if stats.late and stats.caller_share >= _FREE_SHARE:  # the caller had its core, the pool thread did not
        _note_late(time.monotonic())
    stats.by_pool, stats.taken_over = counts[0], counts[1]
    stats.by_caller = n - counts[0]
    last_block_stats = stats
    return stats


def _get_pool() -> ThreadPoolExecutor:
    global _pool
    with _lock:
        if _pool is None:
            _pool = ThreadPoolExecutor(max_workers=n_cores(), thread_name_prefix="aeroprim-blas")
        return _pool
