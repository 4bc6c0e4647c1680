"""``aeroprim simulate quadrotor NAME``: fly a stored (x, y, z[, yaw]) maneuver in RotorPy under SE3Control.

Registered on the ``simulate`` group by :mod:`aeroprim.cli._simulate`. What it prints is measured on the
flight RotorPy simulated (its Multirotor with aerodynamics and motor lag): tracking RMSE and largest error
over the maneuver, largest tilt, peak thrust, the time the rotors were saturated, and RotorPy's exit status;
beside it the feasibility predicted from the primitive's flat outputs.
"""

from __future__ import annotations

import io
import math
from pathlib import Path
from typing import Any

import typer

from aeroprim._errors import ValidationError
from aeroprim.cli._output import emit_json, parse_vector, print_mapping

__all__ = ["quadrotor"]

PARAM_NAMES = ("crazyflie", "px4-sih")  # aeroprim.systems.QUADROTOR_PARAMS (without importing numpy)


def quadrotor(
    primitive: str = typer.Argument(..., help="A stored primitive over x, y, z (and yaw), or its .npz file."),
    params: str = typer.Option("crazyflie", "--params", help=f"Vehicle: {', '.join(PARAM_NAMES)} (RotorPy's)."),
    wind: str | None = typer.Option(None, "--wind", help="none, constant:VX,VY,VZ or "
                                    "dryden:VX,VY,VZ,SX,SY,SZ[,ALTITUDE] (m/s, m; world ENU)."),
    seed: int = typer.Option(0, "--seed", help="Seed of the Dryden gusts."),
    goal: str | None = typer.Option(None, "--goal", help="Retarget: x,y,z[,yaw] (m, rad)."),
    duration: float | None = typer.Option(None, "--duration", help="Temporal scaling: a new duration, s."),
    dt: float = typer.Option(0.01, "--dt", help="Simulator step, s."),
    library: Path | None = typer.Option(None, "--library", help="Library path (else $AEROPRIM_LIBRARY)."),
    plot: Path | None = typer.Option(None, "--plot", help="Write the 3-D path, error and tilt to this PNG."),
    out: Path | None = typer.Option(None, "--out", help="Write the time series to this .csv or .npz file."),
    force: bool = typer.Option(False, "--force", help="Let --out/--plot replace a file aeroprim did not write."),
    deg: bool = typer.Option(False, "--deg", help="Show the tilt in degrees (radians by default)."),
    json_out: bool = typer.Option(False, "--json", help="Print one JSON object."),
) -> None:
    """Fly a stored maneuver in RotorPy with its SE3 controller; report tracking, tilt, thrust and saturation."""
    import numpy as np

    from aeroprim._atomic import write_npz_atomic
    from aeroprim._checks import check_choice, check_positive
    from aeroprim.cli._names import library_path, resolve_primitive
    from aeroprim.cli._paths import check_output, write_text_atomic
    from aeroprim.sim import PrimitiveTrajectory, fly, maneuver_feasibility, parse_wind, position_yaw_indices
    from aeroprim.systems import quadrotor_params

    check_choice(params, "--params", PARAM_NAMES)
    check_positive(dt, "--dt")
    spec = parse_wind(wind)
    lib = library_path(library)
    target = None if out is None else check_output(out, "--out", force=force, library=lib, suffixes=(".csv", ".npz"))
    png = None if plot is None else check_output(plot, "--plot", force=force, library=lib, suffixes=(".png",))
    dmp, source, rec = resolve_primitive(primitive, library)
    if rec is not None and rec.system not in ("quadrotor", "unknown"):
        raise ValidationError(f"PRIMITIVE: {source} is a {rec.system!r} primitive; simulate quadrotor flies "
                              "quadrotor ones (imitate with --system quadrotor)")
    pos_idx, yaw_idx = position_yaw_indices(dmp.state_names)
    new_goal = None
    if goal is not None:
        g = parse_vector(goal, "--goal")
        if g.size not in (3, 4):
            raise ValidationError(f"--goal: expected x,y,z or x,y,z,yaw, got {g.size} numbers")
        new_goal = np.array(dmp.goal, dtype=float)
        new_goal[pos_idx] = g[:3]
        if g.size == 4:
            if yaw_idx is None:
                raise ValidationError("--goal: the primitive has no yaw dimension; give x,y,z")
            new_goal[yaw_idx] = g[3]
    vehicle = quadrotor_params(params)
    predicted = maneuver_feasibility(dmp, vehicle, dt=dt, goal=new_goal, duration=duration)
    traj = PrimitiveTrajectory(dmp, dt, goal=new_goal, duration=duration)
    flight = fly(traj, vehicle, wind=spec, dt=dt, rng=seed)
    m = flight.metrics()
    tilt_key = "max_tilt_deg" if deg else "max_tilt"
    result: dict[str, Any] = {
        "primitive": source, "params": params, "wind": spec.describe(), "exit_status": m["exit_status"],
        "ok": m["ok"], "flight_time": m["duration"], "maneuver_end": m["maneuver_end"], "rmse": m["rmse"],
        "max_error": m["max_error"], "final_error": m["final_error"],
        tilt_key: math.degrees(m["max_tilt"]) if deg else m["max_tilt"],
        "peak_thrust": m["peak_thrust"], "peak_thrust_to_weight": m["peak_thrust"] / vehicle.weight,
        "saturation_time": m["saturation_time"], "goal": traj.goal, "predicted": predicted.summary(),
        "plot": str(plot) if plot is not None else None, "out": str(out) if out is not None else None,
    }
    cols = flight.time_series()
    if target is not None and out is not None and out.suffix == ".npz":
        write_npz_atomic(target, cols)
    elif target is not None:
        buf = io.StringIO()
        np.savetxt(buf, np.column_stack(list(cols.values())), delimiter=",", header=",".join(cols), comments="")
        write_text_atomic(target, buf.getvalue())
    if png is not None:
        from aeroprim.plotting import plot_flight

        plot_flight(flight, png)
    if json_out:
        emit_json({**result, "wind": spec.to_dict(), "predicted": predicted.to_dict()})
        return
    units = {"flight_time": "s", "maneuver_end": "s", "rmse": "m", "max_error": "m", "final_error": "m",
             tilt_key: "deg" if deg else "rad", "peak_thrust": "N", "saturation_time": "s", "goal": "m"}
    print_mapping(f"{params} in RotorPy: {source}", result, units=units)
    if not flight.ok:
        typer.echo(f"aeroprim: warning: RotorPy ended the flight: {m['exit_status']}", err=True)
