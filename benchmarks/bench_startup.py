"""Start-up time of the ``aeroprim`` command: ``--help``, ``COMMAND --help``, an argument error, and two commands
that do work: ``imitate`` a small CSV demonstration (401 samples, 2-D) into an ``.npz`` and ``rollout`` it to a
new goal, whose time is mostly importing NumPy and SciPy (``scipy.signal`` for the rollouts).

Each case runs the console script in a fresh interpreter (what a user waits for) and reports the median of
7 runs, wall time and CPU time (user + system: what the wall time is on an idle machine; on a shared one the
wall time grows with the load). The goal (issue 15): help under 0.3 s, an argument error under 0.5 s.
Heavy libraries (numpy, CasADi, SciPy, matplotlib) are imported only when a command runs; the last column
says whether any of them was imported. ``python -m benchmarks startup``.
"""

from __future__ import annotations

import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from benchmarks._record import record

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


def _cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def _time(args: list[str], repeat: int = 7) -> tuple[float, float, str]:
    env = {**os.environ, "PYTHONPATH": str(_ROOT / "src")}
    samples, cpu = [], []
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), _cpu()
        subprocess.run([sys.executable, "-m", "aeroprim", *args], env=env, capture_output=True, check=False)
        samples.append(time.perf_counter() - t0)
        cpu.append(_cpu() - c0)
    probe = subprocess.run([sys.executable, "-c", _PROBE, *args], env=env, capture_output=True, text=True,
                           check=False)
    heavy = probe.stderr.strip().splitlines()[-1] if probe.stderr.strip() else "?"
    return statistics.median(samples), statistics.median(cpu), heavy


def _write_demo(path: Path) -> None:
    """A smooth 2-D demonstration (2 s, 401 samples) as CSV: a minimum-jerk ramp, one axis with a bump."""
    import numpy as np

    t = np.linspace(0.0, 2.0, 401)
    s = t / 2.0
    ramp = s**3 * (10 - 15 * s + 6 * s**2)
    y = np.stack([1.5 * ramp, 1.5 * ramp + 0.3 * np.sin(np.pi * s)], axis=1)
    np.savetxt(path, np.column_stack([t, y]), delimiter=",", header="t,x[m],y[m]", comments="")


def main() -> None:
    print(f"{'command':<38} {'wall':>7} {'CPU':>7}  heavy modules imported")
    with tempfile.TemporaryDirectory(prefix="bench-startup-") as tmp:
        demo, prim = Path(tmp) / "demo.csv", Path(tmp) / "demo.npz"
        _write_demo(demo)
        work = [["imitate", str(demo), "--out", str(prim)], ["rollout", str(prim), "--goal", "2,2"]]
        for args in [["--version"], *_CASES, *work]:
            wall, cpu, heavy = _time(args)
            label = "aeroprim " + " ".join(Path(a).name if a.startswith(tmp) else a for a in args)
            print(f"{label:<38} {wall:>6.3f}s {cpu:>6.3f}s  {heavy}")
            record("wall", label, wall)
            record("CPU", label, cpu)


if __name__ == "__main__":
    main()
