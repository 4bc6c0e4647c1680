"""The certified-clearance planner: an OMPL route, library pieces along it, the closed loop's tube checked.

1. The tube radius does not depend on the maneuver (:mod:`aeroprim.planning._iol_tube`), so its largest value
   ``r`` is known first; OMPL routes through the free space inflated by ``r + margin (+ route_slack)``
   (:func:`global_route`). No route: refused, naming the tightest passage of the widest path
   (:func:`tightest_passage`).
2. Corners sharper than ``max_turn`` are cut where the cut keeps the inflation (:func:`round_corners`), then
   pieces synthesized from the library are stitched along the route (:func:`build_maneuver`; no optimization,
   no MPC: the library's primitives are combined).
3. The nominal closed loop is flown and its tube's clearance measured (:func:`assess`). When the nominal flight
   saturates an input before the end (the tube's horizon ends there), the same pieces are slowed (exact temporal
   scaling, to 0.6 and 0.35 of the speed limit) and assessed again. When none is certified and the horizon
   ended near the start (in the first quarter of the maneuver: from a slow start, a first piece that brakes the
   UAV makes the turn-rate bound, ~ 1 / speed, reach its limit), the pieces are built again with the first one
   aimed as far along the route's first segment as the library reaches (:func:`build_maneuver`'s ``lead``),
   at the speed limit and slower, and the best tube is kept.
4. Below ``margin``: further OMPL routes asked to keep more clearance (``retry_slacks``, 0.2 m then 0.3 m), each
   through steps 2-3, until a tube keeps the margin; the best tube is kept. Optionally (``refine_updates``,
   default 0, within ``refine_time_limit``) a few sampling updates of the pieces' weights on a cost with a
   clearance term (:func:`refine_offsets`), the best maneuver assessed again. Still below: refused, naming where
   the tube comes closest. Whichever way a maneuver was found, it counts only through its tube's clearance.

A :class:`Planner` keeps the library open, held as arrays, with its synthesized pieces, the rollout operators
of their durations, the tube's error bound and the worlds' distance grids cached, so replanning from the
current state (a moved goal, a new obstacle) reuses them; :meth:`Planner.warm` builds the query-independent
part before the first plan.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from aeroprim._checks import check_array, check_rng
from aeroprim._errors import NotCertifiedError, ShapeError, ValidationError
from aeroprim.analysis import ReachableTube
from aeroprim.planning._certify import NOMINAL_ALLOWANCE, Assessment, assess, warm_tube
from aeroprim.planning._flights import Flights
from aeroprim.planning._iol_tube import grid_error_radius
from aeroprim.planning._maneuver import Maneuver, PieceSource, build_maneuver
from aeroprim.planning._no_plan import NoPlanError
from aeroprim.planning._refine import refine_offsets
from aeroprim.planning._route import Route, global_route
from aeroprim.planning._route_plan import plan_route, straight_route
from aeroprim.planning._settings import PlanSettings
from aeroprim.planning._smooth import round_corners
from aeroprim.planning._world import World

__all__ = ["NoPlanError", "Plan", "Planner", "plan"]

logger = logging.getLogger(__name__)

FloatArray = NDArray[np.float64]


#: The pieces' speed and acceleration limits (m/s, m/s^2; :func:`build_maneuver`'s defaults) and the slower
#: versions tried, as fractions of the speed (the acceleration goes with its square), when the nominal flight
#: saturates an input before the maneuver's end (the tube ends there).
_SPEED, _ACCEL = 0.45, 0.3
_SLOWER = (0.6, 0.35)

#: When no maneuver of a route is certified and the best one's horizon ends in the first ``_EARLY`` of its
#: duration (the start's transient, not the final approach), the pieces are built again with the first one aimed
#: at the library's reach (:func:`build_maneuver`'s ``lead``), at the speed limit and slower.
_EARLY = 0.25


@dataclass(frozen=True, eq=False)
class Plan:
    """A certified plan.

    Attributes
    ----------
    maneuver : Maneuver
        The reference and the library pieces it is made of.
    tube : ReachableTube
        The closed loop's tube over ``(x, y)`` (centre: the nominal flight).
    clearance : float
        Certified minimum clearance of the tube from every obstacle and the envelope (m), ``>= margin``.
    margin : float
    tube_radius : float
        Largest Euclidean radius of the tube on its horizon (m).
    horizon : float
        Time (s) up to which the tube is the error bound; after it, a terminal ball of ``terminal_radius``.
    terminal_radius : float
    where : ndarray, shape (2,)
        Where the clearance is least; ``when`` (s) the time.
    when : float
    route : Route
        OMPL's route the pieces follow.
    nominal : Flights
    start : ndarray, shape (4,)
        ``(x, y, beta, v)``.
    goal : ndarray, shape (2,)
    seconds : dict of str to float
        Planning time by stage: ``route``, ``maneuver``, ``tube`` (of the first route), ``retry`` (the
        further routes, when the first one's tube came short), ``refine``, ``total``.
    refine_updates : int
        Sampling updates that were needed (0: the first maneuver was certified).
    settings : PlanSettings
    """

    maneuver: Maneuver
    tube: ReachableTube
    clearance: float
    margin: float
    tube_radius: float
    horizon: float
    terminal_radius: float
    where: FloatArray
    when: float
    route: Route
    nominal: Flights
    start: FloatArray
    goal: FloatArray
    seconds: dict[str, float]
    refine_updates: int
    settings: PlanSettings

    def summary(self) -> dict[str, Any]:
        """JSON-ready numbers (SI units)."""
        parts = self.maneuver.parts
        return {
            "certified": True, "clearance_m": self.clearance, "margin_m": self.margin,
            "tube_radius_m": self.tube_radius, "tube_horizon_s": self.horizon,
            "terminal_radius_m": self.terminal_radius, "tightest_at_m": self.where.tolist(),
            "tightest_time_s": self.when, "duration_s": self.maneuver.duration,
            "route_length_m": self.route.length, "route_waypoints": self.route.waypoints.tolist(),
            "pieces": len(parts), "extrapolated_pieces": sum(p.extrapolated for p in parts),
            "primitives": sorted({n for p in parts for n in p.names}),
            "refine_updates": self.refine_updates, "planning_seconds": dict(self.seconds),
            "wind_m_s": self.settings.uncertainty.wind, "start": self.start.tolist(), "goal": self.goal.tolist(),
        }


def _start_state(start: ArrayLike, settings: PlanSettings) -> FloatArray:
    s = check_array(start, "start", ndim=1)
    if s.size not in (2, 3, 4):
        raise ShapeError(f"start: expected (x, y), (x, y, beta) or (x, y, beta, v), got {s.size} values")
    beta = float(s[2]) if s.size > 2 else math.nan  # not given: along the route's first segment
    v = float(s[3]) if s.size > 3 else settings.start_speed
    return np.array([s[0], s[1], beta, v])


class Planner:
    """Plans for the 2-D UAV from one library, keeping what it synthesized (the warm library).

    Parameters
    ----------
    library : Library
        Open, with ``uav2d`` primitives from the origin, heading 0, whose goals span a stretch of the x axis.
    settings : PlanSettings, optional
    """

    def __init__(self, library: Any, settings: PlanSettings | None = None) -> None:
        self.settings = settings if settings is not None else PlanSettings()
        if not isinstance(self.settings, PlanSettings):
            raise ValidationError(f"settings: expected PlanSettings, got {type(self.settings).__name__}")
        self.source = PieceSource(library)
        self._radii: tuple[PlanSettings, dict[float, float]] = (self.settings, {})

    def warm(self, longest: float = 100.0) -> int:
        """Build what no query changes before the first plan: the rollout operators of every piece duration up
        to ``longest`` (s; :meth:`PieceSource.warm`; on the benchmark forests slowed pieces took up to about
        60 s, and an operator built during a plan cost about 3.5 ms), the table of pieces of the settings' step
        (:class:`aeroprim.planning._piece_table.PieceTable`), the tube's radius at the start speed and its error
        bound's grids for maneuvers up to 300 s (:func:`aeroprim.planning._certify.warm_tube`: else the first plan
        that needs each grid builds it, 17-77 ms), OMPL's import. Optional: a plan builds what it needs and keeps
        it. Returns the operators built."""
        import ompl.base
        import ompl.geometric  # noqa: F401  (imported once, not on the first route)

        self.tube_radius(self.settings.start_speed)
        warm_tube(self.settings)  # the tube's grids up to 300 s (else the first plan needing each: +17-77 ms)
        return self.source.warm(self.settings.dt, longest)

    def tube_radius(self, speed: float) -> float:
        """Largest Euclidean radius (m) of the tube for a start speed (the route's inflation less the margin);
        kept per speed (up to 256) while the settings are the same object."""
        s = self.settings
        if self._radii[0] is not s or len(self._radii[1]) > 256:  # (replanning from many speeds: a few kept)
            self._radii = (s, {})
        kept = self._radii[1].get(speed)
        if kept is None:
            pos, _ = grid_error_radius(s.dt, round(60.0 / s.dt), s.gains, s.uncertainty, speed)
            pos = pos + NOMINAL_ALLOWANCE
            kept = self._radii[1][speed] = float(np.max(np.hypot(pos[:, 0], pos[:, 1])))
        return kept

    def plan(self, world: World, start: ArrayLike, goal: ArrayLike, *, margin: float | None = None,
             rng: np.random.Generator | int | None = 0) -> Plan:
        """Plan from ``start`` to ``goal`` through ``world``; see the module docstring.

        Parameters
        ----------
        world : World
            2-D.
        start : array_like, shape (2,), (3,) or (4,)
            ``(x, y[, beta[, v]])``: the current state (without a heading: along the route's first segment;
            without a speed: ``start_speed``).
        goal : array_like, shape (2,) or (3,)
            ``(x, y[, beta])``; the heading is not a goal of the planner (the pieces end along the route).
        margin : float, optional
            Overrides the settings' margin.
        rng : Generator, int or None
            Seeds OMPL and the sampling updates: same seed, same plan.

        Returns
        -------
        Plan

        Raises
        ------
        NoPlanError
            When no route keeps ``tube radius + margin`` or no maneuver's tube keeps ``margin``.
        """
        s = self.settings if margin is None else replace(self.settings, margin=margin)
        if not isinstance(world, World) or world.dims != 2:
            raise ValidationError(f"world: expected a 2-D World, got {world!r}")
        x0 = _start_state(start, s)
        g = check_array(goal, "goal", ndim=1)
        if g.size not in (2, 3):
            raise ShapeError(f"goal: expected (x, y) or (x, y, beta), got {g.size} values")
        g = g[:2]
        gen = check_rng(rng)
        t_all = time.perf_counter()
        seconds: dict[str, float] = {}
        r = self.tube_radius(float(x0[3]))
        t0 = time.perf_counter()
        route = plan_route(world, x0[:2], g, radius=r, margin=s.margin,
                           slacks=(s.route_slack, 0.0) if s.route_slack > 0 else (0.0,), planner=s.planner,
                           iterations=s.iterations, time_limit=s.time_limit, rng=gen, simplify=s.simplify)
        seconds["route"] = time.perf_counter() - t0
        given = x0.copy()
        found: tuple[Assessment, Maneuver, Route, FloatArray] | None = None
        refusal: NoPlanError | None = None
        for extra in (None, *s.retry_slacks):
            t0 = time.perf_counter()
            if extra is not None:  # the tube came short: a second route, further from the obstacles
                if found is not None and found[0].clearance >= s.margin:
                    break
                try:
                    inflate = r + s.margin + extra
                    route = straight_route(world, x0[:2], g, inflate) or global_route(
                        world, x0[:2], g, inflate=inflate, planner=s.planner, iterations=s.iterations,
                        time_limit=s.time_limit, rng=gen, simplify=s.simplify)
                except NotCertifiedError as exc:
                    logger.info("retry route with slack %.3g m: %s", extra, exc)
                    seconds["retry"] = seconds.get("retry", 0.0) + time.perf_counter() - t0
                    continue
            try:
                got = self._fly_route(world, route, given, g, s, r, seconds if extra is None else None)
            except NoPlanError as exc:
                refusal = refusal or exc
                got = None
            if extra is not None:
                seconds["retry"] = seconds.get("retry", 0.0) + time.perf_counter() - t0
            if got is not None and (found is None or got[0].clearance > found[0].clearance):
                found = got
        if found is None:
            assert refusal is not None
            raise refusal
        best, maneuver, route, x0 = found
        v_start = x0[3] * np.array([math.cos(x0[2]), math.sin(x0[2])])
        used = 0
        t0 = time.perf_counter()
        if best.clearance < s.margin and s.refine_updates > 0:
            refined, used = refine_offsets(
                world, self.source, route.waypoints, v_start, maneuver, need=r + s.margin + 0.05,
                a_lim=0.5 * s.gains.a_max, updates=s.refine_updates, rollouts=s.refine_rollouts,
                noise=s.refine_noise, dt=s.dt, handover=s.handover, rng=gen, time_limit=s.refine_time_limit,
                speed_limit=maneuver.limits[0], accel_limit=maneuver.limits[1])
            if refined is not maneuver:
                second = assess(world, refined, x0, g, s)
                if second.clearance > best.clearance:
                    best, maneuver = second, refined
        seconds["refine"] = time.perf_counter() - t0
        seconds["total"] = time.perf_counter() - t_all
        radius = float(np.max(np.hypot(best.tube.radius[:, 0], best.tube.radius[:, 1])[best.tube.t <= best.horizon]))
        if best.clearance < s.margin:
            where = "the envelope" if best.obstacle < 0 else world.obstacle_label(best.obstacle)
            tried = 1 + sum(1 for _ in s.retry_slacks)
            tail = (f"tube radius {radius:.2f} m, {tried} route(s) and {used} sampling update(s) tried")
            if best.terminal:  # the horizon ended early: the terminal ball around the goal is what is short
                msg = (f"no certified plan: the tube's horizon ends at t = {best.horizon:.1f} s of the "
                       f"{maneuver.duration:.1f} s maneuver ({best.horizon_reason}); after it the tube is a ball "
                       f"of radius {best.terminal_radius:.2f} m around the goal, whose clearance from {where} is "
                       f"{best.clearance:.2f} m, less than the margin {s.margin:.2f} m; {tail}")
                if "turn rate" in best.horizon_reason:  # its bound grows like 1 / speed: slow flights end it early
                    msg += ("; the tube's turn-rate bound grows like 1 / speed, so a faster start speed (on the "
                            "command line the 4th field of --start x,y,heading,speed) may certify the plan")
            else:
                msg = (f"no certified plan: the tube's clearance is {best.clearance:.2f} m from {where} at "
                       f"({best.where[0]:.1f}, {best.where[1]:.1f}) (t = {best.when:.1f} s), less than the margin "
                       f"{s.margin:.2f} m; {tail}")
            raise NoPlanError(msg, clearance=best.clearance, where=best.where, tube_radius=radius, margin=s.margin,
                              stage="tube")
        logger.info("plan: clearance %.3g m (margin %.3g), tube radius %.3g m, %.3g s", best.clearance, s.margin,
                    radius, seconds["total"])
        return Plan(maneuver=maneuver, tube=best.tube, clearance=best.clearance, margin=s.margin,
                    tube_radius=radius, horizon=best.horizon, terminal_radius=best.terminal_radius,
                    where=best.where, when=best.when, route=route, nominal=best.nominal, start=x0, goal=g,
                    seconds=seconds, refine_updates=used, settings=s)

    def _fly_route(self, world: World, route: Route, given: FloatArray, g: FloatArray, s: PlanSettings, r: float,
                   seconds: dict[str, float] | None) -> tuple[Assessment, Maneuver, Route, FloatArray]:
        """Pieces along ``route`` (corners cut) and their tube: ``(assessment, maneuver, route, start)``, the
        best of the pieces at the speed limit and slower; NoPlanError if no maneuver can be built. Adds the
        stages' times to ``seconds`` (when given)."""
        waypoints = round_corners(world, route.waypoints, r + s.margin, max_turn=s.max_turn)
        if waypoints.shape != route.waypoints.shape or not np.array_equal(waypoints, route.waypoints):
            logger.info("route: %d corners cut", waypoints.shape[0] - route.waypoints.shape[0])
            route = replace(route, waypoints=waypoints,
                            length=float(np.sum(np.linalg.norm(np.diff(waypoints, axis=0), axis=1))))
        x0 = given.copy()
        if math.isnan(x0[2]):
            d = route.waypoints[1] - route.waypoints[0]
            x0[2] = math.atan2(float(d[1]), float(d[0]))
        v_start = x0[3] * np.array([math.cos(x0[2]), math.sin(x0[2])])
        t0 = time.perf_counter()
        try:
            maneuver = build_maneuver(self.source, route.waypoints, v_start, dt=s.dt, handover=s.handover)
        except ValidationError as exc:  # e.g. a turn sharper than the pieces can fly
            raise NoPlanError(f"no certified plan: {exc} (tube radius {r:.2f} m)", clearance=math.nan,
                              where=route.waypoints[0], tube_radius=r, margin=s.margin, stage="maneuver") from None
        t1 = time.perf_counter()
        best, maneuver = self._slowed(world, route.waypoints, v_start, x0, g, s, maneuver)
        if best.clearance < s.margin and best.horizon < _EARLY * maneuver.duration:  # ended near the start
            try:
                led = build_maneuver(self.source, route.waypoints, v_start, dt=s.dt, handover=s.handover, lead=True)
            except ValidationError:
                led = None
            if led is not None:
                second, led = self._slowed(world, route.waypoints, v_start, x0, g, s, led)
                if second.clearance > best.clearance:
                    best, maneuver = second, led
        if seconds is not None:
            seconds["maneuver"] = t1 - t0
            seconds["tube"] = time.perf_counter() - t1
        return best, maneuver, route, x0

    def _slowed(self, world: World, waypoints: FloatArray, v_start: FloatArray, x0: FloatArray, g: FloatArray,
                s: PlanSettings, maneuver: Maneuver) -> tuple[Assessment, Maneuver]:
        """``maneuver``'s tube, and while the best one's is short of the margin and its horizon ends before its
        maneuver does (an input may saturate), the same pieces slower (:data:`_SLOWER`; first piece aimed as
        ``maneuver``'s): ``(assessment, maneuver)`` of the best clearance."""
        best: Assessment = assess(world, maneuver, x0, g, s)
        for slower in _SLOWER:
            if best.clearance >= s.margin or best.horizon >= maneuver.duration - 1e-9:
                break
            try:
                m2 = build_maneuver(self.source, waypoints, v_start, dt=s.dt, handover=s.handover,
                                    speed_limit=slower * _SPEED, accel_limit=slower**2 * _ACCEL, lead=maneuver.lead)
            except ValidationError:
                break
            second = assess(world, m2, x0, g, s)
            if second.clearance > best.clearance:
                best, maneuver = second, m2
        return best, maneuver


def plan(world: World, start: ArrayLike, goal: ArrayLike, *, library: Any, settings: PlanSettings | None = None,
         margin: float | None = None, rng: np.random.Generator | int | None = 0) -> Plan:
    """Plan once with a fresh :class:`Planner` (keep a Planner to replan with the library warm).

    Parameters
    ----------
    world : World
    start, goal : array_like
        See :meth:`Planner.plan`.
    library : Library
    settings : PlanSettings, optional
    margin : float, optional
    rng : Generator, int or None
    """
    return Planner(library, settings).plan(world, start, goal, margin=margin, rng=rng)
