"""A small ``uav2d`` library without MPC: seeded random primitives to a 3 x 3 grid of goals ahead of the origin."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from aeroprim.library import Library, open_library
from aeroprim.primitives import DMP, DMPParams

PARAMS = DMPParams(n_basis=8)
#: Goals x 0.5..1.5, y -0.5..0.5 (headings 0); durations differ (3 s + 0.37 s per index).
GOALS = [(x, y) for x in (0.5, 1.0, 1.5) for y in (-0.5, 0.0, 0.5)]


def grid_dmp(goal: tuple[float, float], seed: int) -> DMP:
    """A primitive from the origin to ``(goal, heading 0)`` with seeded random weights."""
    rng = np.random.default_rng(seed)
    g = np.array([goal[0], goal[1], 0.0])
    return DMP(weights=rng.normal(scale=30.0, size=(3, PARAMS.n_basis)), start=np.zeros(3), goal=g,
               duration=3.0 + 0.37 * seed, params=PARAMS, state_names=("x", "y", "beta"), units=("m", "m", "rad"))


def grid_library(path: Path) -> Library:
    """Open a new library at ``path`` holding :data:`GOALS`' primitives (the caller closes it)."""
    library = open_library(path)
    for i, g in enumerate(GOALS):
        library.add(f"p{i}", grid_dmp(g, i), system="uav2d")
    return library


def random_route(rng: np.random.Generator, n: int) -> np.ndarray:
    """A polyline of ``n`` segments turning by less than 17 degrees at each vertex."""
    heading, p = 0.0, np.zeros(2)
    pts = [p.copy()]
    for _ in range(n):
        p = p + rng.uniform(0.3, 3.0) * np.array([math.cos(heading), math.sin(heading)])
        pts.append(p.copy())
        heading += rng.uniform(-0.3, 0.3)
    return np.array(pts)
