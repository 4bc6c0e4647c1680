"""Beyond the paper, in 3-D: a real PX4 hop and a synthesized maneuver flown by a Crazyflie in RotorPy.

The paper stops at a helicopter on a stand and a 2-D unicycle; these two scenarios are aeroprim's own (the
``reproduce`` report keeps them apart from the paper's figures):

- :func:`quadrotor_px4_hop` -> :class:`QuadrotorHopResult`: the hop a pilot flew in a real PX4 log
  (``vehicle_local_position`` and ``vehicle_attitude``, NED -> ENU), imitated by a 4-D primitive over
  (x, y, z, yaw), re-targeted to a new goal and flown by RotorPy's Crazyflie under its SE3Control in
  seeded Dryden turbulence.
- :func:`quadrotor_synthesized` -> :class:`QuadrotorSynthesisResult`: a library of 8 minimum-snap maneuvers
  (RotorPy's ``MinSnap``, imitated), a new maneuver synthesized to a goal inside their hull (convex weights, no
  new demonstration), flown in the same wind and without; RotorPy's own ``MinSnap`` to the same goal, same
  duration, is flown beside it.

Every number is measured on what RotorPy flew (:class:`aeroprim.sim.Flight`).
"""

from __future__ import annotations

import os
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from aeroprim._errors import ValidationError
from aeroprim.io import Demonstration, load_px4_quadrotor, minsnap_trajectory
from aeroprim.library import open_library, synthesize
from aeroprim.primitives import DMP, DMPParams, FitResult, FlatRollout, fit_dmp, retarget_smoothly
from aeroprim.sim import (
    HULL_DIMS,
    Flight,
    PrimitiveTrajectory,
    fly,
    maneuver_feasibility,
    minsnap_primitives,
    parse_wind,
    store_quadrotor_primitives,
)
from aeroprim.systems import Feasibility

__all__ = [
    "BEYOND_WIND",
    "PX4_HOP_LOG",
    "QuadrotorHopResult",
    "QuadrotorSynthesisResult",
    "find_px4_log",
    "flight_numbers",
    "quadrotor_px4_hop",
    "quadrotor_synthesized",
]

FloatArray = NDArray[np.float64]

#: The wind of both scenarios: Dryden turbulence, mean 1 m/s east, sigma (0.5, 0.5, 0.2) m/s, 2 m altitude.
BEYOND_WIND = "dryden:1,0,0,0.5,0.5,0.2"
#: The PX4 log with the hop (``../shared/data/px4`` beside the repository; never copied into it).
PX4_HOP_LOG = "sample_px4_events.ulg"
#: Seconds of the log holding the hop (climb from about 19 s, back down by about 26 s).
PX4_HOP_WINDOW = "18.5:27.5"
#: The re-targeted goal: the hop's start + 1 m east, + 1 m up, same yaw.
PX4_HOP_SHIFT = (1.0, 0.0, 1.0, 0.0)

#: Library of the synthesis scenario: from (0, 0, 1) m, yaw 0, to the 8 corners of a box, yaw 0.4 rad, in 3 s.
SYNTHESIS_START = (0.0, 0.0, 1.0, 0.0)
SYNTHESIS_CORNERS = tuple((x, y, z, 0.4) for x in (1.0, 2.0) for y in (-1.0, 1.0) for z in (0.5, 2.0))
SYNTHESIS_DURATION = 3.0
#: The new goal, inside the corners' hull: x, y, z (m), yaw (rad).
SYNTHESIS_GOAL = (1.2, 0.8, 1.8, 0.3)


def find_px4_log(path: str | Path | None = None) -> Path | None:
    """The PX4 log with the hop: ``path``, else ``$AEROPRIM_PX4_LOG``, else ``$AEROPRIM_PX4_DATA/``, else
    ``../shared/data/px4/`` beside the current folder or the source checkout; None if none of them is a file.

    Parameters
    ----------
    path : str or Path, optional
        An explicit log (returned when it is a file; a :class:`ValidationError` when it is not).
    """
    if path is not None:
        p = Path(path)
        if not p.is_file():
            raise ValidationError(f"px4_log: expected a PX4 ULog file, got {str(p)!r} (not a file)")
        return p
    candidates: list[Path] = []
    if os.environ.get("AEROPRIM_PX4_LOG"):
        candidates.append(Path(os.environ["AEROPRIM_PX4_LOG"]))
    if os.environ.get("AEROPRIM_PX4_DATA"):
        candidates.append(Path(os.environ["AEROPRIM_PX4_DATA"]) / PX4_HOP_LOG)
    candidates.append(Path.cwd() / ".." / "shared" / "data" / "px4" / PX4_HOP_LOG)
    candidates.append(Path(__file__).resolve().parents[3] / ".." / "shared" / "data" / "px4" / PX4_HOP_LOG)
    return next((c for c in candidates if c.is_file()), None)


@dataclass(frozen=True, eq=False)
class QuadrotorHopResult:
    """The PX4 hop, imitated, re-targeted and flown in RotorPy.

    Attributes
    ----------
    log : Path
    window : str
        Seconds of the log, ``"start:end"``.
    demo : Demonstration
        x, y, z, yaw in ENU (m, rad), shape (n, 4).
    fit : FitResult
        The 4-D primitive imitating it (error of the stored primitive rolled out on the demo's times).
    goal : ndarray, shape (4,)
        The re-targeted goal (the demo's start + :data:`PX4_HOP_SHIFT`).
    commanded : FlatRollout
        What was commanded: the re-targeted primitive's exact flat outputs on the flight's grid (re-targeted by
        :func:`~aeroprim.primitives.retarget_smoothly`: no step in the start's acceleration).
    feasibility : Feasibility
        Of the commanded flat outputs against the Crazyflie's limits.
    flight : Flight
        As RotorPy flew it, in :attr:`wind`.
    wind : str
    """

    log: Path
    window: str
    demo: Demonstration
    fit: FitResult
    goal: FloatArray
    commanded: FlatRollout
    feasibility: Feasibility
    flight: Flight
    wind: str


@dataclass(frozen=True, eq=False)
class QuadrotorSynthesisResult:
    """A maneuver synthesized from a minimum-snap library, flown in RotorPy beside RotorPy's own MinSnap.

    Attributes
    ----------
    library_goals : ndarray, shape (n_primitives, 4)
    library_paths : ndarray, shape (n_primitives, n, 3)
        Each library primitive's position, rolled out on the flight's grid (for the figure).
    names : tuple of str
        The primitives combined, by decreasing weight.
    alpha : ndarray, shape (n_used,)
        Their weights.
    goal : ndarray, shape (4,)
    dmp : DMP
        The synthesized primitive.
    commanded : FlatRollout
        The synthesized primitive's exact flat outputs on the flight's grid (what was commanded).
    feasibility : Feasibility
    flight : Flight
        The synthesized maneuver as RotorPy flew it, in :attr:`wind`.
    minsnap_flight : Flight
        RotorPy's MinSnap to the same goal in the same duration, flown in the same wind (same seed); its
        metrics cover the same window as :attr:`flight`'s (0 to the primitive's end, 1.25 x the duration).
    calm_flight, minsnap_calm_flight : Flight
        The same two, flown without wind.
    wind : str
    seed : int
        Of the gusts.
    """

    library_goals: FloatArray
    library_paths: FloatArray
    names: tuple[str, ...]
    alpha: FloatArray
    goal: FloatArray
    dmp: DMP
    commanded: FlatRollout
    feasibility: Feasibility
    flight: Flight
    minsnap_flight: Flight
    calm_flight: Flight
    minsnap_calm_flight: Flight
    wind: str
    seed: int


def quadrotor_px4_hop(
    log: str | Path, *, window: str = PX4_HOP_WINDOW, shift: ArrayLike = PX4_HOP_SHIFT, wind: str = BEYOND_WIND,
    dt: float = 0.01, n_basis: int = 30, seed: int = 0,
) -> QuadrotorHopResult:
    """Imitate the PX4 hop, re-target it by ``shift`` and fly it on the Crazyflie in ``wind``.

    Parameters
    ----------
    log : str or Path
        The PX4 ULog (:func:`find_px4_log`).
    window : str
        Seconds of the log holding the hop.
    shift : array_like, shape (4,)
        New goal = the demonstration's start + shift (m, m, m, rad).
    wind : str
        As ``aeroprim simulate quadrotor --wind``.
    dt : float
        RotorPy's step, s.
    n_basis : int
    seed : int
        Seeds the gusts.

    Returns
    -------
    QuadrotorHopResult
    """
    demo = load_px4_quadrotor(log, window=window)
    fit = fit_dmp(demo.t, demo.y, params=DMPParams(n_basis=n_basis), state_names=demo.state_names,
                  units=demo.units)
    goal = np.asarray(fit.dmp.start, dtype=np.float64) + np.asarray(shift, dtype=np.float64)
    flown = retarget_smoothly(fit.dmp, goal)  # no step in the start's acceleration (the hop's x, z do not scale)
    traj = PrimitiveTrajectory(flown, dt)
    feas = maneuver_feasibility(flown, "crazyflie", dt=dt)
    flight = fly(traj, "crazyflie", wind=parse_wind(wind), dt=dt, rng=seed)
    return QuadrotorHopResult(log=Path(log), window=window, demo=demo, fit=fit, goal=goal, commanded=traj.rollout,
                              feasibility=feas, flight=flight, wind=wind)


def quadrotor_synthesized(
    goal: ArrayLike = SYNTHESIS_GOAL, *, wind: str = BEYOND_WIND, dt: float = 0.01, n_basis: int = 30,
    seed: int = 0,
) -> QuadrotorSynthesisResult:
    """Synthesize a maneuver to ``goal`` from the minimum-snap library and fly it, and MinSnap, in ``wind``.

    Parameters
    ----------
    goal : array_like, shape (4,)
        x, y, z (m), yaw (rad); x, y, z inside the hull of :data:`SYNTHESIS_CORNERS`.
    wind : str
    dt : float
        RotorPy's step, s.
    n_basis : int
    seed : int
        Seeds the gusts (the same for both flights).

    Returns
    -------
    QuadrotorSynthesisResult
    """
    g = np.asarray(goal, dtype=np.float64)
    start, corners = np.asarray(SYNTHESIS_START), np.asarray(SYNTHESIS_CORNERS)
    fits = minsnap_primitives(start, corners, v_avg=1.0, n_basis=n_basis, duration=SYNTHESIS_DURATION)
    names = [f"corner-{i}" for i in range(len(fits))]
    with tempfile.TemporaryDirectory(prefix="aeroprim-beyond-") as tmp, \
            open_library(Path(tmp) / "quadrotor.sqlite") as lib:
        store_quadrotor_primitives(lib, fits, names)
        res = synthesize(lib, g, system="quadrotor", dims=HULL_DIMS, rollout=False)
    traj = PrimitiveTrajectory(res.dmp, dt)
    paths = np.stack([PrimitiveTrajectory(f.dmp, dt).rollout.y[:, :3] for f in fits])
    v_avg = float(np.linalg.norm(g[:3] - start[:3])) / SYNTHESIS_DURATION
    ms = minsnap_trajectory(np.vstack([start[:3], g[:3]]), np.array([start[3], g[3]]), v_avg=v_avg)
    flights = {}
    for name, spec in (("wind", parse_wind(wind)), ("calm", parse_wind(None))):
        flights[name] = fly(traj, "crazyflie", wind=spec, dt=dt, rng=seed)
        # measured over the same window as the primitive (0 to its t_end, 1.25 x the duration), and RotorPy's
        # settle test after it for both: MinSnap's 3 s alone would compare errors over different spans
        flights["minsnap_" + name] = fly(ms, "crazyflie", wind=spec, dt=dt, maneuver_end=float(traj.t_end),
                                         t_final=float(traj.t_end) + 3.0, rng=seed)
    return QuadrotorSynthesisResult(
        library_goals=corners, library_paths=paths, names=res.names, alpha=res.alpha, goal=g, dmp=res.dmp,
        commanded=traj.rollout, feasibility=maneuver_feasibility(res.dmp, "crazyflie", dt=dt), flight=flights["wind"],
        minsnap_flight=flights["minsnap_wind"], calm_flight=flights["calm"],
        minsnap_calm_flight=flights["minsnap_calm"], wind=wind, seed=seed)


def flight_numbers(flight: Flight, prefix: str = "") -> dict[str, Any]:
    """A flight's measured numbers for results.json: exit status, RMSE / max error (m), tilt (rad), thrust (N)."""
    m = flight.metrics()
    return {f"{prefix}{k}": m[k] for k in ("exit_status", "rmse", "max_error", "final_error", "max_tilt",
                                           "peak_thrust", "saturation_time", "maneuver_end")}
