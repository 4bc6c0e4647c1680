"""Planning through clutter: worlds, signed distance, the certified-clearance planner, OMPL for global routes.

- :class:`World` of :class:`Box` and :class:`Cylinder` obstacles (2-D: rectangles and discs) with a batched
  :meth:`World.signed_distance`; :func:`load_world` reads RotorPy's world JSON and the aeroprim world file,
  :func:`random_forest` draws seeded forests like RotorPy's.
- :func:`plan` / :class:`Planner` -> :class:`Plan` (or :class:`NoPlanError`): library pieces along an OMPL route
  whose closed-loop tube (:class:`Uncertainty`: initial box and wind) keeps a margin; :class:`PlanSettings`.
- :func:`fly` / :func:`sample_conditions`: Monte-Carlo flights of a plan; :func:`tightest_passage`.
- :func:`global_route` -> :class:`Route`: OMPL (RRT*, Informed RRT*, RRT-Connect) on the inflated free space.
"""

from __future__ import annotations

from aeroprim.planning._bottleneck import Bottleneck, tightest_passage
from aeroprim.planning._flights import Flights, fly, sample_conditions
from aeroprim.planning._iol_tube import Uncertainty, error_radius
from aeroprim.planning._maneuver import Maneuver, ManeuverPart, PieceSource, build_maneuver
from aeroprim.planning._planner import NoPlanError, Plan, Planner, plan
from aeroprim.planning._quad_maneuver import QuadManeuver, QuadPiece, SampledTrajectory, build_quad_maneuver
from aeroprim.planning._quad_pieces import PLANNING_PIECES_START, QuadPieceSource, store_planning_pieces
from aeroprim.planning._quad_planner import QuadPlanSettings, QuadrotorPlan, QuadrotorPlanner
from aeroprim.planning._quad_tube import (
    QuadFlights,
    QuadUncertainty,
    TubeCalibration,
    calibrate_tube,
    fly_plan,
    judge_flights,
    start_offsets,
)
from aeroprim.planning._route import ROUTE_PLANNERS, Route, global_route
from aeroprim.planning._settings import PlanSettings
from aeroprim.planning._world import Box, Cylinder, World
from aeroprim.planning._world_io import (
    WORLD_FORMAT,
    load_world,
    random_forest,
    rotorpy_forest,
    save_world,
    world_from_dict,
    world_to_dict,
)

__all__ = [
    "PLANNING_PIECES_START",
    "ROUTE_PLANNERS",
    "WORLD_FORMAT",
    "Bottleneck",
    "Box",
    "Cylinder",
    "Flights",
    "Maneuver",
    "ManeuverPart",
    "NoPlanError",
    "PieceSource",
    "Plan",
    "PlanSettings",
    "Planner",
    "QuadFlights",
    "QuadManeuver",
    "QuadPiece",
    "QuadPieceSource",
    "QuadPlanSettings",
    "QuadUncertainty",
    "QuadrotorPlan",
    "QuadrotorPlanner",
    "Route",
    "SampledTrajectory",
    "TubeCalibration",
    "Uncertainty",
    "World",
    "build_maneuver",
    "build_quad_maneuver",
    "calibrate_tube",
    "error_radius",
    "fly",
    "fly_plan",
    "global_route",
    "judge_flights",
    "load_world",
    "plan",
    "random_forest",
    "rotorpy_forest",
    "sample_conditions",
    "save_world",
    "start_offsets",
    "store_planning_pieces",
    "tightest_passage",
    "world_from_dict",
    "world_to_dict",
]
