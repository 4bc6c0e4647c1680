"""A bounded background load: processes that keep cores busy, started and stopped by the benchmark itself.

Each load process spins in pure Python (one core each, no memory traffic to speak of) and ends by itself after
``max_seconds`` even if the benchmark dies without stopping it.

By default each runs in a session of its own, as another program's process does (started from another terminal
or by a service). Linux's autogroup scheduler (``/proc/sys/kernel/sched_autogroup_enabled``) shares the CPU
between sessions first: a spinner left in the benchmark's own session takes its share from the benchmark's
threads instead (three threads of one group on two cores: a product that uses both cores then gets 4/3 of a
core-pair's work done at best, 1.5x slower whatever it does). ``same_session=True`` measures that case.
"""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Iterator
from contextlib import contextmanager

_SPIN = "import time\nend = time.monotonic() + {seconds}\nwhile time.monotonic() < end:\n    pass\n"


@contextmanager
def background_load(n_processes: int = 1, *, max_seconds: float = 120.0,
                    same_session: bool = False) -> Iterator[list[int]]:
    """Keep ``n_processes`` cores busy while the block runs; yields the load processes' ids."""
    procs = [subprocess.Popen([sys.executable, "-c", _SPIN.format(seconds=float(max_seconds))],
                              stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                              start_new_session=not same_session)
             for _ in range(n_processes)]
    try:
        yield [p.pid for p in procs]
    finally:
        for p in procs:
            p.terminate()
        for p in procs:
            try:
                p.wait(timeout=5)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
