"""The quadrotor's tube: a tracking-error radius measured in RotorPy (Monte-Carlo), and flights of a plan.

There is no analytic tube for RotorPy's Multirotor under SE3Control with Dryden gusts here, so the radius is
measured: :func:`calibrate_tube` flies a calibration maneuver built by the planner's own construction
(:func:`build_quad_maneuver` with its limits) along a fixed route with sharp turns and climbs, under
``flights`` draws of the stated uncertainty (initial position and velocity at corners of the box, Dryden gusts
of the stated spectrum, each with its own seed), and takes ``safety`` times the largest distance between the
flown and the commanded position, at any time, flight and draw. **This is not rigorous**: a gust stronger
than the draws met, or a maneuver harder than the calibration's, can leave the tube. Every certified plan's own
Monte-Carlo flights (:func:`fly_plan`, :func:`judge_flights`) measure whether that happened.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from aeroprim._checks import check_int, check_positive
from aeroprim.planning._quad_maneuver import QuadManeuver, build_quad_maneuver
from aeroprim.planning._quad_pieces import QuadPieceSource
from aeroprim.planning._world import World

__all__ = ["CALIBRATION_ROUTE", "QuadFlights", "QuadUncertainty", "TubeCalibration", "calibrate_tube",
           "calibration_maneuver", "fly_plan", "judge_flights", "start_offsets", "tube_radius"]

logger = logging.getLogger(__name__)
FloatArray = NDArray[np.float64]

#: Route of the calibration maneuver, relative to its start (m): straight runs, a climb and a descent, a right
#: angle and a turn back of about 150 degrees.
CALIBRATION_ROUTE = np.array([[0.0, 0.0, 0.0], [2.5, 0.0, 0.5], [2.5, 2.0, 1.0], [0.5, 1.0, 0.2]])


@dataclass(frozen=True)
class QuadUncertainty:
    """What the quadrotor's tube is measured under.

    Attributes
    ----------
    position : float
        Half-width of the initial position box in x, y and z (m).
    velocity : float
        Half-width of the initial velocity box (m/s).
    wind : str
        The wind, as :func:`aeroprim.sim.parse_wind` reads it (``none``, ``constant:VX,VY,VZ``,
        ``dryden:VX,VY,VZ,SX,SY,SZ[,ALTITUDE]``); Dryden gusts are drawn afresh for every flight.
    """

    position: float = 0.05
    velocity: float = 0.05
    wind: str = "dryden:0.5,0,0,0.3,0.3,0.1"

    def __post_init__(self) -> None:
        from aeroprim.sim import parse_wind

        for name in ("position", "velocity"):
            object.__setattr__(self, name, check_positive(getattr(self, name), name, allow_zero=True))
        parse_wind(self.wind)


def start_offsets(uncertainty: QuadUncertainty, n: int, rng: np.random.Generator) -> FloatArray:
    """``n`` initial offsets (position, velocity): the box's corners first (random order), then uniform draws.

    Parameters
    ----------
    uncertainty : QuadUncertainty
    n : int
    rng : Generator

    Returns
    -------
    ndarray, shape (n, 6)
        m, then m/s.
    """
    corners = np.array(np.meshgrid(*[[-1.0, 1.0]] * 6, indexing="ij")).reshape(6, -1).T
    unit = np.concatenate([rng.permutation(corners), rng.uniform(-1.0, 1.0, (max(0, n - 64), 6))])[:n]
    hw = np.array([uncertainty.position] * 3 + [uncertainty.velocity] * 3)
    return np.asarray(unit * hw)


@dataclass(frozen=True, eq=False)
class QuadFlights:
    """RotorPy flights of one maneuver.

    Attributes
    ----------
    t : ndarray, shape (n,)
        s (RotorPy's step); flights that stopped early are padded with their last sample.
    position : ndarray, shape (B, n, 3)
        Flown (m).
    reference : ndarray, shape (n, 3) or (B, n, 3)
        Commanded (the maneuver, then its end at rest); one for all flights, or each flight's own.
    exit_status : tuple of str
        RotorPy's, per flight.
    offsets : ndarray, shape (B, 6)
    seconds : float
        Wall-clock time of the flights.
    """

    t: FloatArray
    position: FloatArray
    reference: FloatArray
    exit_status: tuple[str, ...]
    offsets: FloatArray
    seconds: float

    @property
    def error(self) -> FloatArray:
        """Distance between flown and commanded position (m), shape (B, n)."""
        return np.asarray(np.linalg.norm(self.position - self.reference, axis=-1))


def fly_plan(maneuver: QuadManeuver, uncertainty: QuadUncertainty, n: int, *, params: str = "crazyflie",
             rng: np.random.Generator | int | None = 0, settle: float = 3.0, backend: str = "auto",
             workers: int | None = None) -> QuadFlights:
    """Fly ``maneuver`` in RotorPy ``n`` times under draws of ``uncertainty`` (initial corners first), all at once
    (:func:`aeroprim.sim.fly_positions`).

    Parameters
    ----------
    maneuver : QuadManeuver
    uncertainty : QuadUncertainty
    n : int
    params : str
        RotorPy vehicle (``crazyflie`` or ``px4-sih``).
    rng : Generator, int or None
        Seeds the offsets and every flight's gusts.
    settle : float
        Flight time after the maneuver's end (s).
    backend : {"auto", "numpy", "torch", "pool"}
        :func:`aeroprim.sim.fly_positions`'s: ``auto`` is ``numpy``, RotorPy's equations batched over the draws.
    workers : int, optional
        Processes of the ``pool`` backend.

    Returns
    -------
    QuadFlights
    """
    from aeroprim.sim import FlightJob, fly_positions, parse_wind

    n = check_int(n, "n", minimum=1)
    gen = np.random.default_rng(rng)
    offsets = start_offsets(uncertainty, n, gen)
    seeds = gen.integers(0, 2**31 - 1, n)
    wind = parse_wind(uncertainty.wind)
    t0 = time.perf_counter()
    traj = maneuver.trajectory()
    t_final = maneuver.duration + settle
    jobs = [FlightJob(traj, t_final, maneuver.duration, wind=wind, seed=int(seeds[i]), start_offset=offsets[i])
            for i in range(n)]
    flown = fly_positions(jobs, params, dt=maneuver.dt, backend=backend, workers=workers)
    m = flown.t.size
    t = maneuver.dt * np.arange(m, dtype=np.float64)
    ref = traj.table(t)["x"]  # traj.update(tk)["x"] at every tk, at once
    return QuadFlights(t=t, position=flown.position, reference=ref, exit_status=flown.exit_status,
                       offsets=offsets, seconds=time.perf_counter() - t0)


@dataclass(frozen=True, eq=False)
class TubeCalibration:
    """The quadrotor tube's radius and how it was measured.

    Attributes
    ----------
    radius : float
        ``safety * max_error`` (m): the tube is the ball of this radius around the commanded position.
    max_error : float
        Largest flown-minus-commanded distance of the calibration flights (m).
    safety : float
    flights : QuadFlights
    maneuver : QuadManeuver
        The calibration maneuver.
    uncertainty : QuadUncertainty
    rigorous : bool
        Always False (a Monte-Carlo measurement).
    origin : {"measured", "cache"}
        Flown just now, or read from the on-disk cache (:mod:`aeroprim.planning._quad_cache`).
    cache_file : str or None
        The cache file it was read from or written to.
    """

    radius: float
    max_error: float
    safety: float
    flights: QuadFlights
    maneuver: QuadManeuver
    uncertainty: QuadUncertainty
    rigorous: bool = False
    origin: str = "measured"
    cache_file: str | None = None


def calibration_maneuver(source: QuadPieceSource, *, overlap: float = 0.6, speed_limit: float = 1.0,
                         accel_limit: float = 1.5) -> QuadManeuver:
    """The maneuver the calibration flies: the planner's construction along :data:`CALIBRATION_ROUTE`."""
    start, _, _ = source.frame()
    return build_quad_maneuver(source, start[:3] + CALIBRATION_ROUTE, overlap=overlap, speed_limit=speed_limit,
                               accel_limit=accel_limit)


def tube_radius(max_error: float, safety: float, uncertainty: QuadUncertainty) -> float:
    """``max(safety * max_error, sqrt(3) * position half-width)`` (m): the initial box's corner is a floor."""
    floor = float(np.sqrt(3.0)) * uncertainty.position  # the initial box's corner, whatever the flights did
    return max(check_positive(safety, "safety") * float(max_error), floor)


def calibrate_tube(source: QuadPieceSource, uncertainty: QuadUncertainty, *, flights: int = 4,
                   safety: float = 1.25, overlap: float = 0.6, speed_limit: float = 1.0, accel_limit: float = 1.5,
                   params: str = "crazyflie", rng: np.random.Generator | int | None = 0) -> TubeCalibration:
    """Measure the tube radius in RotorPy; see the module docstring.

    Parameters
    ----------
    source : QuadPieceSource
    uncertainty : QuadUncertainty
    flights : int
        Calibration flights (each about 20 s of flight, with 3 s to settle).
    safety : float
        Factor (>= 1) on the largest error.
    overlap, speed_limit, accel_limit : float
        The planner's maneuver construction (:func:`build_quad_maneuver`).
    params : str
    rng : Generator, int or None

    Returns
    -------
    TubeCalibration
    """
    safety = check_positive(safety, "safety")
    maneuver = calibration_maneuver(source, overlap=overlap, speed_limit=speed_limit, accel_limit=accel_limit)
    flown = fly_plan(maneuver, uncertainty, flights, params=params, rng=rng)
    worst = float(np.max(flown.error))
    radius = tube_radius(worst, safety, uncertainty)
    logger.info("quadrotor tube: %d RotorPy flights of %.1f s in %.1f s, max error %.3g m, radius %.3g m",
                flights, maneuver.duration, flown.seconds, worst, radius)
    return TubeCalibration(radius=radius, max_error=worst, safety=safety, flights=flown, maneuver=maneuver,
                           uncertainty=uncertainty)


def judge_flights(world: World, flights: QuadFlights, radius: float, goal: FloatArray,
                  goal_tolerance: float = 0.3) -> dict[str, Any]:
    """Whether RotorPy flights of a plan stayed in its tube, cleared every obstacle and reached the goal.

    Parameters
    ----------
    world : World
        3-D.
    flights : QuadFlights
    radius : float
        The plan's tube radius (m).
    goal : ndarray, shape (3,)
    goal_tolerance : float
        A flight reached the goal when it ends within this distance (m).

    Returns
    -------
    dict
        ``flights``, ``flights_outside_tube``, ``flights_touching_obstacles``, ``flights_failed`` (RotorPy's
        exit status not complete or timeout), ``flights_reached_goal``, ``flown_clearance_min_m``,
        ``flown_error_max_m``.
    """
    pos = flights.position
    clear = np.minimum(world.signed_distance(pos), world.bounds_distance(pos))  # (B, n)
    err = flights.error
    reached = np.linalg.norm(pos[:, -1] - goal, axis=1) <= goal_tolerance
    failed = np.array([s not in ("complete", "timeout") for s in flights.exit_status])
    return {"flights": int(pos.shape[0]), "flights_outside_tube": int(np.sum(np.max(err, axis=1) > radius)),
            "flights_touching_obstacles": int(np.sum(np.min(clear, axis=1) <= 0.0)),
            "flights_failed": int(np.sum(failed)), "flights_reached_goal": int(np.sum(reached & ~failed)),
            "flown_clearance_min_m": float(np.min(clear)), "flown_error_max_m": float(np.max(err))}
