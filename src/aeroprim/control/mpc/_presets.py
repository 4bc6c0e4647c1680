"""Named point-stabilization setups: the one the command line and library builds use, and the paper's.

``"default"`` reaches its goal from (0, 0, 0) for every goal of a 7 x 7 x 4 grid over the box (positions
within 0.9 of the 2 m bound, headings -pi, -pi/2, 0, pi/2): 196 of 196, where ref. [43]'s horizon and weights
without terminal ingredients reach 36 (``MPCSettings()``, RK4 prediction: the command line's former default)
and the ``"paper"`` preset 34 (``benchmarks/bench_mpc_presets.py`` measures all three). It keeps ref. [43]'s
sample time, limits and weights and adds the classical stabilizing terminal ingredient:

- a terminal constraint ``x_N = goal`` over a horizon of 30 samples (6 s). While the constrained problem
  is solvable, the optimal cost decreases from sample to sample, so the vehicle cannot stall short of the
  goal as the quadratic cost without terminal ingredients does (a nonholonomic vehicle needs a manoeuvre
  to remove a lateral offset, which a short horizon with ``Q`` alone does not pay for; Mueller and Worthmann,
  "Quadratic costs do not always work in MPC", Automatica 82, 2017);
- a cold start from a feasible turn-drive-turn path (:func:`turn_drive_turn`), which meets the constraint
  and moves the first solve off the saddle point of a vehicle at rest whose goal lies straight to its side;
- a sample whose constrained problem IPOPT cannot solve (a goal farther than 6 s of flight) is solved with
  the terminal weight ``q_terminal = (50, 50, 5)`` instead (``relax_terminal``).

``"paper"`` is ref. [43] as published (M. W. Mehrez's MATLAB/CasADi code): Euler prediction and an Euler
plant, one step per sample, horizon 10, no terminal ingredients; it takes 35 samples from (0, 0, 0) to
(1.5, 1.5, 0) and ends at (1.5003, 1.4917, 0.0052).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import replace
from types import MappingProxyType
from typing import Any

from aeroprim._checks import check_choice
from aeroprim.control.mpc._settings import MPCSettings

__all__ = ["STABILIZE_PRESETS", "stabilize_preset"]

#: Point-stabilization presets by name (see the module notes); ``"default"`` is what ``mpc stabilize`` uses.
STABILIZE_PRESETS: Mapping[str, MPCSettings] = MappingProxyType(
    {
        "default": MPCSettings(
            horizon=30,
            terminal_constraint=True,
            relax_terminal=True,
            q_terminal=(50.0, 50.0, 5.0),
            cold_start="path",
        ),
        "paper": MPCSettings(integrator="euler", plant_integrator="euler", plant_substeps=1),
    }
)


def stabilize_preset(name: str = "default", **overrides: Any) -> MPCSettings:
    """The named point-stabilization settings, with any field replaced by ``overrides``.

    Parameters
    ----------
    name : {"default", "paper"}
    **overrides
        :class:`MPCSettings` fields (validated as usual).

    Returns
    -------
    MPCSettings
    """
    base = STABILIZE_PRESETS[check_choice(name, "preset", tuple(STABILIZE_PRESETS))]
    return replace(base, **overrides) if overrides else base
