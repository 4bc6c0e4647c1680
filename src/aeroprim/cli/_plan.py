"""``aeroprim plan``: a maneuver from the library through a world, with a certified clearance (or why not)."""

from __future__ import annotations

import logging
import math
from pathlib import Path
from typing import Any

import typer

from aeroprim._errors import ValidationError
from aeroprim.cli._output import emit_json, parse_vector, print_mapping

__all__ = ["PLAN_SYSTEMS", "register"]

log = logging.getLogger(__name__)

#: Systems ``aeroprim plan`` knows; the quadrotor needs the 3-D vehicle model.
PLAN_SYSTEMS = ("uav2d", "quadrotor")


#: What the command's planning times include: one plan by a planner made for it, not warmed
#: (``Planner.warm``), so what this process has not built yet is built inside its stages.
_COLD = ("a new planner, not warmed: includes building the pieces' rollout operators, the tube's grids and "
         "imports, once per process")


def _with_timing(summary: dict[str, Any]) -> dict[str, Any]:
    """``summary`` with ``planning_timing`` (:data:`_COLD`) right after its ``planning_seconds``."""
    out: dict[str, Any] = {}
    for key, value in summary.items():
        out[key] = value
        if key == "planning_seconds":
            out["planning_timing"] = _COLD
    return out


def _check_flights(flights: Any, plan: Any, world: Any) -> dict[str, Any]:
    import numpy as np

    inside = plan.tube.contains(flights.x[:, :, :2])
    clear = np.minimum(world.signed_distance(flights.x[:, :, :2]), world.bounds_distance(flights.x[:, :, :2]))
    return {"flights": int(flights.x.shape[0]), "flights_outside_tube": int(np.sum(~inside)),
            "flights_touching_obstacles": int(np.sum(np.min(clear, axis=1) <= 0.0)),
            "flown_clearance_min_m": float(np.min(clear))}


def _uav2d(world: Path, s: Any, g: Any, margin: float, wind: str | None, lib_file: Path, n_flights: int,
           seed: int, target: Path | None) -> tuple[dict[str, Any], str]:
    import numpy as np

    from aeroprim._checks import check_positive
    from aeroprim.library import open_library
    from aeroprim.planning import Planner, PlanSettings, Uncertainty, fly, load_world, sample_conditions

    try:
        w_bound = 0.0 if wind is None else float(wind)
    except ValueError:
        raise ValidationError(f"--wind: expected a bound in m/s for --system uav2d, got {wind!r}") from None
    check_positive(w_bound, "--wind", allow_zero=True)
    if s.size not in (2, 3, 4):
        raise ValidationError(f"--start: expected x,y or x,y,beta or x,y,beta,v, got {s.size} numbers")
    if g.size != 2:
        raise ValidationError(f"--goal: expected x,y for --system uav2d, got {g.size} numbers")
    w = load_world(world, dims=2)
    settings = PlanSettings(margin=margin, uncertainty=Uncertainty(wind=w_bound))
    with open_library(lib_file, readonly=True) as lib:
        result = Planner(lib, settings).plan(w, s, g, rng=seed)
    payload: dict[str, Any] = {"system": "uav2d", "world": str(world), **_with_timing(result.summary())}
    flown = None
    if n_flights:
        x0, wd = sample_conditions(result.start, settings.uncertainty, n_flights, np.random.default_rng(seed))
        flown = fly(result.maneuver.reference(), x0, wd, gains=settings.gains)
        payload.update(_check_flights(flown, result, w))
    if target is not None:
        from aeroprim.plotting import plot_plan

        payload["plot"] = str(plot_plan(w, result, target, flown))
    return payload, w.name


def _quadrotor(world: Path, s: Any, g: Any, margin: float, wind: str | None, lib_file: Path, n_flights: int,
               seed: int, target: Path | None, params: str, calibration: int, add_pieces: bool,
               recalibrate: bool) -> tuple[dict[str, Any], str]:
    from aeroprim.library import open_library
    from aeroprim.planning import (
        QuadPlanSettings,
        QuadrotorPlanner,
        QuadUncertainty,
        fly_plan,
        judge_flights,
        load_world,
        store_planning_pieces,
    )

    if s.size != 3 or g.size != 3:
        raise ValidationError(f"--start, --goal: expected x,y,z for --system quadrotor, got {s.size} and {g.size} "
                              "numbers")
    w = load_world(world, dims=3)
    settings = QuadPlanSettings(margin=margin, uncertainty=QuadUncertainty(wind=wind or "none"), params=params,
                                calibration_flights=calibration)
    if add_pieces:
        with open_library(lib_file) as lib:
            if not [r for r in lib.list(system="quadrotor") if r.name.startswith("plan-piece-")]:
                store_planning_pieces(lib)
    with open_library(lib_file, readonly=True) as lib:
        planner = QuadrotorPlanner(lib, settings, cache=True, recalibrate=recalibrate)
        result = planner.plan(w, s, g, rng=seed)  # its calibration stage reads the cache or flies the calibration
        cal = result.calibration
        if cal.origin == "cache":
            log.info("the quadrotor's tube from the calibration cache %s", cal.cache_file)
        else:
            log.info("the quadrotor's tube measured in %d RotorPy flights (%.0f s), cached in %s", calibration,
                     cal.flights.seconds, cal.cache_file)
    payload: dict[str, Any] = {"system": "quadrotor", "world": str(world), **_with_timing(result.summary())}
    flown = None
    if n_flights:
        flown = fly_plan(result.maneuver, settings.uncertainty, n_flights, params=params, rng=seed)
        payload.update({k: v for k, v in judge_flights(w, flown, result.tube_radius, result.goal).items()
                        if k != "flown_error_max_m"})
    if target is not None:
        from aeroprim.plotting import plot_quadrotor_plan

        payload["plot"] = str(plot_quadrotor_plan(w, result, target, flown))
    return payload, w.name


def register(app: typer.Typer) -> None:
    """Add the ``plan`` command to ``app``."""

    @app.command("plan")
    def plan_command(
        world: Path = typer.Option(..., "--world", help="World JSON: an aeroprim world file or RotorPy's format."),
        start: str = typer.Option(..., "--start", help="uav2d: x,y[,beta[,v]]: position (m), heading (rad; "
                                  "degrees with --deg; default along the route), speed (m/s). quadrotor: x,y,z "
                                  "(m), at rest."),
        goal: str = typer.Option(..., "--goal", help="x,y (uav2d) or x,y,z (quadrotor): goal position (m)."),
        system: str = typer.Option("uav2d", "--system", help="uav2d | quadrotor."),
        margin: float = typer.Option(0.1, "--margin", help="Clearance (m) the whole tube keeps."),
        wind: str | None = typer.Option(None, "--wind", help="uav2d: bound on each horizontal wind component, "
                                        "m/s (default 0). quadrotor: none, constant:VX,VY,VZ or "
                                        "dryden:VX,VY,VZ,SX,SY,SZ (m/s; default none)."),
        library: Path | None = typer.Option(None, "--library", help="Maneuver library (read only, except with "
                                            "--add-pieces)."),
        flights: int | None = typer.Option(None, "--flights", help="Monte-Carlo flights (box and wind draws) to "
                                           "check; default 20 (uav2d), 2 (quadrotor: RotorPy flights)."),
        seed: int = typer.Option(0, "--seed", help="Seed of OMPL, the sampling updates and the flights."),
        deg: bool = typer.Option(False, "--deg", help="The heading in --start is in degrees."),
        params: str = typer.Option("crazyflie", "--params", help="quadrotor: crazyflie | px4-sih (RotorPy's)."),
        calibration: int = typer.Option(3, "--calibration-flights", help="quadrotor: RotorPy flights that "
                                        "measure the tube's radius (cached on disk, in $AEROPRIM_CACHE or "
                                        "~/.cache/aeroprim, for the same library, vehicle, wind and flights)."),
        recalibrate: bool = typer.Option(False, "--recalibrate", help="quadrotor: fly the calibration again "
                                         "even if the cache has it."),
        add_pieces: bool = typer.Option(False, "--add-pieces", help="quadrotor: first store the 8 minimum-snap "
                                        "planning pieces in the library (writes to it)."),
        plot: Path | None = typer.Option(None, "--plot", help="Write a figure of the plan (.png)."),
        force: bool = typer.Option(False, "--force", help="Replace an existing --plot file."),
        as_json: bool = typer.Option(False, "--json", help="Print one JSON object."),
    ) -> None:
        """Plan through obstacles with library primitives; certify the tube's clearance or refuse."""
        from aeroprim._checks import check_choice, check_int, check_positive
        from aeroprim.cli._names import library_path
        from aeroprim.cli._paths import check_output

        check_choice(system, "--system", PLAN_SYSTEMS)
        s = parse_vector(start, "--start")
        if deg and system == "uav2d" and s.size > 2:
            s[2] = math.radians(float(s[2]))
        g = parse_vector(goal, "--goal")
        check_positive(margin, "--margin", allow_zero=True)
        n_flights = check_int(flights if flights is not None else (20 if system == "uav2d" else 2), "--flights",
                              minimum=0, maximum=10_000)
        target = check_output(plot, "--plot", force=force, suffixes=(".png",)) if plot is not None else None
        lib_file = library_path(library)
        if system == "uav2d":
            if not lib_file.is_file():
                raise ValidationError(f"--library: no library at {lib_file}; build one with 'aeroprim library "
                                      "build --goals x=0.5:1.5:3,y=-0.5:0.5:3,beta=0'")
            payload, name = _uav2d(world, s, g, margin, wind, lib_file, n_flights, seed, target)
        else:
            check_choice(params, "--params", ("crazyflie", "px4-sih"))
            n_cal = check_int(calibration, "--calibration-flights", minimum=1, maximum=100)
            if not lib_file.is_file() and not add_pieces:
                raise ValidationError(f"--library: no library at {lib_file}; make one with 'aeroprim plan --system "
                                      "quadrotor --add-pieces ...' (it stores 8 minimum-snap planning pieces)")
            payload, name = _quadrotor(world, s, g, margin, wind, lib_file, n_flights, seed, target, params, n_cal,
                                       add_pieces, recalibrate)
        if as_json:
            emit_json(payload)
            return
        shown = {k: v for k, v in payload.items() if k not in ("route_waypoints", "primitives")}
        shown["route_waypoints"] = len(payload["route_waypoints"])
        if shown.get("tube_cache_file"):
            home = str(Path.home())
            f = str(shown["tube_cache_file"])
            shown["tube_cache_file"] = "~" + f[len(home):] if f.startswith(home + "/") else f
        start_units = ("m", "m", "m") if system == "quadrotor" else ("m", "m", "rad", "m/s")  # x, y, beta, v
        print_mapping(f"certified plan through {name}", shown, state_units=start_units,
                      units={"start": "m", "goal": "m"})
