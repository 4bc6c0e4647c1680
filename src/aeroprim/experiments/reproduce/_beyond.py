"""Beyond the paper: aeroprim's own experiments, run by ``reproduce`` apart from the paper's figures.

Registered once in :data:`BEYOND` (a :class:`BeyondSpec` each: key ``beyond_<topic>``, title, step). A step
returns ``(result, numbers, rows)``: what is drawn (by ``aeroprim.plotting.plot_<key>``), the JSON-safe numbers
kept in ``results.json`` under ``beyond_paper``, and the :class:`BeyondRow` lines shown in the terminal and
the report. Nothing here is compared with the paper (it states nothing about these): a row is a measured
number with its unit and how it was measured, never an agreement. A step that cannot run here (a missing
data file, say) raises :class:`BeyondSkipped` with the reason; the entry is then listed as skipped.

Adding an entry: a step ``step(ctx) -> (result, numbers, rows)`` beside the others, one :class:`BeyondSpec`
in :data:`BEYOND`, and a ``plot_<key>(result) -> Figure`` in :mod:`aeroprim.plotting`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from aeroprim._json import to_json_value

if TYPE_CHECKING:
    from aeroprim.experiments.reproduce._steps import PipelineContext

__all__ = ["BEYOND", "BEYOND_KEYS", "BeyondOutcome", "BeyondRow", "BeyondSkipped", "BeyondSpec", "BeyondStep"]

#: What a beyond-the-paper entry's step returns: the result drawn, its numbers, its rows.
BeyondStep = Callable[["PipelineContext"], tuple[Any, dict[str, Any], list["BeyondRow"]]]


class BeyondSkipped(Exception):
    """Raised by a step that cannot run here; its message says why and how to make it run."""


@dataclass(frozen=True)
class BeyondRow:
    """One measured number of a beyond-the-paper entry (not a claim of the paper: nothing to agree with).

    Attributes
    ----------
    entry : str
        The entry's key.
    quantity : str
    value : float, str or tuple
    unit : str
    note : str
        How it was measured.
    """

    entry: str
    quantity: str
    value: Any
    unit: str = ""
    note: str = ""

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe mapping."""
        return {"entry": self.entry, "quantity": self.quantity, "value": to_json_value(self.value),
                "unit": self.unit, "note": self.note}


@dataclass(frozen=True)
class BeyondSpec:
    """One beyond-the-paper entry of the pipeline.

    Attributes
    ----------
    key : str
        ``"beyond_<topic>"``; drawn by ``aeroprim.plotting.plot_<key>``.
    title : str
    step : callable
        ``step(ctx) -> (result, numbers, rows)``.
    """

    key: str
    title: str
    step: BeyondStep


@dataclass(frozen=True, eq=False)
class BeyondOutcome:
    """One beyond-the-paper entry of the run.

    Attributes
    ----------
    key, title : str
    result : object or None
        What is drawn; None when skipped.
    numbers : dict
    rows : tuple of BeyondRow
    skipped : str
        Why the entry did not run ("" when it ran).
    seconds : float
    """

    key: str
    title: str
    result: Any = None
    numbers: dict[str, Any] = field(default_factory=dict)
    rows: tuple[BeyondRow, ...] = ()
    skipped: str = ""
    seconds: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe: key, title, skipped, numbers, rows (timings under ``seconds``)."""
        return {"key": self.key, "title": self.title, "skipped": self.skipped,
                "numbers": to_json_value(self.numbers, "numbers"), "rows": [r.to_dict() for r in self.rows],
                "seconds": float(self.seconds)}


def _flight_rows(key: str, flight: Any, what: str) -> list[BeyondRow]:
    m = flight.metrics()
    how = f"measured in RotorPy over the maneuver, 0 to {m['maneuver_end']:.2f} s"
    if "MinSnap" in what:
        how = "RotorPy's MinSnap to the same goal, same duration and wind, " + how
    return [
        BeyondRow(key, f"{what}, exit status", m["exit_status"], "",
                  "RotorPy's; timeout = flown to the end without failure, not settled within 2 cm / 3 cm/s"),
        BeyondRow(key, f"{what}, tracking RMSE / max", (m["rmse"], m["max_error"]), "m", how),
        BeyondRow(key, f"{what}, max tilt", m["max_tilt"], "rad",
                  f"{math.degrees(m['max_tilt']):.1f} deg, over the whole flight (hover after the end included)"),
        BeyondRow(key, f"{what}, peak thrust", m["peak_thrust"], "N",
                  f"rotors at thrust saturation {m['saturation_time']:.2f} s"),
    ]


def step_beyond_quadrotor_hop(ctx: PipelineContext) -> tuple[Any, dict[str, Any], list[BeyondRow]]:
    """The real PX4 hop, re-targeted, flown on the Crazyflie in Dryden wind."""
    from aeroprim.experiments._beyond_quadrotor import (
        PX4_HOP_LOG,
        PX4_HOP_SHIFT,
        find_px4_log,
        flight_numbers,
        quadrotor_px4_hop,
    )

    log = find_px4_log(ctx.px4_log)
    if log is None:
        raise BeyondSkipped(f"the PX4 log {PX4_HOP_LOG} was not found (give --px4-log PATH or set "
                            "AEROPRIM_PX4_LOG; it is not shipped with aeroprim)")
    key = "beyond_quadrotor_hop"
    r = quadrotor_px4_hop(log, dt=ctx.settings.quadrotor_dt, seed=ctx.seed)
    f = r.flight
    rmse = [float(v) for v in r.fit.rmse] if r.fit.rmse is not None else None
    numbers: dict[str, Any] = {"log": r.log.name, "window_s": r.window, "frame": r.demo.metadata.get("frame"),
                               "demo_start": r.demo.y[0], "demo_end": r.demo.y[-1], "imitation_rmse": rmse,
                               "shift": PX4_HOP_SHIFT, "goal": r.goal, "duration_s": r.fit.dmp.duration,
                               "wind": r.wind, "dt_s": ctx.settings.quadrotor_dt,
                               "feasibility": r.feasibility.summary(), "feasible": r.feasibility.feasible,
                               **flight_numbers(f)}
    rows = [
        BeyondRow(key, "demonstration", f"{r.log.name} {r.window} s, {r.fit.dmp.duration:.2f} s", "",
                  "PX4 vehicle_local_position + vehicle_attitude, NED -> ENU"),
        BeyondRow(key, "imitation RMSE x / y / z", tuple(rmse[:3]) if rmse else float("nan"), "m",
                  "the stored 4-D primitive rolled out on the log's times"),
        BeyondRow(key, "re-targeted goal x / y / z", tuple(float(v) for v in r.goal[:3]), "m",
                  f"the hop's start + {PX4_HOP_SHIFT[:3]} m"),
        BeyondRow(key, "feasibility (Crazyflie)", r.feasibility.summary(), "", "flat outputs -> thrust, tilt, rates"),
        BeyondRow(key, "wind", f.wind.describe(), "", f"seeded Dryden gusts (seed {ctx.seed})"),
        *_flight_rows(key, f, "flown"),
    ]
    return r, numbers, rows


def step_beyond_quadrotor_synthesis(ctx: PipelineContext) -> tuple[Any, dict[str, Any], list[BeyondRow]]:
    """A 3-D maneuver synthesized from a minimum-snap library, flown beside RotorPy's MinSnap to the same goal."""
    from aeroprim.experiments._beyond_quadrotor import flight_numbers, quadrotor_synthesized

    key = "beyond_quadrotor_synthesis"
    r = quadrotor_synthesized(dt=ctx.settings.quadrotor_dt, seed=ctx.seed)
    numbers: dict[str, Any] = {"goal": r.goal, "library_goals": r.library_goals, "combined": list(r.names),
                               "alpha": r.alpha, "duration_s": r.dmp.duration, "wind": r.wind,
                               "dt_s": ctx.settings.quadrotor_dt, "feasibility": r.feasibility.summary(),
                               "feasible": r.feasibility.feasible, **flight_numbers(r.flight),
                               **flight_numbers(r.minsnap_flight, "minsnap_"),
                               **flight_numbers(r.calm_flight, "no_wind_"),
                               **flight_numbers(r.minsnap_calm_flight, "minsnap_no_wind_")}
    mix = ", ".join(f"{a:.2f} {n}" for n, a in zip(r.names, r.alpha, strict=True))
    rows = [
        BeyondRow(key, "goal x / y / z, yaw", tuple(float(v) for v in r.goal), "m, m, m, rad",
                  f"inside the hull of {len(r.library_goals)} minimum-snap primitives"),
        BeyondRow(key, "synthesized from", mix, "", "convex weights of the library's primitives"),
        BeyondRow(key, "feasibility (Crazyflie)", r.feasibility.summary(), "", "flat outputs -> thrust, tilt, rates"),
        BeyondRow(key, "wind", r.flight.wind.describe(), "", f"seeded Dryden gusts (seed {ctx.seed})"),
        *_flight_rows(key, r.flight, "flown"),
        *_flight_rows(key, r.minsnap_flight, "MinSnap flown")[1:3],
        *_flight_rows(key, r.calm_flight, "no wind, flown")[1:3],
        *_flight_rows(key, r.minsnap_calm_flight, "no wind, MinSnap flown")[1:3],
    ]
    return r, numbers, rows


def _planning_rows(key: str, r: Any) -> list[BeyondRow]:
    n = r.numbers
    how = f"{int(n['flights'])} Monte-Carlo flights of the plan"
    return [
        BeyondRow(key, "world", f"{r.world.name}: {r.world.n_obstacles} obstacles", "", "seeded random forest"),
        BeyondRow(key, "certified clearance / margin", (n["certified_clearance_m"], r.plan.margin), "m",
                  "the tube's least clearance from every obstacle and the envelope"),
        BeyondRow(key, "tube radius", n["tube_radius_m"], "m",
                  "not rigorous: " + ("RotorPy Monte-Carlo calibration" if r.kind.startswith("3-D")
                                      else "exact error dynamics, conditions checked on the nominal flight")),
        BeyondRow(key, "flown clearance min", n["flown_clearance_min_m"], "m", how),
        BeyondRow(key, "flights outside the tube / touching an obstacle",
                  (int(n["flights_outside_tube"]), int(n["flights_touching_obstacles"])), "", how),
        BeyondRow(key, "planning time (warm library)", n["planning_seconds"], "s",
                  f"after {n['setup_seconds']:.1f} s of library (and calibration) set-up; machine shared"),
        BeyondRow(key, "path time", n["path_seconds"], "s", "the maneuver's duration"),
    ]


def step_beyond_planning_2d(ctx: PipelineContext) -> tuple[Any, dict[str, Any], list[BeyondRow]]:
    """The 2-D UAV planned across a seeded forest with a certified tube, flown under Monte-Carlo draws."""
    import tempfile
    from pathlib import Path

    from aeroprim.experiments._beyond_planning import planning_forest_2d

    if ctx.settings.planning_flights == 0:
        raise BeyondSkipped("planning_flights is 0 (the reduced size): it builds a 6-primitive MPC library first")
    r = planning_forest_2d(Path(tempfile.mkdtemp(prefix="aeroprim-plan2d-")), seed=ctx.seed)
    return r, dict(r.numbers), _planning_rows("beyond_planning_2d", r)


def step_beyond_planning_3d(ctx: PipelineContext) -> tuple[Any, dict[str, Any], list[BeyondRow]]:
    """RotorPy's Crazyflie planned across RotorPy's seeded forest, tube measured and flights flown in RotorPy."""
    import tempfile
    from pathlib import Path

    from aeroprim.experiments._beyond_planning import planning_forest_3d

    n = ctx.settings.planning_flights
    if n == 0:
        raise BeyondSkipped("planning_flights is 0 (the reduced size): it flies RotorPy for about two minutes")
    r = planning_forest_3d(Path(tempfile.mkdtemp(prefix="aeroprim-plan3d-")), seed=ctx.seed, flights=n,
                           calibration_flights=n)
    return r, dict(r.numbers), _planning_rows("beyond_planning_3d", r)


#: aeroprim's own experiments beyond the paper, in the order they run (after the paper's figures).
BEYOND: dict[str, BeyondSpec] = {spec.key: spec for spec in (
    BeyondSpec("beyond_quadrotor_hop", "Beyond the paper: the real PX4 hop, re-targeted, flown by a Crazyflie "
               "in RotorPy in Dryden wind", step_beyond_quadrotor_hop),
    BeyondSpec("beyond_quadrotor_synthesis", "Beyond the paper: a 3-D maneuver synthesized from a minimum-snap "
               "library, flown by a Crazyflie in RotorPy in Dryden wind", step_beyond_quadrotor_synthesis),
    BeyondSpec("beyond_planning_2d", "Beyond the paper: the 2-D UAV planned through a seeded forest from library "
               "pieces, its tube's clearance certified, flown under Monte-Carlo draws", step_beyond_planning_2d),
    BeyondSpec("beyond_planning_3d", "Beyond the paper: a Crazyflie planned through RotorPy's seeded forest from "
               "library pieces, its tube measured and its flights flown in RotorPy", step_beyond_planning_3d),
)}

#: Keys of :data:`BEYOND`, in order.
BEYOND_KEYS: tuple[str, ...] = tuple(BEYOND)
