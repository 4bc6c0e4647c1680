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
  the terminal weight ``q_terminal = (50, 50, 5)`` instead (``relax_terminal``);
- a demonstration a primitive can imitate from rest within the vehicle's limits: the input-rate weight
  ``r_delta = (20, 10)`` on ``u_k - u_{k-1}`` (from rest: ``u_{-1} = 0``) ramps the speed and turn rate up over
  about a second instead of jumping to their limits at t = 0, and the inputs stay within 95 % of the limits
  (:data:`DEMO_LIMIT_FRACTION`). Without them every imitated primitive was infeasible (measured on 10 goals, 30
  bases, fitted from rest: 0.75-0.82 m/s against 0.6, 1.04 rad/s against 0.785), because a DMP that starts at
  rest behind a demonstration already at full speed overshoots by a third to catch up; with them the fit from
  rest follows the demonstration to 1-10 mm in x, y (``aeroprim.primitives.fit_dmp(limits="uav2d")`` trims
  what remains). The 7 x 7 x 4 grid is still reached in full.

``"paper"`` is ref. [43] as published (M. W. Mehrez's MATLAB/CasADi code): Euler prediction and an Euler
plant, one step per sample, horizon 10, no terminal ingredients; it takes 35 samples from (0, 0, 0) to
(1.5, 1.5, 0) and ends at (1.5003, 1.4917, 0.0052).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import replace
from types import MappingProxyType
from typing import Any

from aeroprim._checks import check_choice
from aeroprim.control.mpc._settings import MPCSettings

__all__ = ["DEMO_LIMIT_FRACTION", "STABILIZE_PRESETS", "stabilize_preset"]

#: ``"default"`` flies within this fraction of the vehicle's speed and turn-rate limits (0.6 m/s, pi/4 rad/s):
#: headroom for the limit-constrained fit (``aeroprim.primitives.LIMIT_MARGIN``, 2 %) and PI^2.
DEMO_LIMIT_FRACTION = 0.95

#: Point-stabilization presets by name (see the module notes); ``"default"`` is what ``mpc stabilize`` uses.
STABILIZE_PRESETS: Mapping[str, MPCSettings] = MappingProxyType(
    {
        "default": MPCSettings(
            horizon=30,
            v_limits=(-DEMO_LIMIT_FRACTION * 0.6, DEMO_LIMIT_FRACTION * 0.6),
            w_limits=(-DEMO_LIMIT_FRACTION * math.pi / 4, DEMO_LIMIT_FRACTION * math.pi / 4),
            r_delta=(20.0, 10.0),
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
