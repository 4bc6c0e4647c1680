"""``aeroprim library build`` (a library over a goal grid, on Dask) and ``aeroprim library coverage``."""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any

import typer

from aeroprim.cli._output import console, emit_json, print_mapping

__all__ = ["add_commands"]

log = logging.getLogger(__name__)

_LIBRARY_HELP = "Library path (else $AEROPRIM_LIBRARY, else the user data directory)."


def build_cmd(
    system: str = typer.Option("uav2d", "--system", help="Vehicle whose MPC flies the demonstrations (uav2d)."),
    goals: str = typer.Option(..., "--goals", help="Goal grid, e.g. x=-1.5:1.5:13,y=-1.5:1.5:13,beta=-3.14:3.14:8 "
                                                   "(name=low:high:count or name=value), or a .csv/.npz file."),
    starts: str | None = typer.Option(None, "--starts", help="Start grid or file, same forms (default: 0,0,0)."),
    n_basis: int = typer.Option(10, "--n-basis", help="Basis functions per primitive."),
    certify: bool = typer.Option(False, "--certify", help="Also store each primitive's contraction certificate."),
    library: Path | None = typer.Option(None, "--library", help=_LIBRARY_HELP),
    workers: int | None = typer.Option(None, "--workers", help="Worker processes of the local Dask cluster "
                                                              "(default: one per core)."),
    scheduler: str | None = typer.Option(None, "--scheduler", help="Use a running Dask scheduler, e.g. "
                                                                   "tcp://host:8786, instead."),
    json_out: bool = typer.Option(False, "--json", help="Print one JSON object (the build's summary)."),
) -> None:
    """Build a maneuver library over a grid of goals, in parallel on Dask; rerunning completes what is missing.

    Per goal: an MPC demonstration, its imitation, a feasibility check and (--certify) a certificate.
    """
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

    from aeroprim.cli._output import option_names
    from aeroprim.cli._render import format_duration
    from aeroprim.library import BuildSettings, build_library, parse_grid
    from aeroprim.systems import Unicycle2D

    with option_names({"system": "--system", "n_basis": "--n-basis", "workers": "--workers",
                       "scheduler": "--scheduler", "goals": "--goals", "starts": "--starts"}):
        settings = BuildSettings(system=system, n_basis=n_basis, certify=certify)
        names = Unicycle2D.state_names
        goal_points = parse_grid(goals, names, what="goals")
        start_points = None if starts is None else parse_grid(starts, names, what="starts")
        err = Console(stderr=True)
        with Progress(TextColumn("[bold]building"), BarColumn(), MofNCompleteColumn(),
                      TextColumn("{task.fields[failed]} failed"), TextColumn("{task.fields[rate]}"),
                      TimeRemainingColumn(), console=err, disable=not err.is_terminal, transient=False) as bar:
            task = bar.add_task("build", total=None, failed=0, rate="")

            def progress(done: int, failed: int, total: int) -> None:
                speed = bar.tasks[0].speed
                bar.update(task, completed=done, total=total, failed=failed,
                           rate="" if speed is None else f"{speed:.2f} tasks/s")

            result = build_library(goal_points, starts=start_points, settings=settings, library=library,
                                   workers=workers, scheduler=scheduler, progress=progress)
    summary = result.summary()
    if json_out:
        emit_json(summary)
        return
    shown: dict[str, Any] = {("wall_seconds" if k == "seconds" else k): v for k, v in summary.items()
                             if k not in ("failures", "stage_seconds")}
    shown["failures"] = ", ".join(f"{k} {v}" for k, v in sorted(result.failures.items())) or "none"
    shown["time per stage"] = ", ".join(f"{k} {format_duration(v)}" for k, v in result.stage_seconds.items())
    print_mapping(f"library build ({result.n_goals} goals)", shown)
    if not result.complete:
        console.print(f"{result.n_lost} task(s) could not finish; run the same command again to complete the build")


def coverage_cmd(
    system: str = typer.Option("uav2d", "--system", help="System of the primitives."),
    resolution: int = typer.Option(9, "--resolution", help="Test points per dimension across the goal box."),
    plot: Path | None = typer.Option(None, "--plot", help="Save a PNG of the grid (stored / failed / hull)."),
    force: bool = typer.Option(False, "--force", help="Replace an existing --plot file aeroprim did not write."),
    library: Path | None = typer.Option(None, "--library", help=_LIBRARY_HELP),
    json_out: bool = typer.Option(False, "--json", help="Print one JSON object."),
) -> None:
    """Which part of the goal box synthesis can reach: inside the hull of the feasible (stored) primitives."""
    from aeroprim.cli._names import library_path
    from aeroprim.cli._output import option_names
    from aeroprim.cli._paths import check_output
    from aeroprim.library import library_coverage, open_library

    target = None if plot is None else check_output(plot, "--plot", force=force, library=library_path(library),
                                                    suffixes=(".png",))
    with option_names({"resolution": "--resolution", "system": "--system"}), \
            open_library(library, readonly=True) as lib:
        report = library_coverage(lib, system, resolution=resolution)
    path = None
    if target is not None:
        from aeroprim.plotting import plot_coverage

        path = plot_coverage(report, target)
    summary = {**report.summary(), "plot": None if path is None else str(path)}
    if json_out:
        emit_json(summary)
        return
    shown = {k: v for k, v in summary.items() if k != "failures"}
    shown["failures"] = ", ".join(f"{k} {v}" for k, v in sorted(report.failures.items())) or "none"
    print_mapping(f"coverage of {system} goals", shown)


def add_commands(library_app: typer.Typer) -> None:
    """Add ``build`` and ``coverage`` to the ``library`` group (once; :mod:`aeroprim.cli._library` calls this)."""
    names = {c.name for c in library_app.registered_commands}
    if "build" not in names:
        library_app.command("build")(build_cmd)
    if "coverage" not in names:
        library_app.command("coverage")(coverage_cmd)
