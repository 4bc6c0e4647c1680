"""BLAS threads: aeroprim's calls run on one BLAS thread, and the caller's setting is unchanged afterwards."""

from __future__ import annotations

import threading

import numpy as np
import pytest
from threadpoolctl import threadpool_limits

from aeroprim._threads import blas_thread_counts, parallel_map, single_threaded_blas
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
    import os

    import aeroprim._threads as threads

    w = np.random.default_rng(3).normal(size=(3000, 2, 10))
    calls: list[int] = []
    real = threads.parallel_map

    def spy(fn, items, *, workers):  # type: ignore[no-untyped-def]
        calls.append(workers)
        return real(fn, items, workers=workers)

    monkeypatch.setattr("aeroprim.primitives._rollout.parallel_map", spy)
    monkeypatch.setattr("aeroprim._threads.n_cores", lambda: 2)  # as on a 2-core machine, whatever this one is
    monkeypatch.setattr("aeroprim.primitives._rollout.n_cores", threads.n_cores)
    split = rollout_batch(_dmp(), weights=w, dt=0.001, derivatives=False).y  # large enough for the block split
    assert calls == [2]
    monkeypatch.undo()
    monkeypatch.setattr("aeroprim.primitives._rollout.parallel_map", spy)
    monkeypatch.setenv(threads.THREADS_ENV_VAR, "1")
    assert threads.n_cores() == 1
    one = rollout_batch(_dmp(), weights=w, dt=0.001, derivatives=False).y
    assert calls == [2]  # capped at one thread: the product runs on the caller alone, no block split
    np.testing.assert_allclose(one, split, rtol=1e-12, atol=1e-12)
    monkeypatch.setenv(threads.THREADS_ENV_VAR, "64")  # a cap above the cores leaves the cores
    assert threads.n_cores() == len(os.sched_getaffinity(0))


@pytest.mark.parametrize("bad", ["0", "-1", "two", "1.5"])
def test_a_bad_aeroprim_threads_is_refused_by_name(monkeypatch: pytest.MonkeyPatch, bad: str) -> None:
    from aeroprim import ValidationError
    from aeroprim._threads import THREADS_ENV_VAR, n_cores

    monkeypatch.setenv(THREADS_ENV_VAR, bad)
    with pytest.raises(ValidationError, match=r"\$AEROPRIM_THREADS: expected a positive whole number"):
        n_cores()
