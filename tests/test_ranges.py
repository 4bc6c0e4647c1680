"""Row ranges sized by each thread's speed: every row once, in order, on grain boundaries; no long tail."""

from __future__ import annotations

import heapq
import itertools

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aeroprim._ranges import RateGuided


def _simulate(n: int, speeds: list[float], delays: list[float], **kw: int) -> tuple[list[tuple[int, int, int]], float]:
    """Threads working at constant ``speeds`` (rows/s) from ``delays`` (s): the ranges (thread, r0, r1) in the
    order taken, and the time the last thread is done."""
    plan = RateGuided(n, len(speeds), **kw)
    events = [(d, i) for i, d in enumerate(delays)]
    heapq.heapify(events)
    taken: list[tuple[int, int, int]] = []
    busy: set[int] = set()
    end = 0.0
    while events:
        now, who = heapq.heappop(events)
        if who in busy:
            plan.finish(who, now)
            busy.discard(who)
        got = plan.take(who, now)
        if got is None:
            end = max(end, now)
            continue
        taken.append((who, *got))
        busy.add(who)
        heapq.heappush(events, (now + (got[1] - got[0]) / speeds[who], who))
    return taken, end


speed = st.floats(0.05, 1.0)


@settings(max_examples=300, deadline=None)
@given(
    n=st.integers(1, 20_000),
    speeds=st.lists(speed, min_size=1, max_size=4),
    delays=st.lists(st.floats(0.0, 0.5), min_size=4, max_size=4),
    min_size=st.integers(1, 300),
    grain=st.integers(1, 128),
)
def test_every_row_once_in_order_on_grain_boundaries(
    n: int, speeds: list[float], delays: list[float], min_size: int, grain: int
) -> None:
    taken, _ = _simulate(n, [1000.0 * s for s in speeds], delays[: len(speeds)], min_size=min_size, grain=grain)
    bounds = [(a, b) for _, a, b in taken]
    assert bounds[0][0] == 0 and bounds[-1][1] == n
    assert all(a[1] == b[0] for a, b in itertools.pairwise(bounds))  # contiguous, each row once
    assert all(b % grain == 0 for _, b in bounds[:-1])
    smallest = -(-min_size // grain) * grain
    assert all(b - a >= smallest for a, b in bounds[:-1])


@settings(max_examples=300, deadline=None)
@given(
    n=st.integers(200, 20_000),
    others=st.lists(st.floats(0.2, 1.0), min_size=1, max_size=3),
    min_size=st.integers(1, 200),
    grain=st.integers(1, 64),
)
def test_the_call_ends_by_the_even_split_plus_the_longest_first_range(
    n: int, others: list[float], min_size: int, grain: int
) -> None:
    """Threads at constant speeds (one at full speed, the others at 0.2-1 of it, as beside a process that holds
    their core) end no later than ``n / sum(speeds)`` (every thread busy to the end) plus the longest first range:
    once the speeds are known, no thread takes rows it would still be working on when the others are done."""
    speeds = [1000.0] + [1000.0 * s for s in others]
    taken, end = _simulate(n, speeds, [0.0] * len(speeds), min_size=min_size, grain=grain)
    first: dict[int, float] = {}
    for who, a, b in taken:
        first.setdefault(who, (b - a) / speeds[who])
    assert end <= n / sum(speeds) + max(first.values()) + 1e-9


@pytest.mark.parametrize("slow", [1 / 3, 1 / 5])
def test_a_thread_at_a_fraction_of_the_speed_leaves_the_tail_to_the_fast_one(slow: float) -> None:
    """1,000 rows, one thread at full speed, one at a third or a fifth of it (beside another process's spinner):
    the call takes at most 3 % more than the even split (every thread busy to the end); the fixed guided
    blocks of before (250, 188, 141, 128, 128, 165 rows, taken in turn) took 41 % and 13 % more."""
    taken, end = _simulate(1000, [1000.0, 1000.0 * slow], [0.0, 0.0], min_size=64, grain=16)
    assert end <= 1.03 * 1000 / (1000 + 1000 * slow)
    assert len(taken) <= 6


def test_on_equal_threads_the_rows_go_in_few_ranges() -> None:
    """Two threads at one speed: five ranges (each packs the parameter columns once), ending within 3 % of the
    even split (the fixed guided blocks of before: six, 8.6 %)."""
    taken, end = _simulate(1000, [1000.0, 1000.0], [0.0, 0.0], min_size=64, grain=16)
    assert len(taken) == 5 and end <= 1.03 * 0.5


def test_a_lone_thread_takes_all_that_is_left() -> None:
    plan = RateGuided(1000, 1, min_size=64, grain=16)
    assert plan.take(0, 0.0) == (0, 1000)
    plan.finish(0, 1.0)
    assert plan.take(0, 1.0) is None
