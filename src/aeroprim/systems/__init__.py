"""Vehicle models behind one protocol: ``f(x, u)``, Jacobians, input limits, names and units, simulation.

- :class:`System`: the protocol (abstract base) every model follows.
- :class:`Helicopter3DOF` (``"helicopter"``): the 3-DOF Quanser helicopter of eqs. 29-31.
- :class:`Unicycle2D` (``"uav2d"``): the 2D UAV of eq. 34.
- :func:`simulate`: fixed-step RK4 or adaptive ``solve_ivp`` with a policy or sampled inputs.
- :class:`Trajectories`: the one batched trajectory type (y, yd, ydd of named dimensions with units).
- :func:`rk4_step`: the package's one RK4 step (batched, exact stage times), used by every integrator.
- :func:`get_system`: models by name.
- :func:`check_feasibility` -> :class:`Feasibility`: a trajectory against a vehicle's limits.
- :class:`Quadrotor` with :func:`quadrotor_params` (Crazyflie 2.x, PX4 SIH quad-x, RotorPy's numbers);
  :func:`flat_state` (differential flatness: thrust, attitude, rates, rotors from (x, y, z, yaw) and
  derivatives up to snap) and :func:`quadrotor_feasibility` / :func:`flat_feasibility` against its limits.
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
from aeroprim.systems._quadrotor import Quadrotor, quaternion_to_matrix
from aeroprim.systems._quadrotor_flatness import FlatState, flat_state
from aeroprim.systems._quadrotor_limits import flat_feasibility, quadrotor_feasibility
from aeroprim.systems._quadrotor_params import QUADROTOR_PARAMS, QuadrotorLimits, QuadrotorParams, quadrotor_params
from aeroprim.systems._registry import SYSTEM_NAMES, get_system
from aeroprim.systems._rk4 import rk4_step
from aeroprim.systems._simulate import Policy, Trajectory, simulate
from aeroprim.systems._trajectories import Trajectories
from aeroprim.systems._unicycle import Unicycle2D, UnicycleParams

__all__ = [
    "FEASIBILITY_SYSTEMS",
    "QUADROTOR_PARAMS",
    "SYSTEM_NAMES",
    "Feasibility",
    "FlatState",
    "Helicopter3DOF",
    "HelicopterParams",
    "LimitCheck",
    "Policy",
    "Quadrotor",
    "QuadrotorLimits",
    "QuadrotorParams",
    "System",
    "Trajectories",
    "Trajectory",
    "Unicycle2D",
    "UnicycleParams",
    "check_feasibility",
    "flat_feasibility",
    "flat_state",
    "get_system",
    "limit_quantities",
    "quadrotor_feasibility",
    "quadrotor_params",
    "quaternion_to_matrix",
    "rk4_step",
    "simulate",
]
