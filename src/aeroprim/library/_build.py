"""Build a maneuver library over a grid of goals (and starts) on Dask: one machine by default, any cluster.

Each (start, goal) pair is one pure task (:func:`aeroprim.library._build_task.run_task`): the MPC demonstration,
its imitation, the feasibility check against the vehicle's limits and, when asked, the certificate. The tasks run
on a ``dask.distributed`` cluster: by default a :class:`~distributed.LocalCluster` started here with one worker
process per core and closed at the end, or the existing scheduler at ``scheduler`` (``tcp://host:8786``) with the
same code. The client is the one writer: it stores results as they complete, in batched transactions.

Resumable and idempotent: every task has a key, the SHA-256 of (task version, system, settings, start, goal),
recorded with its outcome in the library; a rerun skips recorded keys, so an interrupted build (Ctrl-C, a killed
client) is completed by running it again, having lost at most the batch in flight. A worker that dies mid-task
has its task rescheduled on another worker by Dask; a task lost for good (its workers kept dying) is counted as
``n_lost``, not recorded, and retried by the next run. Deterministic: a task's result depends only on its inputs
(BLAS is held to one thread in every task), and names come from keys, so the library's content does not depend
on the number of workers or the order of completion.
"""

from __future__ import annotations

import json
import logging
import os
import time
from collections import Counter
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from aeroprim._checks import check_array, check_int, check_positive
from aeroprim._errors import ShapeError, ValidationError
from aeroprim.library._build_store import stored_keys, write_batch
from aeroprim.library._build_task import BuildSettings, run_task, task_key
from aeroprim.library._library import open_library

__all__ = ["BuildResult", "build_library", "default_workers"]

logger = logging.getLogger(__name__)

#: Called after every finished task with (done, failed, total) of this run.
ProgressCallback = Callable[[int, int, int], None]
_STAGES = ("mpc", "fit", "feasibility", "certificate")


def default_workers() -> int:
    """One worker per core this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


@dataclass(frozen=True)
class BuildResult:
    """What a build did.

    Attributes
    ----------
    library : Path
    n_goals : int
        Tasks of the build (start x goal pairs, duplicates removed).
    n_skipped : int
        Already recorded by an earlier run (not run again).
    n_stored, n_failed : int
        Tasks of the build now stored as primitives / recorded as failures (this run and earlier ones).
    n_new : int
        Recorded by this run.
    n_lost : int
        Tasks that could not finish (their workers kept dying); not recorded, the next run retries them.
    failures : dict of str to int
        Recorded failures of the build by kind.
    seconds : float
        Wall time of this run (cluster start-up included).
    tasks_per_second : float
        Tasks finished by this run per second of wall time.
    stage_seconds : dict of str to float
        Time spent per stage, summed over this run's tasks in the workers (mpc, fit, feasibility,
        certificate) and in the client (write).
    workers : int
        Workers the cluster had when the build started.
    scheduler : str or None
        Address of the external scheduler, or None for the local cluster.
    """

    library: Path
    n_goals: int
    n_skipped: int
    n_stored: int
    n_failed: int
    n_new: int
    n_lost: int
    failures: dict[str, int]
    seconds: float
    tasks_per_second: float
    stage_seconds: dict[str, float] = field(default_factory=dict)
    workers: int = 0
    scheduler: str | None = None

    @property
    def complete(self) -> bool:
        """Every task of the build is recorded."""
        return self.n_stored + self.n_failed == self.n_goals

    def summary(self) -> dict[str, Any]:
        """JSON-ready summary (what ``aeroprim library build --json`` prints)."""
        return {"library": str(self.library), "n_goals": self.n_goals, "n_stored": self.n_stored,
                "n_failed": self.n_failed, "failures": dict(self.failures), "n_skipped": self.n_skipped,
                "n_new": self.n_new, "n_lost": self.n_lost, "complete": self.complete,
                "seconds": self.seconds, "tasks_per_second": self.tasks_per_second,
                "stage_seconds": dict(self.stage_seconds), "workers": self.workers, "scheduler": self.scheduler}


def _pairs(goals: ArrayLike, starts: ArrayLike | None, n_states: int) -> np.ndarray:
    g = check_array(goals, "goals", ndim=2)
    if g.shape[1] != n_states or g.shape[0] < 1:
        raise ShapeError(f"goals: expected shape (n >= 1, {n_states}), got {g.shape}")
    s = np.zeros((1, n_states)) if starts is None else check_array(starts, "starts", ndim=2)
    if s.shape[1] != n_states or s.shape[0] < 1:
        raise ShapeError(f"starts: expected shape (n >= 1, {n_states}), got {s.shape}")
    pairs = np.concatenate([np.repeat(s, g.shape[0], axis=0), np.tile(g, (s.shape[0], 1))], axis=1)
    _, first = np.unique(pairs, axis=0, return_index=True)
    return pairs[np.sort(first)]


class _Writer:
    """The client's batched writer: buffers results and commits them together."""

    def __init__(self, lib: Any, system: str, settings: dict[str, Any], batch_size: int, flush_seconds: float):
        self.lib, self.system, self.settings = lib, system, settings
        self.batch_size, self.flush_seconds = batch_size, flush_seconds
        self.buffer: list[dict[str, Any]] = []
        self.last = time.monotonic()
        self.n_new = 0
        self.seconds = 0.0

    def add(self, result: dict[str, Any]) -> None:
        self.buffer.append(result)
        if len(self.buffer) >= self.batch_size or time.monotonic() - self.last >= self.flush_seconds:
            self.flush()

    def flush(self) -> None:
        if self.buffer:
            t0 = time.perf_counter()
            self.n_new += write_batch(self.lib.conn, self.system, self.settings, self.buffer)
            self.seconds += time.perf_counter() - t0
            logger.debug("build: committed a batch of %d", len(self.buffer))
            self.buffer = []
        self.last = time.monotonic()


#: Where a cluster started here serves its HTTP routes: this machine only, any free port.
LOCAL_HTTP = "127.0.0.1:0"


def _client(workers: int | None, scheduler: str | None) -> tuple[Any, Any]:
    from dask.distributed import Client, LocalCluster

    if scheduler is not None:
        return Client(scheduler, timeout="30s"), None
    n = default_workers() if workers is None else workers
    # the scheduler's HTTP routes (health, metrics) on a free local port: with dashboard_address=None it still
    # takes 8787 and warns "Port 8787 is already in use" when another cluster (a notebook's, a second build) has it
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=LOCAL_HTTP,
                           silence_logs=logging.ERROR)
    try:
        return Client(cluster), cluster
    except BaseException:
        cluster.close()
        raise


def _run_all(client: Any, todo: list[tuple[list[float], list[float]]], settings: dict[str, Any], writer: _Writer,
             progress: ProgressCallback | None, max_in_flight: int) -> tuple[int, Counter[str], dict[str, float]]:
    """Submit the tasks (a bounded window in flight) and hand results to the writer as they complete."""
    from dask.distributed import as_completed

    queue: Iterator[tuple[list[float], list[float]]] = iter(todo)
    futures = as_completed()

    def submit_next() -> bool:
        pair = next(queue, None)
        if pair is None:
            return False
        key = task_key(settings, np.asarray(pair[0]), np.asarray(pair[1]))
        futures.add(client.submit(run_task, settings, pair[0], pair[1], key=f"aeroprim-build-{key}", pure=False))
        return True

    for _ in range(max_in_flight):
        if not submit_next():
            break
    lost, failed = 0, Counter[str]()
    stages = dict.fromkeys(_STAGES, 0.0)
    for done, fut in enumerate(futures, start=1):
        try:
            result = fut.result()
        except Exception as exc:  # the task never returned (KilledWorker, a lost connection): retry next run
            lost += 1
            logger.warning("build: a task was lost (%s: %s); rerun the build to retry it", type(exc).__name__, exc)
        else:
            for stage, sec in result.get("timings", {}).items():
                stages[stage] = stages.get(stage, 0.0) + float(sec)
            if result["status"] == "failed":
                failed[result["kind"]] += 1
            writer.add(result)
        finally:
            fut.release()
        if progress is not None:
            progress(done, sum(failed.values()) + lost, len(todo))
        submit_next()
    return lost, failed, stages


def build_library(
    goals: ArrayLike,
    *,
    starts: ArrayLike | None = None,
    settings: BuildSettings | None = None,
    library: str | os.PathLike[str] | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    batch_size: int = 64,
    flush_seconds: float = 5.0,
    progress: ProgressCallback | None = None,
) -> BuildResult:
    """Build (or complete) a library of primitives over ``goals`` (and ``starts``) on Dask.

    Parameters
    ----------
    goals : array_like, shape (n_goals, n_states)
        E.g. :func:`aeroprim.library.parse_grid` of ``"x=-1.5:1.5:13,y=-1.5:1.5:13,beta=-3.14:3.14:8"``.
    starts : array_like, shape (n_starts, n_states), optional
        Every goal is flown from every start (default: the origin).
    settings : BuildSettings, optional
        MPC preset, basis size, certification (default :class:`BuildSettings()`).
    library : path-like, optional
        The library file (else ``$AEROPRIM_LIBRARY``, else the user data directory).
    workers : int, optional
        Worker processes of the local cluster (default: one per core). Not with ``scheduler``.
    scheduler : str, optional
        Address of a running Dask scheduler, e.g. ``"tcp://host:8786"``; its workers must have aeroprim.
    batch_size : int
        Results per write transaction.
    flush_seconds : float
        Commit a partial batch after this long, so a slow build loses little when interrupted.
    progress : callable, optional
        ``progress(done, failed, total)`` after every finished task of this run.

    Returns
    -------
    BuildResult
    """
    cfg = BuildSettings() if settings is None else settings
    if not isinstance(cfg, BuildSettings):
        raise ValidationError(f"settings: expected BuildSettings or None, got {type(cfg).__name__}")
    if workers is not None and scheduler is not None:
        raise ValidationError("workers: give either workers (a local cluster) or scheduler (an existing one)")
    if workers is not None:
        check_int(workers, "workers", minimum=1, maximum=4096)
    if scheduler is not None and (not isinstance(scheduler, str) or not scheduler.strip()):
        raise ValidationError(f"scheduler: expected an address such as tcp://host:8786, got {scheduler!r}")
    batch_size = check_int(batch_size, "batch_size", minimum=1)
    flush_seconds = check_positive(flush_seconds, "flush_seconds")
    from aeroprim.systems import Unicycle2D

    n_states = len(Unicycle2D.state_names)
    pairs = _pairs(goals, starts, n_states)
    s = cfg.to_dict()
    keys = [task_key(s, p[:n_states], p[n_states:]) for p in pairs]
    t_start = time.perf_counter()
    with open_library(library) as lib:
        done_before = stored_keys(lib.conn, keys)
        todo = [(p[:n_states].tolist(), p[n_states:].tolist()) for p, k in zip(pairs, keys, strict=True)
                if k not in done_before]
        logger.info("build: %d task(s), %d recorded already, %d to run", len(pairs), len(done_before), len(todo))
        writer = _Writer(lib, cfg.system, s, batch_size, flush_seconds)
        lost, n_workers, stages = 0, 0, dict.fromkeys(_STAGES, 0.0)
        if todo:
            client, cluster = _client(workers, scheduler)
            try:
                n_workers = len(client.scheduler_info().get("workers", {}))
                lost, _, stages = _run_all(client, todo, s, writer, progress,
                                           max_in_flight=max(32, 4 * max(n_workers, 1)))
            finally:
                try:
                    writer.flush()  # what completed is kept, also on Ctrl-C
                finally:
                    client.close()
                    if cluster is not None:
                        cluster.close()
        stages["write"] = writer.seconds
        rows = lib.conn.execute(
            "SELECT status, kind, count(*) FROM build_tasks WHERE key IN (SELECT value FROM json_each(?)) "
            "GROUP BY status, kind", (json.dumps(keys),)).fetchall()
    seconds = time.perf_counter() - t_start
    n_stored = sum(r[2] for r in rows if r[0] == "stored")
    failures = {str(r[1]): int(r[2]) for r in rows if r[0] == "failed"}
    n_run = len(todo) - lost
    return BuildResult(
        library=lib.path, n_goals=len(pairs), n_skipped=len(done_before), n_stored=n_stored,
        n_failed=sum(failures.values()), n_new=writer.n_new, n_lost=lost, failures=failures, seconds=seconds,
        tasks_per_second=n_run / seconds if seconds > 0 else 0.0, stage_seconds=stages, workers=n_workers,
        scheduler=scheduler)
