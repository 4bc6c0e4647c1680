"""Run every ``benchmarks/bench_*.py`` module's ``main()`` in one process, one after the other.

``python -m benchmarks`` runs them all; ``python -m benchmarks dmp mpc`` runs ``bench_dmp`` and
``bench_mpc`` only. The machine's own figures (write bandwidth, product rates: :mod:`benchmarks._machine`) are
measured first, and again at the end so that a change of load during the run shows. Each module prints its own
table of medians and ratios.
"""

from __future__ import annotations

import importlib
import pkgutil
import sys
from pathlib import Path


def main(argv: list[str]) -> int:
    here = Path(__file__).resolve().parent
    names = sorted(m.name for m in pkgutil.iter_modules([str(here)]) if m.name.startswith("bench_"))
    wanted = {f"bench_{a}" for a in argv}
    if wanted:
        unknown = wanted - set(names)
        if unknown:
            print(f"unknown benchmark(s): {', '.join(sorted(unknown))}; have {', '.join(names)}")
            return 2
        names = [n for n in names if n in wanted]
    from benchmarks import _machine

    print("=== machine (before) ===", flush=True)
    _machine.report()
    for name in names:
        print(f"\n=== {name} ===", flush=True)
        importlib.import_module(f"benchmarks.{name}").main()
    print("\n=== machine (after) ===", flush=True)
    _machine.measure.cache_clear()
    _machine.report()
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
