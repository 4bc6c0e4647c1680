"""The quadrotor's certified-clearance planner: an OMPL route in 3-D, library pieces along it, the tube checked.

1. The tube radius ``r`` does not depend on the maneuver (:func:`calibrate_tube`: RotorPy flights under the
   stated uncertainty, measured once per planner: the warm library), so OMPL routes through the free space
   inflated by ``r + margin (+ route_slack)`` (:func:`global_route`). When the straight segment from start to
   goal keeps that inflation (densely checked), it is the route and OMPL is not called. No route: refused,
   naming the tightest passage (:func:`tightest_passage`).
2. The pieces are superposed along the route (:func:`build_quad_maneuver`, overlapping and rounding corners).
3. The tube, the ball of radius ``r`` around the commanded position, is checked against the world: its
   clearance is the least over the samples of ``min(sd, d_envelope) - r - s dt / 2`` (``s`` twice the largest
   commanded speed, a bound on the flown speed; the distance is 1-Lipschitz), the end at rest included. Below
   ``margin``: the maneuver without overlap (at rest at every vertex, on the route's segments) is tried. Still
   below: refused, naming where the tube comes closest.
"""

from __future__ import annotations

import logging
import math
import os
import time
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from aeroprim._checks import check_array, check_choice, check_int, check_positive, check_range, check_rng
from aeroprim._errors import ValidationError
from aeroprim._threads import single_threaded_blas
from aeroprim.planning._clearance import least_clearance
from aeroprim.planning._no_plan import NoPlanError
from aeroprim.planning._quad_cache import cached_calibration
from aeroprim.planning._quad_maneuver import STRETCHES, QuadManeuver, build_quad_maneuver, max_norm, piece_shift
from aeroprim.planning._quad_pieces import QuadPieceSource
from aeroprim.planning._quad_tube import QuadUncertainty, TubeCalibration, calibrate_tube
from aeroprim.planning._route import ROUTE_PLANNERS, Route
from aeroprim.planning._route_plan import plan_route
from aeroprim.planning._world import World

__all__ = ["QuadPlanSettings", "QuadrotorPlan", "QuadrotorPlanner"]

logger = logging.getLogger(__name__)
#: Slack (m) the route keeps at least: OMPL's route keeps its inflation only up to the distance grid's
#: resolution (:mod:`aeroprim.planning._route`).
_GRID_SLACK = 0.05
FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class QuadPlanSettings:
    """How the quadrotor planner plans and what it certifies.

    Attributes
    ----------
    margin : float
        Clearance (m) the whole tube keeps from every obstacle and the envelope's faces.
    uncertainty : QuadUncertainty
        Initial position and velocity box and the wind the tube is measured under.
    params : {"crazyflie", "px4-sih"}
        RotorPy vehicle.
    dt : float
        Step of the maneuver and of RotorPy (s).
    overlap : float
        Of the pieces (:func:`build_quad_maneuver`); 1 is tried when the overlapping maneuver is not certified.
    speed_limit, accel_limit : float
        Of the commanded maneuver (m/s, m/s^2); the calibration flies the same construction.
    route_slack : float
        Extra clearance (m) asked of the route first (room for rounded corners); dropped to 0.05 m (the
        distance grid's tolerance) when none keeps it.
    planner : {"rrtstar", "informed-rrtstar", "rrtconnect"}
    simplify : {"shortcut", "ompl"}
        How OMPL's path is shortened (:func:`aeroprim.planning.global_route`): ``"shortcut"`` (default) drops
        vertices on the free-space grid in well under a millisecond; ``"ompl"``, OMPL's path simplifier, takes
        20-50 ms in a forest for routes a few per cent shorter.
    iterations : int
        OMPL iterations.
    time_limit : float
        OMPL wall-clock cap (s).
    calibration_flights : int
        RotorPy flights that measure the tube radius.
    safety : float
        Factor on the largest calibration error.
    """

    margin: float = 0.1
    uncertainty: QuadUncertainty = field(default_factory=QuadUncertainty)
    params: str = "crazyflie"
    dt: float = 0.01
    overlap: float = 0.6
    speed_limit: float = 1.0
    accel_limit: float = 1.5
    route_slack: float = 0.15
    planner: str = "rrtconnect"
    simplify: str = "shortcut"
    iterations: int = 1500
    time_limit: float = 5.0
    calibration_flights: int = 4
    safety: float = 1.25

    def __post_init__(self) -> None:
        for name in ("margin", "route_slack"):
            object.__setattr__(self, name, check_positive(getattr(self, name), name, allow_zero=True))
        for name in ("dt", "speed_limit", "accel_limit", "time_limit", "safety"):
            object.__setattr__(self, name, check_positive(getattr(self, name), name))
        if not isinstance(self.uncertainty, QuadUncertainty):
            raise ValidationError(f"uncertainty: expected a QuadUncertainty, got {type(self.uncertainty).__name__}")
        check_choice(self.params, "params", ("crazyflie", "px4-sih"))
        check_range(self.overlap, "overlap", 0.0, 1.0)
        if self.overlap <= 0:
            raise ValidationError("overlap: expected a value in (0, 1]")
        check_choice(self.planner, "planner", ROUTE_PLANNERS)
        check_choice(self.simplify, "simplify", ("shortcut", "ompl"))
        check_int(self.iterations, "iterations", minimum=1)
        check_int(self.calibration_flights, "calibration_flights", minimum=1)


@dataclass(frozen=True, eq=False)
class QuadrotorPlan:
    """A certified quadrotor plan.

    Attributes
    ----------
    maneuver : QuadManeuver
        The commanded flat outputs and the library pieces they are made of.
    clearance : float
        Certified minimum clearance of the tube from every obstacle and the envelope (m), ``>= margin``.
    margin : float
    tube_radius : float
        Radius of the tube, a ball around the commanded position at every time (m); measured, not rigorous
        (:class:`TubeCalibration`).
    where : ndarray, shape (3,)
        Where the clearance is least; ``when`` (s) the time.
    when : float
    route : Route
    start, goal : ndarray, shape (3,)
    seconds : dict of str to float
        Planning time by stage (wall clock): ``calibration`` (0 once warm), ``route``, ``maneuver``, ``tube``,
        ``total``.
    calibration : TubeCalibration
    settings : QuadPlanSettings
    cpu_seconds : dict of str to float
        The same stages in this process's CPU time (on a busy machine the wall clock also counts the time other
        processes held the core).
    """

    maneuver: QuadManeuver
    clearance: float
    margin: float
    tube_radius: float
    where: FloatArray
    when: float
    route: Route
    start: FloatArray
    goal: FloatArray
    seconds: dict[str, float]
    calibration: TubeCalibration
    settings: QuadPlanSettings
    cpu_seconds: dict[str, float] = field(default_factory=dict)

    def inside(self, flights: Any) -> NDArray[np.bool_]:
        """Per flight (:class:`QuadFlights` of this plan), whether it stayed in the tube at every sample."""
        return np.asarray(np.max(flights.error, axis=1) <= self.tube_radius)

    def summary(self) -> dict[str, Any]:
        """JSON-ready numbers (SI units)."""
        m = self.maneuver
        return {
            "certified": True, "clearance_m": self.clearance, "margin_m": self.margin,
            "tube_radius_m": self.tube_radius, "tube_horizon_s": m.duration, "terminal_radius_m": self.tube_radius,
            "tube_rigorous": False,
            "tube_method": f"RotorPy Monte-Carlo: {self.settings.safety:g} x the largest error of "
                           f"{self.settings.calibration_flights} calibration flights",
            "tube_calibration_error_m": self.calibration.max_error,
            "tube_calibration": self.calibration.origin, "tube_cache_file": self.calibration.cache_file,
            "tightest_at_m": self.where.tolist(), "tightest_time_s": self.when, "duration_s": m.duration,
            "route_length_m": self.route.length, "route_waypoints": self.route.waypoints.tolist(),
            "route_planner": self.route.planner, "pieces": len(m.parts), "overlap": m.overlap,
            "stretch": m.stretch, "primitives": sorted({n for p in m.parts for n, a in zip(p.names, p.alpha,
                                                                                             strict=True) if a > 0}),
            "extrapolated_pieces": 0, "refine_updates": 0,
            "planning_seconds": dict(self.seconds), "wind_m_s": None, "wind": self.settings.uncertainty.wind,
            "vehicle": self.settings.params, "start": self.start.tolist(), "goal": self.goal.tolist(),
        }


def tube_clearance(world: World, maneuver: QuadManeuver, radius: float) -> tuple[float, int, int]:
    """``(clearance, k, obstacle)``: the tube's least clearance (m), at sample ``k``, from obstacle (-1: envelope)."""
    clear, k, obstacle = least_clearance(world, maneuver.y)
    speed = 2.0 * max_norm(maneuver.yd)
    return float(clear[k]) - radius - speed * maneuver.dt / 2, k, obstacle  # between samples too (1-Lipschitz)


class _Stages:
    """Wall-clock and CPU seconds of consecutive stages: :meth:`lap` adds the time since the last lap to a stage."""

    def __init__(self) -> None:
        self.wall: dict[str, float] = {}
        self.cpu: dict[str, float] = {}
        self._w0 = self._w = time.perf_counter()
        self._c0 = self._c = time.process_time()

    def lap(self, stage: str) -> None:
        w, c = time.perf_counter(), time.process_time()
        self.wall[stage] = self.wall.get(stage, 0.0) + (w - self._w)
        self.cpu[stage] = self.cpu.get(stage, 0.0) + (c - self._c)
        self._w, self._c = w, c

    def done(self) -> tuple[dict[str, float], dict[str, float]]:
        """``(wall, cpu)`` by stage, with ``total`` since the start."""
        self.wall["total"] = time.perf_counter() - self._w0
        self.cpu["total"] = time.process_time() - self._c0
        return self.wall, self.cpu


class QuadrotorPlanner:
    """Plans for RotorPy's quadrotor from one library, keeping its pieces and the tube's calibration (warm).

    Parameters
    ----------
    library : Library
        Open, with ``quadrotor`` primitives from one start whose goals surround it
        (:func:`store_planning_pieces`).
    settings : QuadPlanSettings, optional
    cache : bool or path
        Keep the tube's calibration on disk too (:func:`cached_calibration`): ``True`` in the default folder
        (``$AEROPRIM_CACHE`` or ``~/.cache/aeroprim``), a path in that folder; ``False`` (default): in memory
        only, measured once per planner.
    recalibrate : bool
        Fly the calibration once even if the disk cache has it (the file is replaced).
    """

    def __init__(self, library: Any, settings: QuadPlanSettings | None = None, *,
                 cache: bool | str | os.PathLike[str] = False, recalibrate: bool = False) -> None:
        self.settings = settings if settings is not None else QuadPlanSettings()
        if not isinstance(self.settings, QuadPlanSettings):
            raise ValidationError(f"settings: expected QuadPlanSettings, got {type(self.settings).__name__}")
        self.source = QuadPieceSource(library, dt=self.settings.dt)
        self.source.frame()
        self.cache = cache
        self._recalibrate = bool(recalibrate)
        self._calibrations: dict[tuple[Any, ...], TubeCalibration] = {}

    def warm(self) -> QuadrotorPlanner:
        """Make every later plan pay for planning only: OMPL imported, the tube's calibration and the pieces'
        rollouts at every temporal scaling of the ladder (:data:`STRETCHES`), cut into blocks for the overlap-add
        at the first two (:meth:`QuadPieceSource.banded`; 99 of 100 benchmark plans fly one of them). Returns
        ``self``.

        Runs on one BLAS thread (:func:`aeroprim._threads.single_threaded_blas`; the caller's setting comes
        back): the longest rollouts' products (stretch 10) ran on OpenBLAS's two threads, and its idle thread
        then spun for about 0.11 s, so the first plan after ``warm()`` was charged about 7 ms more CPU (and,
        with a busy core, wall time) than the others."""
        import ompl.base
        import ompl.geometric  # noqa: F401  (imported here, not in the first plan's route)

        with single_threaded_blas():
            self.calibration()
            for stretch in STRETCHES:
                self.source.by_order(stretch)
            s = self.settings
            for stretch in STRETCHES[:2]:  # the blocks of the stretches most plans fly (others when first used)
                for ov in {s.overlap, 1.0}:
                    self.source.banded(stretch, piece_shift(self.source, ov, stretch))
        return self

    def calibration(self, settings: QuadPlanSettings | None = None) -> TubeCalibration:
        """The tube's calibration for ``settings``: in memory after first use; before, from the disk cache when
        one is kept and holds it, else measured in RotorPy."""
        s = settings or self.settings
        key = (s.uncertainty, s.params, s.overlap, s.speed_limit, s.accel_limit, s.calibration_flights, s.safety)
        hit = self._calibrations.get(key)
        if hit is None:
            if self.cache is False:
                hit = calibrate_tube(self.source, s.uncertainty, flights=s.calibration_flights, safety=s.safety,
                                     overlap=s.overlap, speed_limit=s.speed_limit, accel_limit=s.accel_limit,
                                     params=s.params, rng=0)
            else:
                hit = cached_calibration(self.source, s.uncertainty, flights=s.calibration_flights,
                                         safety=s.safety, overlap=s.overlap, speed_limit=s.speed_limit,
                                         accel_limit=s.accel_limit, params=s.params, seed=0,
                                         folder=None if self.cache is True else self.cache,
                                         recalibrate=self._recalibrate)
            self._calibrations[key] = hit
        return hit

    def plan(self, world: World, start: ArrayLike, goal: ArrayLike, *, margin: float | None = None,
             rng: np.random.Generator | int | None = 0) -> QuadrotorPlan:
        """Plan from ``start`` to ``goal`` (both at rest) through ``world``; see the module docstring.

        Parameters
        ----------
        world : World
            3-D.
        start, goal : array_like, shape (3,)
            m.
        margin : float, optional
            Overrides the settings' margin.
        rng : Generator, int or None
            Seeds OMPL: same seed, same plan.

        Returns
        -------
        QuadrotorPlan

        Raises
        ------
        NoPlanError
            When no route keeps ``tube radius + margin`` or no maneuver's tube keeps ``margin``.

        Notes
        -----
        Not scoped to one BLAS thread as :meth:`warm` is: its products (the pieces' weights, a few dozen rows,
        times blocks of a few hundred columns) are far below the size OpenBLAS splits over threads (no other
        thread ran during 59 of 60 benchmark plans; the one that did followed ``warm()`` before it was
        scoped), and entering the scope costs up to 0.5 ms whenever a module was imported since the last
        time (threadpoolctl looks the libraries up again).
        """
        s = self.settings if margin is None else replace(self.settings, margin=margin)
        if not isinstance(world, World) or world.dims != 3:
            raise ValidationError(f"world: expected a 3-D World, got {world!r}")
        p0 = check_array(start, "start", shape=(3,))
        p1 = check_array(goal, "goal", shape=(3,))
        gen = check_rng(rng)
        clock = _Stages()
        cal = self.calibration(s)
        r = cal.radius
        clock.lap("calibration")
        slacks = (s.route_slack, _GRID_SLACK) if s.route_slack > _GRID_SLACK else (_GRID_SLACK,)
        route = plan_route(world, p0, p1, radius=r, margin=s.margin, slacks=slacks, planner=s.planner,
                           iterations=s.iterations, time_limit=s.time_limit, rng=gen, simplify=s.simplify)
        clock.lap("route")
        overlaps = (s.overlap, 1.0) if s.overlap < 1.0 else (1.0,)
        best: tuple[float, int, int, QuadManeuver] | None = None
        for ov in overlaps:
            try:
                m = build_quad_maneuver(self.source, route.waypoints, overlap=ov, speed_limit=s.speed_limit,
                                        accel_limit=s.accel_limit)
            except ValidationError as exc:
                raise NoPlanError(f"no certified plan: {exc} (tube radius {r:.2f} m)", clearance=math.nan,
                                  where=p0, tube_radius=r, margin=s.margin, stage="maneuver") from None
            clock.lap("maneuver")
            c, k, obstacle = tube_clearance(world, m, r)
            clock.lap("tube")
            if best is None or c > best[0]:
                best = (c, k, obstacle, m)
            if c >= s.margin:
                break
        assert best is not None
        seconds, cpu_seconds = clock.done()
        c, k, obstacle, m = best
        where_p = m.y[k].copy()
        if c < s.margin:
            what = "the envelope" if obstacle < 0 else world.obstacle_label(obstacle)
            raise NoPlanError(
                f"no certified plan: the tube's clearance is {c:.2f} m from {what} at "
                f"({', '.join(f'{v:.1f}' for v in where_p)}) (t = {m.t[k]:.1f} s), less than the margin "
                f"{s.margin:.2f} m; tube radius {r:.2f} m", clearance=c, where=where_p, tube_radius=r,
                margin=s.margin, stage="tube")
        logger.info("quadrotor plan: clearance %.3g m (margin %.3g), tube radius %.3g m, %.3g s", c, s.margin, r,
                    seconds["total"])
        return QuadrotorPlan(maneuver=m, clearance=c, margin=s.margin, tube_radius=r, where=where_p,
                             when=float(m.t[k]), route=route, start=p0, goal=p1, seconds=seconds, calibration=cal,
                             settings=s, cpu_seconds=cpu_seconds)
