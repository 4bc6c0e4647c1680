"""Adapters to external simulators: a primitive as a RotorPy trajectory, RotorPy's flights back as results.

- :class:`PrimitiveTrajectory`: a DMP over (x, y, z[, yaw]) as RotorPy's flat outputs, exactly.
- :func:`fly` -> :class:`Flight`: RotorPy's ``Multirotor`` under its ``SE3Control`` along any trajectory,
  with wind (:func:`parse_wind`: constant, or seeded Dryden turbulence :class:`DrydenWind`).
- :func:`fly_many` -> list of :class:`Flight`: many flights (:class:`FlightJob`) at once, RotorPy's equations
  batched over the drones in numpy (or RotorPy's own torch ``simulate_batch``, or a process pool).
- :func:`flown_errors`: every rollout of a batch (:class:`GridTrajectory`) flown, its tracking error on the
  grid (the flown-error term of :class:`aeroprim.learning.QuadrotorCost`).
- :func:`maneuver_feasibility`: a primitive's flat outputs mapped to thrust, rotors, tilt and rates, checked
  against the vehicle's limits.
- :func:`minsnap_primitives`, :func:`store_quadrotor_primitives`: a library of quadrotor maneuvers from
  RotorPy's minimum-snap planner, for synthesis over :data:`HULL_DIMS`.
- :class:`QuadrotorSynthesizer` -> :class:`LazyManeuver`: a new maneuver to a new goal in microseconds (the
  barycentric weights of the goal's simplex; ``update(t)`` evaluated only when asked, exactly).
"""

from __future__ import annotations

from aeroprim.sim._batched_flight import (
    FLIGHT_BACKENDS,
    FlightJob,
    FlownPositions,
    batched_backend_available,
    fly_many,
    fly_positions,
)
from aeroprim.sim._feasibility import maneuver_feasibility, maneuver_flat_state
from aeroprim.sim._flight import Flight, fly
from aeroprim.sim._grid_flight import GridTrajectory, flown_errors
from aeroprim.sim._lazy import LazyManeuver, flat_table, goal_change_scale
from aeroprim.sim._maneuvers import HULL_DIMS, minsnap_primitives, store_quadrotor_primitives
from aeroprim.sim._synthesizer import QuadrotorSynthesizer
from aeroprim.sim._trajectory import QUADROTOR_STATE_NAMES, PrimitiveTrajectory, position_yaw_indices
from aeroprim.sim._wind import DrydenWind, WindSpec, parse_wind

__all__ = [
    "FLIGHT_BACKENDS",
    "HULL_DIMS",
    "QUADROTOR_STATE_NAMES",
    "DrydenWind",
    "Flight",
    "FlightJob",
    "FlownPositions",
    "GridTrajectory",
    "LazyManeuver",
    "PrimitiveTrajectory",
    "QuadrotorSynthesizer",
    "WindSpec",
    "batched_backend_available",
    "flat_table",
    "flown_errors",
    "fly",
    "fly_many",
    "fly_positions",
    "goal_change_scale",
    "maneuver_feasibility",
    "maneuver_flat_state",
    "minsnap_primitives",
    "parse_wind",
    "position_yaw_indices",
    "store_quadrotor_primitives",
]
