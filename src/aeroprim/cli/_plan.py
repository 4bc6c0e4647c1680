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


def _check_flights(flights: Any, plan: Any, world: Any) -> dict[str, Any]:
    import numpy as np

    inside = plan.tube.contains(flights.x[:, :, :2])
    clear = np.minimum(world.signed_distance(flights.x[:, :, :2]), world.bounds_distance(flights.x[:, :, :2]))
    return {"flights": int(flights.x.shape[0]), "flights_outside_tube": int(np.sum(~inside)),
            "flights_touching_obstacles": int(np.sum(np.min(clear, axis=1) <= 0.0)),
            "flown_clearance_min_m": float(np.min(clear))}


def register(app: typer.Typer) -> None:
    """Add the ``plan`` command to ``app``."""

    @app.command("plan")
    def plan_command(
        world: Path = typer.Option(..., "--world", help="World JSON: an aeroprim world file or RotorPy's format."),
        start: str = typer.Option(..., "--start", help="x,y[,beta[,v]]: position (m), heading (rad; degrees "
                                  "with --deg; default along the route), speed (m/s)."),
        goal: str = typer.Option(..., "--goal", help="x,y: goal position (m)."),
        system: str = typer.Option("uav2d", "--system", help="uav2d | quadrotor."),
        margin: float = typer.Option(0.1, "--margin", help="Clearance (m) the whole tube keeps."),
        wind: float = typer.Option(0.0, "--wind", help="Bound on each horizontal wind component, m/s."),
        library: Path | None = typer.Option(None, "--library", help="Maneuver library (read only)."),
        flights: int = typer.Option(20, "--flights", help="Monte-Carlo flights (box and wind draws) to check."),
        seed: int = typer.Option(0, "--seed", help="Seed of OMPL, the sampling updates and the flights."),
        deg: bool = typer.Option(False, "--deg", help="The heading in --start is in degrees."),
        plot: Path | None = typer.Option(None, "--plot", help="Write a figure of the plan (.png)."),
        force: bool = typer.Option(False, "--force", help="Replace an existing --plot file."),
        as_json: bool = typer.Option(False, "--json", help="Print one JSON object."),
    ) -> None:
        """Plan through obstacles with library primitives; certify the tube's clearance or refuse."""
        import numpy as np

        from aeroprim._checks import check_choice, check_int, check_positive
        from aeroprim.cli._names import library_path
        from aeroprim.cli._paths import check_output

        check_choice(system, "--system", PLAN_SYSTEMS)
        if system == "quadrotor":
            raise ValidationError("--system: 'quadrotor' planning needs the 3-D quadrotor model, which this "
                                  "version does not have yet; use --system uav2d")
        s = parse_vector(start, "--start")
        if s.size not in (2, 3, 4):
            raise ValidationError(f"--start: expected x,y or x,y,beta or x,y,beta,v, got {s.size} numbers")
        if deg and s.size > 2:
            s[2] = math.radians(float(s[2]))
        g = parse_vector(goal, "--goal", size=2)
        check_positive(margin, "--margin", allow_zero=True)
        check_positive(wind, "--wind", allow_zero=True)
        n_flights = check_int(flights, "--flights", minimum=0, maximum=10_000)
        target = check_output(plot, "--plot", force=force, suffixes=(".png",)) if plot is not None else None
        lib_file = library_path(library)
        if not lib_file.is_file():
            raise ValidationError(f"--library: no library at {lib_file}; build one with 'aeroprim library build "
                                  "--goals x=0.5:1.5:3,y=-0.5:0.5:3,beta=0'")
        from aeroprim.library import open_library
        from aeroprim.planning import Planner, PlanSettings, Uncertainty, fly, load_world, sample_conditions

        w = load_world(world, dims=2)
        settings = PlanSettings(margin=margin, uncertainty=Uncertainty(wind=wind))
        with open_library(lib_file, readonly=True) as lib:
            result = Planner(lib, settings).plan(w, s, g, rng=seed)
        payload: dict[str, Any] = {"system": system, "world": str(world), **result.summary()}
        flown = None
        if n_flights:
            x0, wd = sample_conditions(result.start, settings.uncertainty, n_flights, np.random.default_rng(seed))
            flown = fly(result.maneuver.reference(), x0, wd, gains=settings.gains)
            payload.update(_check_flights(flown, result, w))
        if target is not None:
            from aeroprim.plotting import plot_plan

            payload["plot"] = str(plot_plan(w, result, target, flown))
        if as_json:
            emit_json(payload)
            return
        shown = {k: v for k, v in payload.items() if k not in ("route_waypoints", "primitives")}
        shown["route_waypoints"] = len(payload["route_waypoints"])
        print_mapping(f"certified plan through {w.name}", shown)
