"""A bounded background load: processes that keep cores busy, started and stopped by the benchmark itself.

Each load process spins in pure Python (one core each, no memory traffic to speak of) and ends by itself after
``max_seconds`` even if the benchmark dies without stopping it.
"""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Iterator
from contextlib import contextmanager

_SPIN = "import time\nend = time.monotonic() + {seconds}\nwhile time.monotonic() < end:\n    pass\n"


@contextmanager
def background_load(n_processes: int = 1, *, max_seconds: float = 120.0) -> Iterator[list[int]]:
    """Keep ``n_processes`` cores busy while the block runs; yields the load processes' ids."""
    procs = [subprocess.Popen([sys.executable, "-c", _SPIN.format(seconds=float(max_seconds))],
                              stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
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
