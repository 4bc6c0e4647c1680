"""``aeroprim reproduce``: the paper's section 3 end to end, with figures, ``results.json`` and ``report.html``."""

from __future__ import annotations

import glob
import json
import os
import shutil
import socket
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING, Any

import typer

from aeroprim._interrupt import raise_if_interrupted
from aeroprim.cli._output import console, emit_json
from aeroprim.cli._paths import check_output_dir

if TYPE_CHECKING:  # the experiments and matplotlib are imported when the command runs, not at start-up
    from rich.table import Table

    from aeroprim.experiments import ReproduceResult

__all__ = ["register"]


def _measured_text(value: Any, unit: str) -> str:
    """A measured value with 4 significant digits, each element with its own unit where ``unit`` lists one per
    element (``"m, m, rad"``)."""
    from aeroprim._format import format_value
    from aeroprim.cli._render import format_number

    units = [u.strip() for u in unit.split(",")] if unit else []
    if isinstance(value, (list, tuple)) and value and all(isinstance(v, (int, float)) for v in value):
        if len(units) == len(value) > 1:
            return "(" + ", ".join(f"{format_number(v)} {u}".rstrip() for v, u in zip(value, units, strict=True)) + ")"
        return "(" + ", ".join(format_number(v) for v in value) + ")" + (f" {unit}" if unit else "")
    if isinstance(value, (int, float)):
        return f"{format_number(value)} {unit}".rstrip()
    return f"{format_value(value)} {unit}".rstrip()


def _summary_table(result: ReproduceResult, written: dict[str, Path]) -> Table:
    from rich.table import Table
    from rich.text import Text

    table = Table(title=f"aeroprim reproduce: {result.headline} "
                        f"({result.seconds:.1f} s, seed {result.seed}{', reduced' if result.reduced else ''})")
    table.add_column("figure", style="bold")
    table.add_column("status")
    table.add_column("paper says / measured")
    for key in result.figures:
        rows = [r for r in result.measured if r.figure == key]
        agree = sum(r.agrees for r in rows)
        lines = [Text.assemble(("ok", "green") if r.agrees else ("differs", "red"),
                               f" {r.claim}: {_measured_text(r.measured, r.unit)}") for r in rows]
        status = f"{written[key].name}" if key in written else "computed"
        counted = f"{agree}/{len(rows)} measured agree" if rows else "no measured claim"
        table.add_row(key, f"{status}, {counted}",
                      Text("\n").join(lines) if lines else "settings and by-construction rows only")
    return table


def _beyond_table(result: ReproduceResult, written: dict[str, Path]) -> Table | None:
    """aeroprim's own experiments, apart from the paper's figures (None when none was asked for)."""
    from rich.table import Table
    from rich.text import Text

    if not result.beyond:
        return None
    table = Table(title="Beyond the paper (aeroprim's own experiments; not in Perk & Inalhan 2022, not counted "
                        "above)")
    table.add_column("entry", style="bold")
    table.add_column("measured")
    for key, outcome in result.beyond.items():
        if outcome.skipped:
            table.add_row(key, Text.assemble(("skipped", "yellow"), f": {outcome.skipped}"))
            continue
        lines = [f"{r.quantity}: {_measured_text(r.value, r.unit)}" for r in outcome.rows]
        status = written[key].name if key in written else "computed"
        table.add_row(f"{key}\n{status}", "\n".join(lines))
    return table


def _print_failures(data: dict[str, Any]) -> None:
    """Every certificate or tube that failed, with its reason (as at the top of report.html)."""
    from aeroprim.experiments.reproduce import failures

    failed = failures(data)
    if failed:
        console.print(f"{len(failed)} certificate(s) or tube(s) failed:", style="yellow")
        for name, why in failed:
            console.print(f"  - {name}: {why}", highlight=False)


def _move_in(stage: Path, out: Path) -> None:
    """Move every finished output from ``stage`` into ``out`` (atomic renames; ``results.json`` last)."""
    out.mkdir(exist_ok=True)
    for p in sorted(stage.iterdir(), key=lambda q: (q.name == "results.json", q.name)):
        os.replace(p, out / p.name)


def _stage_prefix(out: Path) -> str:
    """Temporary folders of a run are ``.<out>.partial-<host>-<pid>-<random>``: whose they are is in the name."""
    host = "".join(c if c.isalnum() else "_" for c in socket.gethostname())[:40] or "host"
    return f".{out.name}.partial-{host}-"


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's live process
        return True
    return True


def remove_stale_stages(out: Path) -> list[Path]:
    """Remove the temporary folders beside ``out`` that a killed run left (SIGKILL, power loss).

    Only folders named by :func:`_stage_prefix` for this host whose process is gone are removed; a running
    ``reproduce`` (or one on another machine sharing the folder) keeps its own. Returns what was removed.
    """
    prefix = _stage_prefix(out)
    removed = []
    for path in out.absolute().parent.glob(f"{glob.escape(prefix)}*"):
        pid_text = path.name[len(prefix):].split("-", 1)[0]
        if path.is_dir() and not path.is_symlink() and pid_text.isdigit() and not _alive(int(pid_text)):
            shutil.rmtree(path, ignore_errors=True)
            removed.append(path)
    return removed


def _run(out: Path, only: str | None, seed: int, reduced: bool, as_json: bool,
         px4_log: Path | None = None) -> dict[str, Any]:
    """Reproduce into a temporary folder beside ``out``; move the outputs in only when all are complete.

    An interrupted or failed run leaves ``out`` exactly as it was (the temporary folder is removed); files
    of yours in ``out`` that are not outputs of this run stay.
    """
    check_output_dir(out, "--out")
    removed = remove_stale_stages(out)
    if removed:
        typer.echo(f"aeroprim: removed {len(removed)} unfinished output folder(s) of an earlier run that was killed: "
                   f"{', '.join(p.name for p in removed)}", err=True)
    stage = Path(tempfile.mkdtemp(dir=out.absolute().parent, prefix=_stage_prefix(out) + f"{os.getpid()}-"))
    try:
        data, result, written = _compute(stage, out, only, seed, reduced, px4_log)
        raise_if_interrupted()
        _move_in(stage, out)
    finally:
        shutil.rmtree(stage, ignore_errors=True)
    if not as_json:
        if result.figures:
            console.print(_summary_table(result, written))
        _print_failures(data)
        beyond = _beyond_table(result, written)
        if beyond is not None:
            console.print(beyond)
        console.print(f"wrote {len(written)} figures, {out / 'results.json'} and {out / 'report.html'}")
    return data


def _compute(stage: Path, out: Path, only: str | None, seed: int, reduced: bool,
             px4_log: Path | None = None) -> tuple[dict[str, Any], ReproduceResult, dict[str, Path]]:
    from rich.console import Console
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    from aeroprim.experiments import reproduce
    from aeroprim.plotting import save_figures, write_report

    err = Console(stderr=True)
    library = stage / "library.sqlite"
    with Progress(TextColumn("[progress.description]{task.description}"), BarColumn(), TimeElapsedColumn(),
                  console=err, transient=True) as bar:
        task = bar.add_task("reproduce", total=1)

        def progress(description: str, completed: int, total: int) -> None:
            bar.update(task, description=description, completed=completed, total=total)

        result = reproduce(only=only, seed=seed, reduced=reduced, library_path=library, progress=progress,
                           px4_log=px4_log)
        bar.update(task, description="drawing figures")
        written = save_figures(result, stage, on_figure=lambda k: bar.update(task, description=f"drawing {k}"))
        data = result.to_dict()
        data["outputs"] = {  # where they will be once moved in
            "figures": {k: str(out / p.name) for k, p in written.items()},
            "results": str(out / "results.json"),
            "report": str(out / "report.html"),
            "library": str(out / library.name) if library.exists() else None,
        }
        (stage / "results.json").write_text(json.dumps(data, indent=2, allow_nan=False) + "\n", encoding="utf-8")
        write_report(data, written, stage / "report.html")
        bar.update(task, description="done")
    return data, result, {k: out / p.name for k, p in written.items()}


def register(app: typer.Typer) -> None:
    """Add ``aeroprim reproduce`` to ``app``."""

    @app.command("reproduce")
    def reproduce_cmd(
        out: Path = typer.Option(Path("out"), "--out", help="Folder for the PNGs, results.json, report.html "
                                                             "and the maneuver library library.sqlite."),
        only: str | None = typer.Option(None, "--only", help="Comma-separated figures, e.g. fig6,fig8, or "
                                                             "'beyond' / beyond_quadrotor_hop (default: all of "
                                                             "fig4, fig6-fig12 and the beyond-the-paper entries)."),
        seed: int = typer.Option(0, "--seed", help="Seed of PI^2 exploration and Monte-Carlo checks."),
        reduced: bool = typer.Option(False, "--reduced", help="Small sizes (quick check; not the paper's "
                                                              "protocol)."),
        as_json: bool = typer.Option(False, "--json", help="Print the results object as one JSON object."),
        px4_log: Path | None = typer.Option(None, "--px4-log", help="PX4 ULog with the hop flown beyond the paper "
                                                                   "(default: $AEROPRIM_PX4_LOG or "
                                                                   "../shared/data/px4/sample_px4_events.ulg)."),
    ) -> None:
        """Reproduce the paper's section 3 (Figures 4, 6-12): figures, agreement table, certificates; then
        aeroprim's own quadrotor experiments beyond the paper, reported apart."""
        data = _run(out, only, seed, reduced, as_json, px4_log)
        if as_json:
            emit_json(data)
