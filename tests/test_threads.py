"""BLAS threads: aeroprim's calls run on one BLAS thread, and the caller's setting is unchanged afterwards."""

from __future__ import annotations

import itertools
import os
import threading
import time

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from threadpoolctl import threadpool_limits

import aeroprim._threads as threads
from aeroprim._threads import blas_thread_counts, current_cpu, parallel_map, single_threaded_blas
from aeroprim.learning import PI2Settings, learn
from aeroprim.primitives import DMP, DMPParams, rollout_batch


def _dmp() -> DMP:
    rng = np.random.default_rng(0)
    return DMP(weights=rng.normal(size=(2, 10)), start=np.zeros(2), goal=np.ones(2), duration=1.0,
               params=DMPParams(n_basis=10))


@pytest.mark.parametrize("caller", [1, 2, 3])
def test_the_callers_thread_setting_is_unchanged_after_a_rollout(caller: int) -> None:
    with threadpool_limits(limits=caller, user_api="blas"):
        before = blas_thread_counts()
        assert caller in before.values()
        rollout_batch(_dmp(), weights=np.zeros((2000, 2, 10)), dt=0.001, derivatives=False)  # parallel blocks
        rollout_batch(_dmp(), dt=0.01)
        assert blas_thread_counts() == before


def test_learning_runs_single_threaded_and_restores_the_setting() -> None:
    seen: list[set[int]] = []

    def cost(traj: object) -> np.ndarray:
        seen.append(set(blas_thread_counts().values()))
        y = np.asarray(traj.y)  # type: ignore[attr-defined]
        return np.asarray(((y - 1.0) ** 2).sum(axis=(1, 2)))

    with threadpool_limits(limits=2, user_api="blas"):
        before = blas_thread_counts()
        learn(_dmp(), cost, PI2Settings(n_updates=3, n_rollouts=4, n_reuse=1, dt=0.05), rng=0)
        assert blas_thread_counts() == before
    assert seen and all(s == {1} for s in seen)


def test_scopes_nest_and_an_error_still_restores() -> None:
    with threadpool_limits(limits=2, user_api="blas"):
        before = blas_thread_counts()
        with pytest.raises(ZeroDivisionError), single_threaded_blas():
            with single_threaded_blas():
                assert set(blas_thread_counts().values()) == {1}
            assert set(blas_thread_counts().values()) == {1}  # the outer scope still holds
            _ = 1 / 0
        assert blas_thread_counts() == before


def test_concurrent_scopes_restore_the_setting_once_all_have_left() -> None:
    barrier = threading.Barrier(4)

    def work() -> None:
        with single_threaded_blas():
            barrier.wait()  # all four inside at once
            barrier.wait()

    with threadpool_limits(limits=2, user_api="blas"):
        before = blas_thread_counts()
        threads = [threading.Thread(target=work) for _ in range(4)]
        for th in threads:
            th.start()
        for th in threads:
            th.join()
        assert blas_thread_counts() == before


def test_parallel_map_calls_every_item_once_and_reraises() -> None:
    seen: list[int] = []
    lock = threading.Lock()

    def add(i: int) -> None:
        with lock:
            seen.append(i)

    parallel_map(add, range(50), workers=2)
    assert sorted(seen) == list(range(50))

    def boom(i: int) -> None:
        if i == 7:
            raise ValueError("block 7")

    with pytest.raises(ValueError, match="block 7"):
        parallel_map(boom, range(20), workers=2)


def test_parallel_map_runs_blocks_on_the_calling_thread_too() -> None:
    ran_on: dict[int, int] = {}
    both = threading.Barrier(2, timeout=30)

    def block(i: int) -> None:
        if i < 2:  # the first two blocks wait for each other: two threads must hold one each
            both.wait()
        ran_on[i] = threading.get_ident()

    parallel_map(block, range(10), workers=2)
    assert sorted(ran_on) == list(range(10))
    assert threading.get_ident() in {ran_on[0], ran_on[1]}
    assert ran_on[0] != ran_on[1]


def test_aeroprim_threads_caps_the_block_split_and_the_result_is_the_same(monkeypatch: pytest.MonkeyPatch) -> None:
    w = np.random.default_rng(3).normal(size=(3000, 2, 10))
    calls: list[int] = []
    real = threads.parallel_ranges

    def spy(fn, n, *, workers, min_size, grain):  # type: ignore[no-untyped-def]
        calls.append(workers)
        return real(fn, n, workers=workers, min_size=min_size, grain=grain)

    monkeypatch.setattr("aeroprim.primitives._rollout.parallel_ranges", spy)
    monkeypatch.setattr("aeroprim._threads.n_cores", lambda: 2)  # as on a 2-core machine, whatever this one is
    monkeypatch.setattr("aeroprim.primitives._rollout.n_cores", threads.n_cores)
    split = rollout_batch(_dmp(), weights=w, dt=0.001, derivatives=False).y  # large enough for the block split
    assert calls == [2]
    monkeypatch.undo()
    monkeypatch.setattr("aeroprim.primitives._rollout.parallel_ranges", spy)
    monkeypatch.setenv(threads.THREADS_ENV_VAR, "1")
    assert threads.n_cores() == 1
    one = rollout_batch(_dmp(), weights=w, dt=0.001, derivatives=False).y
    assert calls == [2, 1]  # capped at one thread: the product runs on the caller alone, no pool
    assert threads.last_block_stats.by_pool == 0
    np.testing.assert_array_equal(one, split)
    monkeypatch.setenv(threads.THREADS_ENV_VAR, "64")  # a cap above the cores leaves the cores
    assert threads.n_cores() == len(os.sched_getaffinity(0))


@pytest.mark.parametrize("bad", ["0", "-1", "two", "1.5"])
def test_a_bad_aeroprim_threads_is_refused_by_name(monkeypatch: pytest.MonkeyPatch, bad: str) -> None:
    from aeroprim import ValidationError
    from aeroprim._threads import THREADS_ENV_VAR, n_cores

    monkeypatch.setenv(THREADS_ENV_VAR, bad)
    with pytest.raises(ValidationError, match=r"\$AEROPRIM_THREADS: expected a positive whole number"):
        n_cores()


def _two_cpus() -> set[int]:
    mask = os.sched_getaffinity(0) if hasattr(os, "sched_getaffinity") else set()
    if len(mask) < 2 or current_cpu() is None:
        pytest.skip("needs two CPUs and sched_getcpu")
    return mask


def test_parallel_blocks_runs_the_caller_and_the_pool_on_disjoint_cpus_and_restores_their_masks() -> None:
    """While both threads have blocks to take, the calling thread may run only on its CPU and the pool thread only
    on the others; every item is done once, by one of them, and both threads' CPU masks are as before afterwards."""
    mask = _two_cpus()
    seen: dict[int, list[tuple[int, frozenset[int], int | None]]] = {}
    lock = threading.Lock()
    both = threading.Barrier(2, timeout=30)

    def block(i: int) -> None:
        with lock:
            seen.setdefault(i, []).append((threading.get_ident(), frozenset(os.sched_getaffinity(0)), current_cpu()))
        if i < 2:  # the first two items wait for each other: each thread holds one
            both.wait()

    stats = threads.parallel_blocks(block, range(40), workers=2)
    assert sorted(seen) == list(range(40)) and all(len(v) == 1 for v in seen.values())
    assert stats.apart and stats.by_caller + stats.by_pool == 40 and stats.by_caller >= 1 and stats.by_pool >= 1
    me = threading.get_ident()
    first = {t: (m, c) for i in (0, 1) for t, m, c in seen[i]}  # held at once: both threads still working
    assert len(first) == 2 and me in first
    (caller_mask, caller_cpu), (pool_mask, pool_cpu) = first[me], next(v for t, v in first.items() if t != me)
    assert len(caller_mask) == 1 and caller_cpu in caller_mask
    assert pool_mask == frozenset(mask) - caller_mask and pool_cpu in pool_mask
    for v in seen.values():  # later blocks: pinned as the first two, or (once the other is done) the whole mask
        for t, m, _ in v:
            assert m in ((caller_mask if t == me else pool_mask), frozenset(mask))
    assert os.sched_getaffinity(0) == mask
    assert threads._get_pool().submit(os.sched_getaffinity, 0).result() == mask


def test_parallel_blocks_runs_unpinned_where_the_mask_cannot_be_set(monkeypatch: pytest.MonkeyPatch) -> None:
    mask = _two_cpus()

    def refuse(pid: int, cpus: object) -> None:
        raise OSError("not permitted")

    monkeypatch.setattr(os, "sched_setaffinity", refuse)
    done: list[int] = []
    stats = threads.parallel_blocks(done.append, range(30), workers=2)
    assert sorted(done) == list(range(30)) and not stats.apart
    assert os.sched_getaffinity(0) == mask


def test_parallel_blocks_reraises_a_blocks_error_and_restores_the_mask() -> None:
    mask = os.sched_getaffinity(0)

    def boom(i: int) -> None:
        if i == 7:
            raise ValueError("block 7")

    with pytest.raises(ValueError, match="block 7"):
        threads.parallel_blocks(boom, range(20), workers=2)
    assert os.sched_getaffinity(0) == mask
    assert threads._get_pool().submit(os.sched_getaffinity, 0).result() == mask


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
@pytest.mark.parametrize(("n_roll", "derivatives", "dt"), [(1501, False, 0.001), (499, True, 0.001),
                                                            (20000, False, 0.02)])
def test_a_rollout_is_the_same_on_one_thread_and_split_over_two(monkeypatch: pytest.MonkeyPatch, dtype: type,
                                                                n_roll: int, derivatives: bool, dt: float) -> None:
    """Split by rows (many time steps) or by columns (few), over two threads on disjoint CPUs, the rollouts are
    those of one thread bit for bit, and the caller's BLAS setting and CPU mask are unchanged."""
    w = np.random.default_rng(4).normal(size=(n_roll, 2, 10))
    monkeypatch.setattr(threads, "n_cores", lambda: 1)
    monkeypatch.setattr("aeroprim.primitives._rollout.n_cores", lambda: 1)
    one = rollout_batch(_dmp(), weights=w, dt=dt, derivatives=derivatives, dtype=dtype)
    monkeypatch.setattr(threads, "n_cores", lambda: 2)
    monkeypatch.setattr("aeroprim.primitives._rollout.n_cores", lambda: 2)
    mask = os.sched_getaffinity(0)
    with threadpool_limits(limits=2, user_api="blas"):
        before = blas_thread_counts()
        for _ in range(3):  # the split follows the threads' speeds: it may differ from call to call
            threads.last_block_stats = threads.BlockStats()
            split = rollout_batch(_dmp(), weights=w, dt=dt, derivatives=derivatives, dtype=dtype)
            assert blas_thread_counts() == before
            assert os.sched_getaffinity(0) == mask
            assert threads.last_block_stats.by_caller + threads.last_block_stats.by_pool >= 2  # it was split
            for a, b in ((split.y, one.y), (split.yd, one.yd), (split.ydd, one.ydd)):
                assert (a is None) == (b is None)
                if a is not None:
                    assert a.dtype == dtype
                    np.testing.assert_array_equal(a, b)


@settings(max_examples=25, deadline=None)
@given(cuts=st.lists(st.integers(1, 200), min_size=1, max_size=8), dtype=st.sampled_from([np.float64, np.float32]),
       derivatives=st.booleans())
def test_any_row_split_the_threads_may_make_gives_the_same_bits(cuts: list[int], dtype: type,
                                                                derivatives: bool) -> None:
    """However the row ranges fall (any ranges on the grain the scheduler keeps to, as threads of any speed
    would take them), a large rollout is bit for bit the one-thread product (sgemm's rows differ between any
    two splits, so float32 runs in fixed tiles; dgemm's do not on even boundaries)."""
    from aeroprim.primitives import _rollout

    w = np.random.default_rng(5).normal(size=(1200, 2, 10))
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(threads, "n_cores", lambda: 1)
        mp.setattr(_rollout, "n_cores", lambda: 1)
        one = rollout_batch(_dmp(), weights=w, dt=0.001, derivatives=derivatives, dtype=dtype)

        def ranges(fn, n, *, workers, min_size, grain):  # type: ignore[no-untyped-def]
            bounds = sorted({min(n, c * grain) for c in itertools.accumulate(cuts)} | {0, n})
            for r0, r1 in itertools.pairwise(bounds):
                fn((r0, r1))
            return threads.BlockStats(by_caller=len(bounds) - 1)

        mp.setattr(_rollout, "n_cores", lambda: 2)
        mp.setattr(_rollout, "parallel_ranges", ranges)
        split = rollout_batch(_dmp(), weights=w, dt=0.001, derivatives=derivatives, dtype=dtype)
    np.testing.assert_array_equal(split.y, one.y)
    if derivatives:
        np.testing.assert_array_equal(split.ydd, one.ydd)


def test_parallel_ranges_covers_the_rows_once_on_both_threads_and_restores_the_masks() -> None:
    mask = _two_cpus()
    seen: list[tuple[int, int, int]] = []
    lock = threading.Lock()
    both = threading.Barrier(2, timeout=30)

    def block(rr: tuple[int, int]) -> None:
        with lock:
            seen.append((threading.get_ident(), *rr))
            first = len(seen) <= 2
        if first:  # the first two ranges wait for each other: each thread holds one
            both.wait()

    stats = threads.parallel_ranges(block, 5000, workers=2, min_size=64, grain=16)
    bounds = sorted((a, b) for _, a, b in seen)
    assert bounds[0][0] == 0 and bounds[-1][1] == 5000
    assert all(x[1] == y[0] for x, y in itertools.pairwise(bounds))
    assert all(b % 16 == 0 for _, b in bounds[:-1])
    assert len({t for t, _, _ in seen}) == 2 and stats.apart
    assert len(stats.trace) == len(seen) and {who for who, _, _ in stats.trace} == {0, 1}
    assert os.sched_getaffinity(0) == mask
    assert threads._get_pool().submit(os.sched_getaffinity, 0).result() == mask


def test_aeroprim_pin_threads_0_leaves_every_mask_alone(monkeypatch: pytest.MonkeyPatch) -> None:
    mask = _two_cpus()
    monkeypatch.setenv(threads.PIN_ENV_VAR, "0")
    seen: list[frozenset[int]] = []
    stats = threads.parallel_blocks(lambda i: seen.append(frozenset(os.sched_getaffinity(0))), range(30), workers=2)
    assert not stats.apart and len(seen) == 30 and set(seen) == {frozenset(mask)}
    monkeypatch.setenv(threads.PIN_ENV_VAR, "yes")
    from aeroprim import ValidationError

    with pytest.raises(ValidationError, match=r"\$AEROPRIM_PIN_THREADS: expected 0"):
        threads.parallel_blocks(seen.append, range(30), workers=2)


def test_a_thread_that_runs_out_of_blocks_gives_the_others_their_cpu_mask_back() -> None:
    """Once one thread has nothing left to take, the ones still working may run on any CPU of their mask again
    (so the kernel can move a thread stalled beside another process's spinner to the CPU that just went idle)."""
    mask = _two_cpus()
    both = threading.Barrier(2, timeout=30)
    seen: dict[int, tuple[frozenset[int], frozenset[int]]] = {}

    def block(i: int) -> None:
        pinned = frozenset(os.sched_getaffinity(0))  # before the other thread can be done
        both.wait()  # each thread holds one of the two blocks
        if i == 0:
            deadline = time.monotonic() + 10.0
            while os.sched_getaffinity(0) != mask and time.monotonic() < deadline:
                time.sleep(0.001)
            seen[i] = (pinned, frozenset(os.sched_getaffinity(0)))

    stats = threads.parallel_blocks(block, range(2), workers=2)
    assert stats.apart
    pinned, later = seen[0]
    assert len(pinned) < len(mask) and later == frozenset(mask)
    assert os.sched_getaffinity(0) == mask
    assert threads._get_pool().submit(os.sched_getaffinity, 0).result() == mask
