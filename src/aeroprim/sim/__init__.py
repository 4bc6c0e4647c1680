"""Adapters to external simulators: a primitive as a RotorPy trajectory, RotorPy's flights back as results.

- :class:`PrimitiveTrajectory`: a DMP over (x, y, z[, yaw]) as RotorPy's flat outputs, exactly.
- :func:`fly` -> :class:`Flight`: RotorPy's ``Multirotor`` under its ``SE3Control`` along any trajectory,
  with wind (:func:`parse_wind`: constant, or seeded Dryden turbulence :class:`DrydenWind`).
- :func:`maneuver_feasibility`: a primitive's flat outputs mapped to thrust, rotors, tilt and rates, checked
  against the vehicle's limits.
"""

from __future__ import annotations

from aeroprim.sim._feasibility import maneuver_feasibility, maneuver_flat_state
from aeroprim.sim._flight import Flight, fly
from aeroprim.sim._trajectory import QUADROTOR_STATE_NAMES, PrimitiveTrajectory, position_yaw_indices
from aeroprim.sim._wind import DrydenWind, WindSpec, parse_wind

__all__ = [
    "QUADROTOR_STATE_NAMES",
    "DrydenWind",
    "Flight",
    "PrimitiveTrajectory",
    "WindSpec",
    "fly",
    "maneuver_feasibility",
    "maneuver_flat_state",
    "parse_wind",
    "position_yaw_indices",
]
