"""``aeroprim imitate`` (a demonstration file -> a primitive) and ``aeroprim rollout`` (a primitive -> a trajectory)."""

from __future__ import annotations

import io
import logging
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

import typer

from aeroprim._errors import ValidationError
from aeroprim.cli._feasibility import feasibility_entry
from aeroprim.cli._limits import check_duration, check_fit_size
from aeroprim.cli._names import library_path, preflight_name, resolve_primitive
from aeroprim.cli._output import check_finite_result, emit_json, parse_names, parse_vector, print_mapping
from aeroprim.cli._paths import check_output, commit_staged, staged_output, write_text_atomic

if TYPE_CHECKING:  # numpy and the primitives are imported when a command runs, not at start-up
    from aeroprim.primitives import FitResult

__all__ = ["register"]

log = logging.getLogger(__name__)

#: ``imitate`` warns when the relative imitation error of some dimension is above this (10%).
RELATIVE_RMSE_WARNING = 0.10

#: ``aeroprim.primitives.FORMULATIONS``, spelled out so that ``--help`` need not import numpy (a test compares).
FORMULATION_NAMES = ("ijspeert2013", "perk2022")


def imitation_summary(fit: FitResult) -> dict[str, Any]:
    """The imitation error of the stored primitive as plain data (also kept in the library's provenance)."""
    assert fit.rmse is not None and fit.max_error is not None and fit.relative_rmse is not None
    return {
        "fit": fit.method,
        "rmse": fit.rmse.tolist(),
        "max_error": fit.max_error.tolist(),
        "relative_rmse": fit.relative_rmse.tolist(),
        "error_of": "the stored primitive rolled out from its start at rest on the demonstration's times",
        "demo_start_velocity": None if fit.demo_start_velocity is None else fit.demo_start_velocity.tolist(),
        "forcing_rmse": None if fit.forcing_rmse is None else fit.forcing_rmse.tolist(),
        "fit_limits": fit.limits,
    }


def imitate(
    path: Path = typer.Argument(..., help="Demonstration: a PX4 ULog (.ulg), CSV or NPZ file; - (or /dev/stdin) "
                                "reads one piped in."),
    n_basis: int = typer.Option(30, "--n-basis", help="Number of basis functions."),
    formulation: str = typer.Option("ijspeert2013", help=f"DMP formulation: {', '.join(FORMULATION_NAMES)}."),
    fit_method: str = typer.Option(
        "trajectory", "--fit", help="Fit the rollout from rest (trajectory) or the forcing term (forcing)."
    ),
    velocity_weight: float = typer.Option(
        0.0, "--velocity-weight", help="trajectory fit: weight (s) of velocity errors beside position errors."
    ),
    within_limits: bool = typer.Option(
        True, "--within-limits/--ignore-limits",
        help="trajectory fit of a uav2d demonstration: keep the primitive within the vehicle's limits.",
    ),
    topic: str | None = typer.Option(None, help="ULog topic, e.g. vehicle_local_position."),
    fields: str | None = typer.Option(None, help="Comma-separated fields/columns to imitate (default: all)."),
    window: str | None = typer.Option(None, help="Time window start:end in seconds of the file's clock."),
    resample_hz: float | None = typer.Option(None, "--resample-hz", help="Resample to a uniform rate first."),
    nan_policy: str = typer.Option("refuse", "--nan-policy", help="NaN runs: refuse, drop or interpolate."),
    instance: int = typer.Option(0, help="ULog topic instance (multi-instance topics)."),
    allow_damaged: bool = typer.Option(False, "--allow-damaged",
                                       help="A truncated ULog: imitate its intact part (reported as a repair)."),
    system: str | None = typer.Option(None, help="Vehicle/system name recorded with the primitive (quadrotor: a "
                                      "PX4 log's x, y, z and yaw in RotorPy's ENU frame)."),
    name: str | None = typer.Option(None, help="Store the primitive in the maneuver library under this name."),
    library: Path | None = typer.Option(
        None, "--library", help="Library path (else $AEROPRIM_LIBRARY, else user dir)."
    ),
    out: Path | None = typer.Option(None, "--out", help="Also write the primitive to this .npz file."),
    force: bool = typer.Option(False, "--force", help="Let --out replace a file aeroprim did not write."),
    json_out: bool = typer.Option(False, "--json", help="Print one JSON object."),
) -> None:
    """Imitate a demonstration with a DMP and report the imitation error."""
    import numpy as np

    from aeroprim._checks import check_choice
    from aeroprim.io import detect_format, intended_goal, load_demonstration, load_px4_quadrotor
    from aeroprim.primitives import FIT_METHODS, FORMULATIONS, DMPParams, aim_at, fit_dmp, save_dmp

    check_choice(formulation, "formulation", FORMULATIONS)
    check_choice(fit_method, "--fit", FIT_METHODS)
    lib_path = library_path(library)
    target = None if out is None else check_output(out, "--out", force=force, library=lib_path)
    if name is not None:
        preflight_name(name, lib_path)
    field_list = None if fields is None else parse_names(fields, "--fields")
    from aeroprim.cli._stdin import demonstration_file, is_stdin

    with demonstration_file(path) as readable:  # `-` or /dev/stdin: what is piped in, within the size limit
        if system == "quadrotor" and topic is None and fields is None and detect_format(readable) == "ulog":
            demo = load_px4_quadrotor(readable, window=window, resample_hz=resample_hz, nan_policy=nan_policy,
                                      allow_damaged=allow_damaged)  # x, y, z, yaw in ENU; its frame in metadata
        else:
            demo = load_demonstration(readable, topic=topic, fields=field_list, window=window,
                                      resample_hz=resample_hz, nan_policy=nan_policy, instance=instance,
                                      allow_damaged=allow_damaged)
    label = "standard input" if is_stdin(path) else path.name
    params = DMPParams(n_basis=n_basis, formulation=formulation)  # type: ignore[arg-type]
    check_fit_size(demo.n_samples, demo.y.shape[1] if demo.y.ndim == 2 else 1, params.n_basis)
    intent = intended_goal(demo)
    aimed = intent is not None and intent.reached
    stored_system = system or demo.system or "unknown"
    from aeroprim.primitives import LIMIT_FIT_SYSTEMS

    limits = stored_system if within_limits and fit_method == "trajectory" and stored_system in LIMIT_FIT_SYSTEMS \
        else None
    # A run that reached its intended goal is fitted for that goal (the trajectory fit then arrives there at its
    # duration); the classic forcing fit is aimed there afterwards. Either way the error is the stored one's.
    fit = fit_dmp(demo.t, demo.y, demo.yd, demo.ydd, params=params, method=fit_method,  # type: ignore[arg-type]
                  velocity_weight=velocity_weight, state_names=demo.state_names, units=demo.units,
                  goal=intent.goal if aimed and fit_method == "trajectory" and intent is not None else None,
                  terminal_weight=1.0 if aimed and fit_method == "trajectory" else 0.0, limits=limits)
    if intent is not None and aimed and fit_method != "trajectory":
        fit = aim_at(fit, intent.goal)
    elif intent is not None and not aimed:
        typer.echo(f"aeroprim: warning: {label} did not reach its intended goal {intent.goal.tolist()} "
                   f"(ended {intent.miss:.4g} from it, tolerance {intent.tolerance:.4g}); the primitive ends where "
                   "the demonstration ended. Fly it again with `aeroprim mpc stabilize` (--preset default).",
                   err=True)
    assert fit.rmse is not None and fit.max_error is not None and fit.relative_rmse is not None
    worst = float(np.max(fit.relative_rmse))
    if worst > RELATIVE_RMSE_WARNING:
        typer.echo(f"aeroprim: warning: the imitation error is {100 * worst:.3g}% of the demonstration's range "
                   f"(above {100 * RELATIVE_RMSE_WARNING:.3g}%); try more basis functions (--n-basis) or a "
                   "shorter --window.", err=True)
    imitation = imitation_summary(fit)
    feasibility = feasibility_entry(fit.dmp, stored_system)
    with staged_output(target) as staged:  # the file and the library entry: both or neither
        if staged is not None:
            save_dmp(staged, fit.dmp, system=None if stored_system == "unknown" else stored_system)
        if name is not None:
            from aeroprim.library import open_library

            provenance: dict[str, Any] = {"source": str(path), "sha256": demo.sha256, "metadata": demo.metadata,
                                          "defects": [d.detail or d.kind for d in demo.report],
                                          "imitation": imitation}
            if intent is not None:
                provenance["intended_goal"] = {"goal": intent.goal.tolist(), "miss": intent.miss,
                                               "tolerance": intent.tolerance, "used": intent.reached}
            with open_library(lib_path) as lib:
                lib.add(name, fit.dmp, system=stored_system, provenance=provenance)
                try:  # the file's rename is the last step: if it fails, the new entry goes too
                    commit_staged(staged, target)
                except BaseException:
                    lib.remove(name)  # a new name (checked before any work): only this command's entry
                    raise
            log.info("stored %s in the library", name)
    result = {
        "name": name,
        "system": stored_system,
        "source": str(path),
        "sha256": demo.sha256,
        "n_samples": fit.n_samples,
        "duration": fit.dmp.duration,
        "n_basis": n_basis,
        "formulation": formulation,
        "state_names": list(fit.dmp.state_names),
        "units": list(fit.dmp.units),
        "start": fit.dmp.start,
        "goal": fit.dmp.goal,
        "intended_goal": None if intent is None else intent.goal,
        "end_point_miss": None if intent is None else intent.miss,
        **imitation,
        "feasibility": feasibility,
        "defects": len(demo.report),
        "repairs": [{"kind": d.kind, "field": d.field, "t_start": d.t_start, "t_end": d.t_end, "count": d.count,
                     "action": d.action, "detail": d.detail} for d in demo.report],
        "out": str(out) if out is not None else None,
    }
    if json_out:
        emit_json(result)
        return
    shown = {k: v for k, v in result.items() if k != "repairs"}
    lim = fit.limits
    shown["fit_limits"] = "not applied" if lim is None else (
        f"within {lim['system']} limits as fitted" if lim["rounds"] == 0 else
        f"constrained to the {lim['system']} limits ({lim['rounds']} convex program"
        f"{'s' if lim['rounds'] != 1 else ''}, {lim['status']})")
    print_mapping(f"imitation of {label}", {**shown, "feasibility": feasibility["summary"]},
                  state_units=fit.dmp.units)
    if name is None and out is None:  # nothing kept: say how, before the user asks simulate for it
        typer.echo("aeroprim: note: the primitive was not stored; give --name NAME to keep it in the library "
                   "(or --out FILE.npz)", err=True)
    if demo.report:
        _print_repairs(demo.report)


def _print_repairs(report: Any) -> None:
    """What was found in the demonstration and what was done about it, one row per defect."""
    from rich.table import Table

    from aeroprim.cli._output import console
    from aeroprim.cli._render import format_number

    table = Table(title="what was found in the demonstration and repaired")
    for col in ("defect", "field", "samples", "times (s)", "action"):
        table.add_column(col)
    for d in report:
        times = format_number(d.t_start) if d.t_start == d.t_end else \
            f"{format_number(d.t_start)} to {format_number(d.t_end)}"
        table.add_row(d.kind.replace("_", " "), d.field or "all", str(d.count), times, d.action)
    console.print(table)


def rollout(
    primitive: str = typer.Argument(
        ..., help="A primitive file (`aeroprim imitate --out`) or the name of one in the maneuver library."
    ),
    dt: float = typer.Option(0.01, help="Output step, s."),
    goal: str | None = typer.Option(None, help="New goal, comma-separated (SI units)."),
    start: str | None = typer.Option(None, help="New start, comma-separated."),
    duration: float | None = typer.Option(None, help="Temporal scaling: a new duration, s."),
    t_end: float | None = typer.Option(None, "--t-end", help="Roll out until this time, s (default: duration)."),
    out: Path | None = typer.Option(None, "--out", help="Write t, y, yd, ydd to this .npz or .csv file."),
    library: Path | None = typer.Option(
        None, "--library", help="Library path (else $AEROPRIM_LIBRARY, else user dir)."
    ),
    system: str | None = typer.Option(
        None, help="Vehicle whose limits the rollout is checked against (default: the library's record)."
    ),
    force: bool = typer.Option(False, "--force", help="Let --out replace a file aeroprim did not write."),
    json_out: bool = typer.Option(False, "--json", help="Print one JSON object."),
) -> None:
    """Roll a stored primitive out (optionally to a new goal, start or duration)."""
    import numpy as np

    from aeroprim.io import save_npz

    target = None if out is None else check_output(out, "--out", force=force, library=library_path(library),
                                                   suffixes=(".npz", ".csv"))
    dmp, _, rec = resolve_primitive(primitive, library)  # a stored name first, then a file
    span = check_duration(duration) if duration is not None else dmp.duration
    if t_end is not None:
        span = check_duration(t_end, "--t-end") if t_end > 0 else span
    if math.isfinite(dt) and dt > span:
        raise ValidationError(f"--dt: expected a step no longer than the rollout ({span:g} s), got {dt:g}")
    if rec is not None:
        system = system or rec.system
    else:  # a file: the vehicle it names (imitate --out records it)
        from aeroprim.cli._primitive_file import file_system

        system = system or file_system(primitive)
    g = None if goal is None else parse_vector(goal, "--goal", size=dmp.n_dims)
    y0 = None if start is None else parse_vector(start, "--start", size=dmp.n_dims)
    with np.errstate(over="ignore", invalid="ignore"):  # overflow is reported below as a DivergenceError
        r = dmp.rollout(dt=dt, goal=g, start=y0, duration=duration, t_end=t_end)
    assert r.yd is not None and r.ydd is not None
    check_finite_result({"y": r.y, "yd": r.yd, "ydd": r.ydd}, "rollout")
    if target is not None and out is not None and out.suffix == ".npz":
        save_npz(target, r.t, r.y, yd=r.yd, ydd=r.ydd, state_names=dmp.state_names, units=dmp.units)
    elif target is not None:
        header = ",".join(["t", *dmp.state_names, *(f"{n}_d" for n in dmp.state_names),
                           *(f"{n}_dd" for n in dmp.state_names)])
        buf = io.StringIO()
        np.savetxt(buf, np.column_stack([r.t, r.y, r.yd, r.ydd]), delimiter=",", header=header, comments="")
        write_text_atomic(target, buf.getvalue())
    result = {
        "n_steps": r.n_steps,
        "t_end": float(r.t[-1]),
        "start": r.y[0],
        "final": r.y[-1],
        "goal": r.goal,
        "final_velocity": r.yd[-1],
        "peak": r.y.max(axis=0),
        "trough": r.y.min(axis=0),
        "out": str(out) if out is not None else None,
        "feasibility": feasibility_entry(dmp, system, r),
    }
    if json_out:
        emit_json(result)
    else:
        print_mapping(f"rollout of {Path(primitive).name}",
                      {**result, "feasibility": result["feasibility"]["summary"]}, state_units=dmp.units)


def register(app: typer.Typer) -> None:
    """Add ``imitate`` and ``rollout`` to the ``aeroprim`` command."""
    app.command("imitate")(imitate)
    app.command("rollout")(rollout)
