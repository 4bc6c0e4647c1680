"""A plan's route, or its refusal: the straight segment when it keeps the inflation, else OMPL, slack by slack.

Both planners (2-D and quadrotor) know their tube radius ``r`` before they route, so the route keeps
``r + margin + slack`` from every obstacle and the envelope's faces. The slacks are tried in order (room for
the maneuver's deviation from the polyline first, then less). For each, the straight segment from start to
goal is the route when it keeps the inflation (OMPL is not called): in 2-D every point of it, exactly
(:func:`aeroprim.planning._clearance.segment_keeps`), in 3-D its samples every ``resolution``; else
OMPL's route (:func:`global_route`). When no slack gives a route, the plan is refused with the tightest
passage any route must go through (:func:`tightest_passage`; in 3-D :func:`bounded_tightest_passage`, on at
most 200,000 grid nodes): ``no certified plan: tightest passage 0.31 m at (4.2, 5.0), tube radius 0.36 m (...)``.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from aeroprim._errors import NotCertifiedError
from aeroprim.planning._bottleneck import tightest_passage
from aeroprim.planning._clearance import _nearest, least_clearance, segment_clearance, segment_keeps
from aeroprim.planning._no_plan import NoPlanError
from aeroprim.planning._quad_passage import bounded_tightest_passage
from aeroprim.planning._route import Route, densify, global_route, segment_counts
from aeroprim.planning._world import World

__all__ = ["plan_route", "straight_route"]

logger = logging.getLogger(__name__)
FloatArray = NDArray[np.float64]


def straight_route(world: World, a: FloatArray, b: FloatArray, inflate: float,
                   resolution: float = 0.02) -> Route | None:
    """The segment ``a -> b`` as a :class:`Route` when it keeps ``inflate`` from the obstacles and the envelope's
    faces, else None.

    2-D: every point of it, exactly (:func:`segment_keeps`; its clearance :func:`segment_clearance`). 3-D: every
    sample (at most ``resolution`` apart); every 8th sample is looked at first: one below ``inflate`` refuses the
    segment at once (in a forest most segments are); else the least clearance of all samples is found exactly
    (:func:`least_clearance`)."""
    if world.dims == 2:
        if not segment_keeps(world, a, b, inflate):
            return None
        c = segment_clearance(world, a[None], b[None])
        return Route(waypoints=np.stack([a, b]), length=float(np.linalg.norm(b - a)), inflate=inflate, clearance=c,
                     planner="straight", iterations=0, seconds=0.0)
    d = b - a
    m = int(segment_counts(d[None], resolution)[0])
    few = np.empty((m // 8 + 1, a.size))  # densify's samples 0, 8, 16, ... (the same operations), not all m + 1
    few[0] = a
    few[1:] = a + d * (np.arange(8, m + 1, 8) / m)[:, None]
    near = float(np.minimum(few - world.low, world.high - few).min())  # World.bounds_distance's operations
    if near < inflate or (world.n_obstacles and float(_nearest(world, few)[0].min()) < inflate):
        return None
    pts = densify(np.stack([a, b]), resolution)
    clear, k, _ = least_clearance(world, pts, stride=8)
    c = float(clear[k])
    if c < inflate:
        return None
    return Route(waypoints=np.stack([a, b]), length=float(np.linalg.norm(b - a)), inflate=inflate, clearance=c,
                 planner="straight", iterations=0, seconds=0.0)


def plan_route(world: World, start: FloatArray, goal: FloatArray, *, radius: float, margin: float,
               slacks: Sequence[float], planner: str, iterations: int, time_limit: float,
               rng: np.random.Generator, simplify: str = "ompl") -> Route:
    """The route keeping ``radius + margin + slack`` for the first of ``slacks`` that has one; see the module.

    Parameters
    ----------
    world : World
    start, goal : ndarray, shape (dims,)
    radius : float
        The tube's radius (m).
    margin : float
        m.
    slacks : sequence of float
        Extra clearance (m) asked of the route, tried in order.
    planner, iterations, time_limit, simplify
        OMPL's (:func:`global_route`).
    rng : Generator
        Seeds OMPL.

    Returns
    -------
    Route

    Raises
    ------
    NoPlanError
        ``stage="route"``, naming the tightest passage, when no slack gives a route.
    """
    for slack in slacks:
        inflate = radius + margin + slack
        route = straight_route(world, start, goal, inflate)
        if route is not None:
            return route
        try:
            return global_route(world, start, goal, inflate=inflate, planner=planner, iterations=iterations,
                                time_limit=time_limit, rng=rng, simplify=simplify)
        except NotCertifiedError as exc:
            logger.info("route with slack %.3g m: %s", slack, exc)
    # 3-D: the bounded bisection (a forest's full grid graph has tens of millions of edges)
    b = bounded_tightest_passage(world, start, goal) if world.dims == 3 else tightest_passage(world, start, goal)
    need = 2.0 * (radius + margin)
    where = ", ".join(f"{v:.1f}" for v in b.where)
    raise NoPlanError(
        f"no certified plan: tightest passage {2 * b.clearance:.2f} m at ({where}), tube radius {radius:.2f} m "
        f"(a passage must be at least 2 x (tube radius + margin {margin:.2f} m) = {need:.2f} m wide)",
        clearance=b.clearance, where=b.where, tube_radius=radius, margin=margin, stage="route")
