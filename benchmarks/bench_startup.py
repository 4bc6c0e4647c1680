"""Start-up time of the ``aeroprim`` command: ``--help``, ``COMMAND --help`` and an argument error.

Each case runs the console script in a fresh interpreter (what a user waits for) and reports the median of
7 runs. The goal (issue 15): help under 0.3 s, an argument error under 0.5 s. Heavy libraries (numpy,
CasADi, SciPy, matplotlib) are imported only when a command runs; the last column says whether any of them
was imported. ``python -m benchmarks startup``.
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

_ROOT = Path(__file__).resolve().parent.parent
_CASES = [
    ["--help"],
    ["mpc", "stabilize", "--help"],
    ["imitate", "--help"],
    ["library", "show", "--help"],
    ["mpc", "stabilize", "--dt", "abc"],  # an argument error, refused by the parser
    ["rollout"],  # a missing argument
]
_HEAVY = ("numpy", "casadi", "scipy", "matplotlib", "cvxpy")
_PROBE = ("import sys, runpy; sys.argv = ['aeroprim', *sys.argv[1:]]\n"
          "try:\n    runpy.run_module('aeroprim', run_name='__main__')\nexcept SystemExit:\n    pass\n"
          f"print(sorted(m for m in {_HEAVY!r} if m in sys.modules), file=sys.stderr)")


def _time(args: list[str], repeat: int = 7) -> tuple[float, str]:
    env = {**os.environ, "PYTHONPATH": str(_ROOT / "src")}
    samples = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "aeroprim", *args], env=env, capture_output=True, check=False)
        samples.append(time.perf_counter() - t0)
    probe = subprocess.run([sys.executable, "-c", _PROBE, *args], env=env, capture_output=True, text=True,
                           check=False)
    heavy = probe.stderr.strip().splitlines()[-1] if probe.stderr.strip() else "?"
    return statistics.median(samples), heavy


def main() -> None:
    base, _ = _time(["--version"])
    print(f"{'command':<40} {'median':>8}  heavy modules imported")
    print(f"{'aeroprim --version':<40} {base:>7.3f}s")
    for args in _CASES:
        median, heavy = _time(args)
        print(f"{'aeroprim ' + ' '.join(args):<40} {median:>7.3f}s  {heavy}")


if __name__ == "__main__":
    main()
