"""Which goals each point-stabilization preset reaches: the 7 x 7 x 4 grid of issue 15, from (0, 0, 0).

Goals: x, y in {-1.8, -1.2, ..., 1.8} m (within 0.9 of the 2 m bound), headings -pi, -pi/2, 0, pi/2.
A goal counts as reached when the closed loop ends within the preset's ``goal_tolerance`` (0.01, Euclidean
over x, y, beta) before its ``max_time`` (20 s). Also prints the wall time of the whole grid per preset.
``python -m benchmarks mpc_presets`` runs the 3 x 3 x 4 part of the grid (x, y in {-1.8, 0, 1.8}); ``--full``
the whole grid.
"""

from __future__ import annotations

import math
import time

import numpy as np

from aeroprim._errors import SolverError
from aeroprim.control.mpc import STABILIZE_PRESETS, MPCSettings, stabilize
from benchmarks._record import record
from benchmarks._timing import fmt_time, full

_XS = np.linspace(-1.8, 1.8, 7)
_HEADINGS = -math.pi + 2 * math.pi * np.arange(4) / 4
GRID = [(float(x), float(y), float(h)) for x in _XS for y in _XS for h in _HEADINGS]
#: The default (``make bench``): the grid's corners and centre, x, y in {-1.8, 1.8} and (0, 0), all 4 headings.
SMALL_GRID = [g for g in GRID if (abs(g[0]) == 1.8 and abs(g[1]) == 1.8) or (g[0] == 0.0 and g[1] == 0.0)]


def reach_rate(settings: MPCSettings, grid: list[tuple[float, float, float]] | None = None,
               ) -> tuple[int, list[tuple[tuple[float, float, float], str]], float]:
    """Goals reached, the misses with their final error (or solver status), and the wall time in s."""
    reached, misses = 0, []
    t0 = time.perf_counter()
    for goal in GRID if grid is None else grid:
        try:
            run = stabilize((0.0, 0.0, 0.0), goal, settings)
        except SolverError as exc:
            misses.append((goal, f"solver: {exc.status}"))
            continue
        if run.reached:
            reached += 1
        else:
            misses.append((goal, f"error {run.final_error:.3g}"))
    return reached, misses, time.perf_counter() - t0


def main() -> None:
    grid = GRID if full() else SMALL_GRID
    print("goals: " + ("the 7 x 7 x 4 grid" if full()
                       else "the 4 corners and the centre of the grid, 4 headings each (--full: 7 x 7 x 4)"))
    rows = {"MPCSettings() (RK4, ref. [43] weights)": MPCSettings(), **STABILIZE_PRESETS}
    print(f"{'setup':<40} {'reached':>9} {'grid time':>10}")
    for name, settings in rows.items():
        reached, misses, wall = reach_rate(settings, grid)
        print(f"{name:<40} {reached:>4}/{len(grid):<4} {fmt_time(wall):>10}")
        record(f"{len(grid)} goals", f"{name}: reached", reached, "goals")
        record(f"{len(grid)} goals", f"{name}: wall time of the grid", wall)
        for goal, why in misses[:5]:
            print(f"    missed ({goal[0]:+.1f}, {goal[1]:+.1f}, {goal[2]:+.3f}): {why}")
        if len(misses) > 5:
            print(f"    ... and {len(misses) - 5} more")


if __name__ == "__main__":
    main()
