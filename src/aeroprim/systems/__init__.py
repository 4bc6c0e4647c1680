"""Vehicle models behind one protocol: ``f(x, u)``, Jacobians, input limits, names and units, simulation.

- :class:`System`: the protocol (abstract base) every model follows.
- :class:`Helicopter3DOF` (``"helicopter"``): the 3-DOF Quanser helicopter of eqs. 29-31.
- :class:`Unicycle2D` (``"uav2d"``): the 2D UAV of eq. 34.
- :func:`simulate`: fixed-step RK4 or adaptive ``solve_ivp`` with a policy or sampled inputs.
- :class:`Trajectories`: the one batched trajectory type (y, yd, ydd of named dimensions with units).
- :func:`rk4_step`: the package's one RK4 step (batched, exact stage times), used by every integrator.
- :func:`get_system`: models by name.
- :func:`check_feasibility` -> :class:`Feasibility`: a trajectory against a vehicle's limits.
"""

from __future__ import annotations

from aeroprim.systems._base import System
from aeroprim.systems._feasibility import (
    FEASIBILITY_SYSTEMS,
    Feasibility,
    LimitCheck,
    check_feasibility,
    limit_quantities,
)
from aeroprim.systems._helicopter import Helicopter3DOF, HelicopterParams
from aeroprim.systems._registry import SYSTEM_NAMES, get_system
from aeroprim.systems._rk4 import rk4_step
from aeroprim.systems._simulate import Policy, Trajectory, simulate
from aeroprim.systems._trajectories import Trajectories
from aeroprim.systems._unicycle import Unicycle2D, UnicycleParams

__all__ = [
    "FEASIBILITY_SYSTEMS",
    "SYSTEM_NAMES",
    "Feasibility",
    "Helicopter3DOF",
    "HelicopterParams",
    "LimitCheck",
    "Policy",
    "System",
    "Trajectories",
    "Trajectory",
    "Unicycle2D",
    "UnicycleParams",
    "check_feasibility",
    "get_system",
    "limit_quantities",
    "rk4_step",
    "simulate",
]
