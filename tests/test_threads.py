"""BLAS threads: aeroprim's calls run on one BLAS thread, and the caller's setting is unchanged afterwards."""

from __future__ import annotations

import threading
import time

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
    real = threads.parallel_blocks

    def spy(direct, private, items, *, workers, takeover):  # type: ignore[no-untyped-def]
        calls.append(workers)
        return real(direct, private, items, workers=workers, takeover=takeover)

    monkeypatch.setattr("aeroprim.primitives._rollout.parallel_blocks", spy)
    monkeypatch.setattr("aeroprim._threads.n_cores", lambda: 2)  # as on a 2-core machine, whatever this one is
    monkeypatch.setattr("aeroprim.primitives._rollout.n_cores", threads.n_cores)
    split = rollout_batch(_dmp(), weights=w, dt=0.001, derivatives=False).y  # large enough for the block split
    assert calls == [2]
    monkeypatch.undo()
    monkeypatch.setattr("aeroprim.primitives._rollout.parallel_blocks", spy)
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


def _blocks(n: int) -> tuple[np.ndarray, object, object]:
    """An output of n blocks and the two ways parallel_blocks writes block i: value i, straight or via a copy."""
    out = np.full(n, -1.0)

    def direct(i: int) -> None:
        assert out[i] == -1.0, f"block {i} written twice"
        out[i] = i

    def private(i: int):  # type: ignore[no-untyped-def]
        def copy() -> None:
            assert out[i] == -1.0, f"block {i} written twice"
            out[i] = i

        return copy

    return out, direct, private


@pytest.mark.parametrize("takeover", [False, True])
def test_parallel_blocks_writes_every_block_once(takeover: bool) -> None:
    from aeroprim._threads import parallel_blocks

    out, direct, private = _blocks(200)
    stats = parallel_blocks(direct, private, range(200), workers=2, takeover=takeover)  # type: ignore[arg-type]
    assert np.array_equal(out, np.arange(200.0))
    assert stats.takeover is takeover
    assert stats.by_caller + stats.by_pool == 200
    assert stats.taken_over <= stats.by_caller


def test_a_stopped_pool_thread_is_taken_over_and_its_late_result_dropped() -> None:
    """A pool thread that the scheduler stops mid-block (here: until released) does not hold the call up, and
    when it resumes it writes nothing into the output; the block is the caller's."""
    from aeroprim._threads import parallel_blocks

    out, direct, _ = _blocks(20)
    started, release, resumed, copied = threading.Event(), threading.Event(), threading.Event(), []

    def caller_block(i: int) -> None:
        assert started.wait(30)  # the pool thread holds a block before the caller writes any
        direct(i)

    def stalled(i: int):  # type: ignore[no-untyped-def]
        started.set()
        release.wait(30)  # every pool block stalls until the call has returned

        def copy() -> None:
            copied.append(i)
            out[i] = np.nan

        resumed.set()
        return copy

    stats = parallel_blocks(caller_block, stalled, range(20), workers=2, takeover=True)  # type: ignore[arg-type]
    assert np.array_equal(out, np.arange(20.0))  # complete before any pool block finished
    assert stats.late and stats.taken_over == 1 and stats.by_pool == 0 and stats.by_caller == 20
    release.set()
    assert resumed.wait(30)
    time.sleep(0.05)  # the pool thread tries to claim its block, loses and goes
    assert copied == [] and np.array_equal(out, np.arange(20.0))


@pytest.mark.parametrize("caller_had_its_core", [True, False])
def test_a_late_pool_thread_turns_takeover_on_for_a_while(monkeypatch: pytest.MonkeyPatch,
                                                          caller_had_its_core: bool) -> None:
    """Takeover comes on after a late pool thread only when the calling thread ran freely meanwhile (here the
    caller's share of CPU is waived or made unreachable, so the test does not depend on this machine's load)."""
    import aeroprim._threads as threads

    monkeypatch.setattr(threads, "_last_late", -float("inf"))
    monkeypatch.setattr(threads, "_FREE_SHARE", 0.0 if caller_had_its_core else 1.01)
    assert not threads.takeover_active()
    out, direct, _ = _blocks(4)
    started = threading.Event()

    def slow_direct(i: int) -> None:
        if threading.current_thread() is threading.main_thread():
            assert started.wait(30)  # the pool thread holds a block before the caller writes any
        else:
            started.set()
            time.sleep(0.05)  # a pool thread 50 ms late: far beyond the caller's patience
        direct(i)

    stats = threads.parallel_blocks(slow_direct, lambda i: lambda: None, range(4), workers=2, takeover=None)
    assert not stats.takeover and stats.late  # without takeover the caller had to wait for it
    assert np.array_equal(out, np.arange(4.0))
    assert threads.takeover_active() is caller_had_its_core
    monkeypatch.setattr(threads, "_TAKEOVER_MEMORY", 0.0)
    assert not threads.takeover_active()


def test_parallel_blocks_reraises_a_blocks_error() -> None:
    from aeroprim._threads import parallel_blocks

    def boom(i: int) -> None:
        if i == 7:
            raise ValueError("block 7")

    def boom_private(i: int):  # type: ignore[no-untyped-def]
        boom(i)
        return lambda: None

    for takeover in (False, True):
        with pytest.raises(ValueError, match="block 7"):
            parallel_blocks(boom, boom_private, range(20), workers=2, takeover=takeover)


@pytest.mark.parametrize("takeover", [False, True])
@pytest.mark.parametrize(("n_roll", "derivatives"), [(1501, False), (499, True)])
def test_a_rollout_is_the_same_with_and_without_takeover(monkeypatch: pytest.MonkeyPatch, takeover: bool,
                                                         n_roll: int, derivatives: bool) -> None:
    """Whatever the block split and whoever writes a block (directly, or copied from a pool thread's memory), the
    rollouts are those of one product, and the caller's BLAS setting is unchanged."""
    import aeroprim._threads as threads

    w = np.random.default_rng(4).normal(size=(n_roll, 2, 10))
    monkeypatch.setattr(threads, "n_cores", lambda: 1)
    monkeypatch.setattr("aeroprim.primitives._rollout.n_cores", lambda: 1)
    one = rollout_batch(_dmp(), weights=w, dt=0.001, derivatives=derivatives)  # one product on the caller
    monkeypatch.setattr(threads, "n_cores", lambda: 2)
    monkeypatch.setattr("aeroprim.primitives._rollout.n_cores", lambda: 2)
    monkeypatch.setattr("aeroprim.primitives._rollout.takeover_active", lambda: takeover)
    with threadpool_limits(limits=2, user_api="blas"):
        before = blas_thread_counts()
        split = rollout_batch(_dmp(), weights=w, dt=0.001, derivatives=derivatives)
        assert blas_thread_counts() == before
    assert threads.last_block_stats.takeover is takeover
    assert threads.last_block_stats.by_caller + threads.last_block_stats.by_pool >= (16 if takeover else 8)
    for a, b in ((split.y, one.y), (split.yd, one.yd), (split.ydd, one.ydd)):
        assert (a is None) == (b is None)
        if a is not None:
            np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12 * np.abs(b).max())
