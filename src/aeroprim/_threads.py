"""BLAS threads under control: aeroprim's products run on one BLAS thread, the caller's setting is restored.

OpenBLAS splits every product over all its threads and spins waiting for them. On a busy machine a thread
whose core another process holds stalls the whole product: small and skinny products (a rollout of 10
trajectories, a PI^2 update) then take milliseconds instead of microseconds. Inside aeroprim's numerical calls
the BLAS libraries therefore run single-threaded (:func:`single_threaded_blas`, through threadpoolctl); large
batches are split by aeroprim itself into blocks of rollouts that a small thread pool takes one at a time
(:func:`parallel_map`), so a busy core only slows the block it happens to hold.

The BLAS thread count is a process-wide setting of the library, so the scope is shared by every thread of the
process while any aeroprim call is running: the first call to enter records the caller's setting and sets one
thread, the last to leave restores it (nested and concurrent calls are counted).
"""

from __future__ import annotations

import functools
import os
import sys
import threading
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager
from typing import Any, ParamSpec, TypeVar

__all__ = [
    "THREADS_ENV_VAR", "blas_thread_counts", "n_cores", "parallel_map", "single_threaded", "single_threaded_blas",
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
    global _pool
    todo = list(items)
    workers = min(workers, n_cores(), len(todo))
    if workers <= 1:
        for item in todo:
            fn(item)
        return
    with _lock:
        if _pool is None:
            _pool = ThreadPoolExecutor(max_workers=n_cores(), thread_name_prefix="aeroprim-blas")
        pool = _pool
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
