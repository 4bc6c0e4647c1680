"""Row ranges handed to threads by their measured speed, so that the threads of a product end together.

:class:`RateGuided` splits ``[0, n)`` into contiguous ranges that threads take one at a time
(:func:`aeroprim._threads.parallel_ranges`). Each thread's speed (rows per second of wall time over the ranges
it has finished, time slices lost to other processes included) decides what it takes next:

- a thread whose speed is not known yet (its first range, or while the others' are unknown) takes
  ``1 / first`` of the rows still to do, at least ``min_size``; a thread still in its first range counts at
  the most it can do (its range's rows over the time since it began) once that is below the asking thread's
  speed;
- otherwise the threads would all end at one time ``T`` if each did ``speed x T`` of the rows still to do
  (the others' unfinished ranges counted): it takes ``1 / guided`` of its part (all of it by default: on a
  quiet machine two threads take five ranges in all), at least ``min_size``;
- a thread does not take another range (it is done) when even ``min_size`` rows would keep it busy past the
  time the others could finish all the rows left without it, so a thread that gets a fraction of its core
  leaves the last ranges to one that has a core of its own.

Measured 2026-12-22 on the 2-core VM (rollouts of 1000 steps, 50 bases, into ``out=``; main's fixed guided
blocks of 250, 188, 141, 128, 128 and 165 rows against these ranges, alternating, in ``flock``-ed slots):
quiet, float64, 14.21 -> 13.56 ms for 1,000 rollouts and 131.1 -> 122.9 ms for 10,000 (the fixed blocks left
one thread idle for 1.5 ms and 16 ms at the end; float32 unchanged). With a spinner in another session the
thread beside it runs its rows at half speed (median; a tenth of its ranges at a quarter of it or less), in
bursts of the kernel's 4-ms ticks: a range it began at full speed can stall for 8-35 ms whatever its size, so
no split does better there (20.9 vs 20.6 ms for 1,000 rollouts, 185.5 vs 188.7 ms for 10,000: within the
rounds' spread). A range of 64 rows costs 0.18 ms more CPU than the same rows inside a larger one (BLAS packs
the parameter columns again for each range), 0.8 % of the product per extra range.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass
class _Thread:
    """One thread's record: rows and wall seconds of its finished ranges; its current range."""

    rows: int = 0
    busy: float = 0.0
    start: float | None = None  # when its current range began (None: between ranges)
    size: int = 0  # rows of its current range
    done: bool = False

    def speed(self) -> float | None:
        return self.rows / self.busy if self.rows and self.busy > 0.0 else None

    def bound(self, now: float, mine: float) -> float | None:
        """Its speed; before it has finished a range, at most its current range's rows over the time since it
        began, when that is below ``mine`` (else None: not known)."""
        speed = self.speed()
        if speed is not None or self.start is None or now <= self.start:
            return speed
        ceiling = self.size / (now - self.start)
        return ceiling if ceiling < mine else None

    def backlog(self, now: float) -> float:
        """Rows of its current range not yet done, by its speed (0 between ranges)."""
        speed = self.speed()
        if self.start is None or speed is None:
            return 0.0
        return max(0.0, self.size - speed * (now - self.start))


class RateGuided:
    """Contiguous ranges of ``[0, n)`` for ``workers`` threads, sized by each thread's measured speed.

    Not thread-safe: the caller serialises :meth:`take` and :meth:`finish` (one lock).

    Parameters
    ----------
    n : int
        Rows to hand out.
    workers : int
        Threads, numbered ``0 .. workers - 1``.
    min_size : int
        Rows per range at least (the last range may be smaller).
    grain : int
        Every range but the last starts and ends at a multiple of ``grain`` rows.
    first : float
        A thread whose speed (or whose peers' speed) is unknown takes ``1 / first`` of the rows still to do.
    guided : float
        A thread takes ``1 / guided`` of the rows that would keep it busy until all threads end together.
    """

    def __init__(
        self, n: int, workers: int, *, min_size: int, grain: int = 1, first: float = 8.0, guided: float = 1.0
    ) -> None:
        self.n, self.next = n, 0
        self.grain = max(1, grain)
        self.min_size = -(-max(1, min_size) // self.grain) * self.grain
        self.first, self.guided = first, guided
        self.threads = [_Thread() for _ in range(workers)]

    def take(self, who: int, now: float) -> tuple[int, int] | None:
        """The next range ``[r0, r1)`` for thread ``who`` at time ``now`` (s), or None: it is done."""
        me = self.threads[who]
        left = self.n - self.next
        if me.done or left <= 0:
            me.done = True
            return None
        others = [t for i, t in enumerate(self.threads) if i != who and not t.done]
        smallest = min(self.min_size, left)
        mine = me.speed()
        speeds = [None if mine is None else t.bound(now, mine) for t in others]
        if not others:
            size = left
        elif mine is None or any(s is None for s in speeds):
            size = int(-(-left // self.first))
        else:
            theirs = sum(s for s in speeds if s is not None)
            work = left + sum(t.backlog(now) for t in others)
            if smallest / mine >= work / theirs:  # the others finish everything sooner without me
                me.done = True
                return None
            size = int(mine * work / (theirs + mine) / self.guided)
        size = min(left, -(-max(smallest, size) // self.grain) * self.grain)
        r0 = self.next
        self.next += size
        me.start, me.size = now, size
        return r0, r0 + size

    def finish(self, who: int, now: float) -> None:
        """Thread ``who`` finished its current range at time ``now`` (s)."""
        me = self.threads[who]
        if me.start is not None:
            me.rows += me.size
            me.busy += now - me.start
            me.start, me.size = None, 0
