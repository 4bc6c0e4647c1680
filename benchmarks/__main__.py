"""Run every ``benchmarks/bench_*.py`` module's ``main()`` in one process, one after the other.

``python -m benchmarks`` runs them all; ``python -m benchmarks dmp mpc`` runs ``bench_dmp`` and
``bench_mpc`` only. ``--full`` runs the long sizes (the 7 x 7 x 4 MPC preset grid, the 1,000-goal library build,
three reproduce runs) instead of the defaults that keep ``make bench`` to a few minutes on a quiet machine;
``--save FILE.json`` keeps every row (``python -m benchmarks.table FILE.json`` prints the README's table).
The machine's own figures (write bandwidth, product rates: :mod:`benchmarks._machine`) are
measured first, and again at the end so that a change of load during the run shows. Each module prints its own
table of medians and ratios.
"""

from __future__ import annotations

import importlib
import os
import pkgutil
import sys
import time
import traceback
from pathlib import Path

from benchmarks._timing import FULL_ENV, full


def main(argv: list[str]) -> int:
    save = None
    if "--save" in argv:
        i = argv.index("--save")
        if i + 1 >= len(argv):
            print("--save: expected a file name, e.g. --save out/bench.json")
            return 2
        save = Path(argv[i + 1])
        argv = argv[:i] + argv[i + 2:]
    if "--full" in argv:
        argv = [a for a in argv if a != "--full"]
        os.environ[FULL_ENV] = "1"
    here = Path(__file__).resolve().parent
    names = sorted(m.name for m in pkgutil.iter_modules([str(here)]) if m.name.startswith("bench_"))
    wanted = {f"bench_{a}" for a in argv}
    if wanted:
        unknown = wanted - set(names)
        if unknown:
            print(f"unknown benchmark(s): {', '.join(sorted(unknown))}; have {', '.join(names)}")
            return 2
        names = [n for n in names if n in wanted]
    from benchmarks import _machine, _record

    print(f"=== machine (before) === {'full sizes' if full() else 'default sizes (--full: the long ones)'}",
          flush=True)
    before = _machine.report()
    seconds: dict[str, float] = {}
    failed: list[str] = []
    for name in names:
        print(f"\n=== {name} ===", flush=True)
        _record.begin(name)
        t0 = time.perf_counter()
        try:
            importlib.import_module(f"benchmarks.{name}").main()
        except Exception:  # one broken module must not cost the others' rows: say so, go on, fail at the end
            traceback.print_exc()
            failed.append(name)
        seconds[name] = time.perf_counter() - t0
        print(f"({name}: {seconds[name]:.0f} s{', FAILED' if name in failed else ''})", flush=True)
    print("\n=== machine (after) ===", flush=True)
    _machine.measure.cache_clear()
    after = _machine.report()
    print(f"\nall benchmarks: {sum(seconds.values()) / 60:.1f} min", flush=True)
    if save is not None:
        _record.save(save, before, after, seconds)
        print(f"saved {len(_record.ROWS)} rows to {save} (python -m benchmarks.table {save} prints the table)")
    if failed:
        print(f"FAILED: {', '.join(failed)} (tracebacks above; their rows are missing)", flush=True)
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
