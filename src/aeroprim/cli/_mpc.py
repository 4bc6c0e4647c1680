"""``aeroprim mpc stabilize`` and ``aeroprim mpc track``: MPC of the 2D UAV (Figures 6 and 9)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

import typer

from aeroprim._errors import DataError
from aeroprim.cli._limits import check_mpc_size
from aeroprim.cli._names import library_path
from aeroprim.cli._output import emit_json, option_names, parse_vector, print_mapping
from aeroprim.cli._paths import check_output

if TYPE_CHECKING:  # the heavy modules (numpy, CasADi) are imported when a command runs, not at start-up
    import numpy as np

    from aeroprim.control.mpc import StabilizationResult

__all__ = ["register"]

mpc_app = typer.Typer(help="Model predictive control of the 2D UAV (CasADi + IPOPT, multiple shooting).",
                      no_args_is_help=True)

_DT = typer.Option(None, "--dt", help="Sample time in s (preset: 0.2).", show_default=False)
_HORIZON = typer.Option(None, "--horizon", help="Prediction horizon in samples (preset default 30, paper 10).",
                        show_default=False)
_V_MAX = typer.Option(None, "--v-max", help="Airspeed bound |v| <= v_max in m/s (preset: 0.6).",
                      show_default=False)
_W_MAX = typer.Option(None, "--w-max", help="Turn-rate bound |w| <= w_max in rad/s (preset: pi/4).",
                      show_default=False)
_BOUND = typer.Option(None, "--bound", help="Position bound |x|, |y| <= bound in m (preset: 2).",
                      show_default=False)
_INTEGRATOR = typer.Option(None, "--integrator", help="Prediction model: rk4 or euler (preset default rk4, "
                           "paper euler); the plant stays the preset's.", show_default=False)
_JSON = typer.Option(False, "--json", help="Print one JSON object.")
_RESOLUTIONS = ("plant", "mpc")
_STATE_UNITS = ("m", "m", "rad")
_RESOLUTION = typer.Option("plant", "--resolution", help="Samples of the saved file: plant (fine) or mpc.")


def _common(dt: float | None, horizon: int | None, v_max: float | None, w_max: float | None,
            bound: float | None, integrator: str | None) -> dict[str, Any]:
    """The settings fields that the given (not None) common options replace."""
    fields: dict[str, Any] = {}
    if dt is not None:
        fields["dt"] = dt
    if horizon is not None:
        fields["horizon"] = horizon
    if v_max is not None:
        fields["v_limits"] = (-v_max, v_max)
    if w_max is not None:
        fields["w_limits"] = (-w_max, w_max)
    if bound is not None:
        fields.update(state_lower=(-bound, -bound, -math.inf), state_upper=(bound, bound, math.inf))
    if integrator is not None:
        fields["integrator"] = integrator
    return fields


_FORCE = typer.Option(False, "--force", help="Let --out replace a file aeroprim did not write.")


def _out_target(out: Path | None, force: bool) -> Path | None:
    """``--out`` checked before the run (``.npz`` appended when missing, as the file is written)."""
    if out is None:
        return None
    if out.suffix != ".npz":
        out = out.with_name(out.name + ".npz")
    return check_output(out, "--out", force=force, library=library_path(None))


_OPTION_NAMES = {
    "dt": "--dt", "horizon": "--horizon", "v_limits": "--v-max", "w_limits": "--w-max",
    "state_lower/state_upper": "--bound", "integrator": "--integrator", "q": "--q", "r": "--r",
    "q_terminal": "--q-terminal", "goal_tolerance": "--goal-tolerance", "max_time": "--max-time",
    "goal": "--goal", "start": "--start", "preset": "--preset", "terminal_constraint": "--terminal/--free-end",
}


def _warn_not_reached(result: StabilizationResult) -> None:
    err = result.final_state - result.goal
    typer.echo(
        f"aeroprim: warning: goal not reached in {result.t[-1]:.4g} s: remaining error {result.final_error:.4g} "
        f"(x {err[0]:+.3g} m, y {err[1]:+.3g} m, beta {err[2]:+.3g} rad) > --goal-tolerance "
        f"{result.settings.goal_tolerance:.4g}; the demonstration is marked reached=false. Try --preset default, "
        "a longer --max-time or a looser --goal-tolerance.",
        err=True,
    )


@mpc_app.command("stabilize")
def stabilize_cmd(
    start: str = typer.Option("0,0,0", "--start", help="Start state x,y,beta (m, m, rad)."),
    goal: str = typer.Option("1.5,1.5,0", "--goal", help="Goal state x,y,beta (m, m, rad)."),
    preset: str = typer.Option("default", "--preset", help="Setup: default (reaches goals over the whole box: "
                               "horizon 30, terminal constraint) or paper (ref. [43]: horizon 10, Euler)."),
    dt: float | None = _DT,
    horizon: int | None = _HORIZON,
    v_max: float | None = _V_MAX,
    w_max: float | None = _W_MAX,
    bound: float | None = _BOUND,
    q: str | None = typer.Option(None, "--q", help="Diagonal state weight Q (preset: 1,5,0.1).",
                                 show_default=False),
    r: str | None = typer.Option(None, "--r", help="Diagonal input weight R (preset: 0.5,0.05).",
                                 show_default=False),
    q_terminal: str | None = typer.Option(None, "--q-terminal", show_default=False,
                                          help="Diagonal terminal weight (preset default 50,50,5; paper 0)."),
    integrator: str | None = _INTEGRATOR,
    terminal_constraint: bool | None = typer.Option(None, "--terminal/--free-end",
                                                    help="Terminal constraint x_N = goal, or a free end "
                                                         "(preset default: terminal; paper: free).",
                                                    show_default=False),
    goal_tolerance: float | None = typer.Option(None, "--goal-tolerance",
                                                help="Stop when ||x - goal|| <= this (preset: 0.01).",
                                                show_default=False),
    max_time: float | None = typer.Option(None, "--max-time", help="Stop after this many seconds (preset: 20).",
                                          show_default=False),
    out: Path | None = typer.Option(None, "--out", help="Save the run as an NPZ demonstration."),
    resolution: str = _RESOLUTION,
    force: bool = _FORCE,
    json_out: bool = _JSON,
) -> None:
    """Drive the UAV from START to GOAL (point stabilization, the paper's Figure 6)."""
    import numpy as np

    from aeroprim._checks import check_choice
    from aeroprim.control.mpc import save_demonstration, stabilize, stabilize_preset

    check_choice(resolution, "--resolution", _RESOLUTIONS)
    out = _out_target(out, force)
    fields = _common(dt, horizon, v_max, w_max, bound, integrator)
    for value, key, size, name in ((q, "q", 3, "--q"), (r, "r", 2, "--r"), (q_terminal, "q_terminal", 3,
                                                                            "--q-terminal")):
        if value is not None:
            fields[key] = tuple(parse_vector(value, name, size=size))
    for key, given in (("terminal_constraint", terminal_constraint), ("goal_tolerance", goal_tolerance),
                       ("max_time", max_time)):
        if given is not None:
            fields[key] = given
    with option_names(_OPTION_NAMES):
        settings = stabilize_preset(preset, **fields)
        check_mpc_size(settings.dt, settings.horizon, settings.max_time)
        result = stabilize(parse_vector(start, "--start", size=3), parse_vector(goal, "--goal", size=3), settings)
    path = save_demonstration(out, result, resolution=resolution) if out is not None else None
    if not result.reached:
        _warn_not_reached(result)
    summary = {
        "preset": preset,
        "steps": result.steps,
        "reached": result.reached,
        "time": float(result.t[-1]),
        "final_state": result.final_state,
        "final_error": result.final_error,
        "solve_ms_median": result.solve_ms_median,
        "solve_ms_max": result.solve_ms_max,
        "iterations_median": float(np.median(result.iterations)) if result.steps else None,
        "out": path,
    }
    if json_out:
        emit_json({**summary, "settings": settings.to_dict()})
    else:
        print_mapping(f"MPC point stabilization, preset {preset}", {k: v for k, v in summary.items()
                                                                   if k != "preset"}, state_units=_STATE_UNITS)


def _load_reference(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    import numpy as np

    from aeroprim._files import check_npz_file

    check_npz_file(path, "REFERENCE")
    try:
        with np.load(path, allow_pickle=False) as archive:
            if not hasattr(archive, "files"):
                raise DataError(f"{path}: expected an .npz archive with arrays t, y (and yd), got a .npy array")
            data = {k: archive[k] for k in archive.files}
    except DataError:
        raise
    except Exception as exc:
        raise DataError(f"{path}: not a readable NPZ archive: {type(exc).__name__}: {exc}") from None
    missing = [k for k in ("t", "y") if k not in data]
    if missing:
        raise DataError(f"{path}: expected arrays 't' and 'y' (and optionally 'yd'), missing {missing}")
    if "system" in data and str(data["system"]) != "uav2d":
        raise DataError(f"{path}: expected a uav2d trajectory, got system {str(data['system'])!r}")
    try:
        t, y = np.asarray(data["t"], dtype=np.float64), np.asarray(data["y"], dtype=np.float64)
        yd = np.asarray(data["yd"], dtype=np.float64) if "yd" in data else None
    except (TypeError, ValueError) as exc:
        raise DataError(f"{path}: arrays t, y, yd must be numeric ({exc})") from None
    return t, y, yd


@mpc_app.command("track")
def track_cmd(
    reference: Path = typer.Argument(..., help="NPZ with t (n,), y (n, 3) and optionally yd (n, 3)."),
    dt: float = _DT,
    horizon: int = _HORIZON,
    v_max: float = _V_MAX,
    w_max: float = _W_MAX,
    bound: float = _BOUND,
    integrator: str = _INTEGRATOR,
    start: str | None = typer.Option(None, "--start", help="Start state x,y,beta (default: the reference's)."),
    extra_time: float = typer.Option(0.0, "--extra-time", help="Seconds to keep flying after the reference ends."),
    goal_tolerance: float = typer.Option(1e-2, "--goal-tolerance",
                                         help="Reached when ||final state - reference end|| <= this."),
    out: Path | None = typer.Option(None, "--out", help="Save the flown trajectory as an NPZ demonstration."),
    resolution: str = _RESOLUTION,
    force: bool = _FORCE,
    json_out: bool = _JSON,
) -> None:
    """Follow the trajectory in REFERENCE with tracking MPC (the paper's Figure 9)."""
    import numpy as np

    from aeroprim._checks import check_choice, check_positive
    from aeroprim.control.mpc import TrackingSettings, save_demonstration, track_reference

    check_choice(resolution, "--resolution", _RESOLUTIONS)
    out = _out_target(out, force)
    t, y, yd = _load_reference(reference)
    with option_names(_OPTION_NAMES):
        settings = TrackingSettings(**_common(dt, horizon, v_max, w_max, bound, integrator), extra_time=extra_time)
    x0 = parse_vector(start, "--start", size=3) if start is not None else None
    check_mpc_size(settings.dt, settings.horizon, float(np.ptp(t)) + settings.extra_time if t.size else 0.0)
    result = track_reference(t, y, yd, settings, start=x0)
    path = save_demonstration(out, result, resolution=resolution) if out is not None else None
    goal = result.reference_states[-1]
    final_error = float(np.linalg.norm(result.states[-1] - goal))
    tolerance = check_positive(goal_tolerance, "--goal-tolerance")
    summary = {
        "steps": result.steps,
        "time": float(result.t[-1] - result.t[0]),
        "final_state": result.states[-1],
        "reference_end": goal,
        "final_error": final_error,
        "reached": final_error <= tolerance,
        "rmse": result.rmse,
        "max_error": result.max_error,
        "position_rmse": result.position_rmse,
        "max_position_error": result.max_position_error,
        "solve_ms_median": result.solve_ms_median,
        "solve_ms_max": result.solve_ms_max,
        "out": path,
    }
    if json_out:
        emit_json({**summary, "settings": settings.to_dict()})
    else:
        print_mapping("MPC tracking", summary, state_units=_STATE_UNITS)


def register(app: typer.Typer) -> None:
    """Add the ``mpc`` command group to ``app``."""
    app.add_typer(mpc_app, name="mpc")
