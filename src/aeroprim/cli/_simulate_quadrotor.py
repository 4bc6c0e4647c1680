"""``aeroprim simulate quadrotor NAME``: fly a stored (x, y, z[, yaw]) maneuver in RotorPy under SE3Control.

Registered on the ``simulate`` group by :mod:`aeroprim.cli._simulate`. What it prints is measured on the
flight RotorPy simulated (its Multirotor with aerodynamics and motor lag): tracking RMSE and largest error
over the maneuver, largest tilt, peak thrust, the time the rotors were saturated, and RotorPy's exit status;
beside it the feasibility predicted from the primitive's flat outputs. ``--goal`` re-targets the primitive
without a step in the start's acceleration (:func:`aeroprim.primitives.retarget_smoothly`; ``--goal-change dmp``
keeps the DMP's own goal change, which jumps where the motion does not scale). A maneuver stored by
``synthesize --name`` is flown as synthesis made it, the lazy sum of its parts' exact flat tables
(``"trajectory": "lazy"``; the same flat outputs as the stored primitive's, to rounding).
"""

from __future__ import annotations

import io
import math
from pathlib import Path
from typing import Any

import typer

from aeroprim._errors import AeroprimError, ValidationError
from aeroprim.cli._output import emit_json, parse_vector, print_mapping

__all__ = ["quadrotor"]

PARAM_NAMES = ("crazyflie", "px4-sih")  # aeroprim.systems.QUADROTOR_PARAMS (without importing numpy)
GOAL_CHANGES = ("smooth", "dmp")  # --goal-change: aeroprim.primitives.retarget_smoothly, or DMP.with_(goal=...)


def quadrotor(
    primitive: str = typer.Argument(..., help="A stored primitive over x, y, z (and yaw), or its .npz file."),
    params: str = typer.Option("crazyflie", "--params", help=f"Vehicle: {', '.join(PARAM_NAMES)} (RotorPy's)."),
    wind: str | None = typer.Option(None, "--wind", help="none, constant:VX,VY,VZ or "
                                    "dryden:VX,VY,VZ,SX,SY,SZ[,ALTITUDE] (m/s, m; world ENU)."),
    seed: int = typer.Option(0, "--seed", help="Seed of the Dryden gusts."),
    goal: str | None = typer.Option(None, "--goal", help="Retarget: x,y,z[,yaw] (m, rad)."),
    goal_change: str = typer.Option("smooth", "--goal-change", help="With --goal: smooth (the start's "
                                    "acceleration kept where the motion does not scale) or dmp (the DMP's own "
                                    "goal change: a step in acceleration there)."),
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
    from aeroprim.primitives import retarget_smoothly
    from aeroprim.sim import PrimitiveTrajectory, fly, maneuver_feasibility, parse_wind, position_yaw_indices
    from aeroprim.systems import quadrotor_params

    check_choice(params, "--params", PARAM_NAMES)
    check_choice(goal_change, "--goal-change", GOAL_CHANGES)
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
    lazy = None if rec is None or duration is not None else _synthesized(rec, lib, dt, new_goal)
    change = "none" if new_goal is None else "dmp" if lazy is not None else goal_change
    if change == "smooth" and dmp.params.formulation != "ijspeert2013":
        change = "dmp"  # the paper's formulation has no step-free goal change (retarget_smoothly says why)
    if change == "smooth" and new_goal is not None:
        dmp, new_goal = retarget_smoothly(dmp, new_goal), None  # the flown primitive: goal and weights changed
    predicted = maneuver_feasibility(dmp, vehicle, dt=dt, goal=new_goal, duration=duration)
    traj: Any = PrimitiveTrajectory(dmp, dt, goal=new_goal, duration=duration) if lazy is None else lazy
    flight = fly(traj, vehicle, wind=spec, dt=dt, rng=seed)
    m = flight.metrics()
    tilt_key = "max_tilt_deg" if deg else "max_tilt"
    result: dict[str, Any] = {
        "primitive": source, "params": params, "wind": spec.describe(), "exit_status": m["exit_status"],
        "ok": m["ok"], "flight_time": m["duration"], "maneuver_end": m["maneuver_end"], "rmse": m["rmse"],
        "max_error": m["max_error"], "final_error": m["final_error"],
        tilt_key: math.degrees(m["max_tilt"]) if deg else m["max_tilt"],
        "end_jump": _end_jump(traj),
        "peak_thrust": m["peak_thrust"], "peak_thrust_to_weight": m["peak_thrust"] / vehicle.weight,
        "saturation_time": m["saturation_time"],
        "goal": np.asarray(traj.goal)[pos_idx] if lazy is not None else traj.goal,
        "trajectory": "lazy" if lazy is not None else "primitive", "goal_change": change,
        "predicted": predicted.summary(),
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
             "end_jump": "m",
             tilt_key: "deg" if deg else "rad", "peak_thrust": "N", "saturation_time": "s", "goal": "m"}
    print_mapping(f"{params} in RotorPy: {source}", result, units=units)
    if not flight.ok:
        typer.echo(f"aeroprim: warning: RotorPy ended the flight: {m['exit_status']}", err=True)


def _end_jump(traj: Any) -> float:
    """How far the maneuver's last commanded point is from its goal, m: after ``t_end`` the trajectory is the goal
    at rest, so the vehicle is sent this far at once (a primitive whose forcing drifts after its duration)."""
    import numpy as np

    last, rest = traj.update(float(traj.t_end))["x"], traj.update(math.inf)["x"]
    return float(np.linalg.norm(np.asarray(last, dtype=np.float64) - np.asarray(rest, dtype=np.float64)))


def _synthesized(rec: Any, lib: Path, dt: float, goal: Any) -> Any:
    """A maneuver stored by ``synthesize --name`` as :func:`aeroprim.library.synthesize` made it: the lazy sum of
    its parts' exact flat tables (:class:`aeroprim.sim.LazyManeuver`), None for any other primitive.

    Only when the stored primitive *is* the combination of the parts it names (same weights, to 1e-12 relative:
    not learned or edited since) and the parts share its duration; else the stored primitive is flown.
    """
    import numpy as np

    from aeroprim.library import open_library
    from aeroprim.primitives import combine_parallel
    from aeroprim.sim import LazyManeuver, flat_table

    prov = rec.provenance if isinstance(rec.provenance, dict) else {}
    used, alpha = prov.get("synthesized_from"), prov.get("alpha")
    if not isinstance(used, list) or not used or alpha is None or len(alpha) != len(used):
        return None
    try:
        with open_library(lib, readonly=True) as library:
            parts = [library.get(str(p["name"]), int(p["revision"])).dmp for p in used]
    except (AeroprimError, KeyError, TypeError, ValueError):  # a part removed since: fly the stored primitive
        return None
    a = np.asarray(alpha, dtype=np.float64)
    dmp = rec.dmp
    if any(p.duration != dmp.duration or p.weights.shape != dmp.weights.shape for p in parts):
        return None
    combined = combine_parallel(parts, a)
    scale = max(1.0, float(np.max(np.abs(dmp.weights))))
    if float(np.max(np.abs(np.asarray(combined.weights) - dmp.weights))) > 1e-12 * scale:
        return None
    target = np.asarray(dmp.goal, dtype=np.float64) if goal is None else np.asarray(goal, dtype=np.float64)
    exact = dmp.with_(goal=target)
    return LazyManeuver(parts, a, target, dt, tables=[flat_table(p, dt, 1.25 * p.duration) for p in parts],
                        exact=lambda: exact)
