"""Planning through clutter: worlds, signed distance, the certified-clearance planner, OMPL for global routes.

- :class:`World` of :class:`Box` and :class:`Cylinder` obstacles (2-D: rectangles and discs) with a batched
  :meth:`World.signed_distance`; :func:`load_world` reads RotorPy's world JSON and the aeroprim world file,
  :func:`random_forest` draws seeded forests like RotorPy's.
- :func:`global_route` -> :class:`Route`: OMPL (RRT*, Informed RRT*, RRT-Connect) on the inflated free space.
"""

from __future__ import annotations

from aeroprim.planning._route import ROUTE_PLANNERS, Route, global_route
from aeroprim.planning._world import Box, Cylinder, World
from aeroprim.planning._world_io import (
    WORLD_FORMAT,
    load_world,
    random_forest,
    save_world,
    world_from_dict,
    world_to_dict,
)

__all__ = [
    "ROUTE_PLANNERS",
    "WORLD_FORMAT",
    "Box",
    "Cylinder",
    "Route",
    "World",
    "global_route",
    "load_world",
    "random_forest",
    "save_world",
    "world_from_dict",
    "world_to_dict",
]
