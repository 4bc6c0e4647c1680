"""``aeroprim library list|show|remove|export|import``, ``aeroprim combine``, ``synthesize`` and ``sequence``."""

from __future__ import annotations

import hashlib
import logging
from pathlib import Path
from typing import Any

import typer

from aeroprim._errors import DuplicateNameError, IncompatibleError, ValidationError
from aeroprim._format import format_exact
from aeroprim.cli._feasibility import feasibility_entry
from aeroprim.cli._limits import check_duration
from aeroprim.cli._names import library_path
from aeroprim.cli._output import console, emit_json, parse_vector, print_mapping
from aeroprim.cli._paths import check_output

__all__ = ["register"]

log = logging.getLogger(__name__)

_LIBRARY_HELP = "Library path (else $AEROPRIM_LIBRARY, else the user data directory)."

library_app = typer.Typer(help="The maneuver library: list, show, remove, export, import, build, coverage, retime.",
                          no_args_is_help=True)


def _lib_opt() -> Any:
    return typer.Option(None, "--library", help=_LIBRARY_HELP)


def _json_opt() -> Any:
    return typer.Option(False, "--json", help="Print one JSON object.")


def _duration(text: str | None) -> float | str | None:
    if text is None or text in ("max", "min", "weighted"):
        return text
    from aeroprim._checks import check_positive

    try:
        value = float(text)
    except ValueError:
        raise ValidationError(f"--duration: expected seconds, 'max', 'min' or 'weighted', got {text!r}") from None
    return check_duration(check_positive(value, "--duration"))


def _minute(created: str | None) -> str:
    """``2026-12-21T19:20:57.4+00:00`` as ``2026-12-21 19:20`` (stored times are UTC; --json has them whole)."""
    return (created or "")[:16].replace("T", " ")


@library_app.command("list")
def list_cmd(
    system: str | None = typer.Option(None, help="Only primitives of this system, e.g. uav2d."),
    library: Path | None = _lib_opt(),
    json_out: bool = _json_opt(),
) -> None:
    """List the primitives (latest revisions) and sequences in the library."""
    from aeroprim.library import open_library

    with open_library(library, readonly=True) as lib:
        prims = [r.summary() for r in lib.list(system)]
        seqs = [s.summary() for s in lib.list_sequences(system)]
        path = lib.path
    if json_out:
        emit_json({"library": str(path), "primitives": prims, "sequences": seqs})
        return
    from rich.table import Table

    table = Table(title=f"maneuver library {path}")
    for col in ("name", "rev", "system", "goal", "duration", "bases", "created (UTC)"):
        table.add_column(col, no_wrap=col in ("rev", "duration", "created (UTC)"))
    for p in prims:
        goal = ", ".join(f"{v:.4g}" for v in p["goal"])
        table.add_row(p["name"], str(p["revision"]), p["system"], goal, f"{p['duration']:.4g} s",
                      str(p["n_basis"]), _minute(p["created"]))
    for s in seqs:
        table.add_row(s["name"], str(s["revision"]), s["system"], "sequence: " + " -> ".join(
            q["name"] for q in s["parts"]), "", "", _minute(s["created"]))
    console.print(table)


@library_app.command("show")
def show_cmd(
    name: str = typer.Argument(..., help="Primitive or sequence name."),
    revision: int | None = typer.Option(None, help="An older revision (default: the latest)."),
    history: bool = typer.Option(False, "--history", help="Also list every revision (a table; --json: a list)."),
    plot: Path | None = typer.Option(None, "--plot", help="With --history: save a PNG of the learning curves "
                                     "(PI^2 cost and exploration noise per update, per revision)."),
    force: bool = typer.Option(False, "--force", help="Replace an existing --plot file aeroprim did not write."),
    library: Path | None = _lib_opt(),
    json_out: bool = _json_opt(),
) -> None:
    """Show one primitive (or sequence) with its provenance, learning history and certificate."""
    from aeroprim.library import open_library

    target = None
    if plot is not None:
        if not history:
            raise ValidationError("--plot: expected --history as well (the figure shows the revisions' learning)")
        target = check_output(plot, "--plot", force=force, library=library_path(library), suffixes=(".png",))
    learned: list[tuple[int, Any]] = []
    with open_library(library, readonly=True) as lib:
        if name in lib and name not in lib.names():
            if target is not None:
                raise ValidationError(f"--plot: {name} is a sequence; sequences are not learned, nothing to plot")
            info: dict[str, Any] = lib.get_sequence(name).summary()
        else:
            rec = lib.get(name, revision)
            info = {**rec.summary(), "learning": rec.learning, "certificate": rec.certificate,
                    "feasibility": feasibility_entry(rec.dmp, rec.system)}
            if history:
                revs = lib.history(name)
                info["history"] = [{"revision": r.revision, "created": r.summary()["created"],
                                    "has_learning": r.learning is not None} for r in revs]
                learned = [(r.revision, r.learning) for r in revs if r.learning is not None]
    path = None
    if target is not None:
        from aeroprim.plotting import learned_revisions, plot_history

        if not learned_revisions(learned):
            raise ValidationError(f"--plot: no revision of {name} was learned ('aeroprim learn {name}' makes one); "
                                  "nothing to plot")
        from aeroprim.cli._paths import staged_output

        with staged_output(target) as tmp:
            plot_history(name, learned, tmp, tuple(info.get("state_names") or ()))  # type: ignore[arg-type]
        path = target
        if not json_out:
            typer.echo(f"aeroprim: wrote the learning history of {name} to {path}", err=True)
    if json_out:
        emit_json(info if path is None else {**info, "plot": str(path)})
    else:
        shown = {k: v for k, v in info.items() if k != "history"}
        if "feasibility" in shown:
            shown["feasibility"] = shown["feasibility"]["summary"]
        units = shown.get("units") if isinstance(shown.get("units"), (list, tuple)) else None
        print_mapping(f"{name}", shown, state_units=units)
        if "history" in info:
            _print_history(name, info["history"], dict(learned))


def _print_history(name: str, rows: list[dict[str, Any]], learning: dict[int, Any]) -> None:
    """The revisions as a table: when, and for learned ones, updates and the cost before -> after."""
    from rich.table import Table

    from aeroprim.cli._render import format_number

    table = Table(title=f"revisions of {name}")
    for col in ("revision", "created (UTC)", "learning (PI^2)"):
        table.add_column(col)
    for h in rows:
        learned = learning.get(h["revision"])
        text = "no"
        if learned:
            text = (f"{learned.get('n_updates', len(learned.get('costs', [])))} updates from rev "
                    f"{learned.get('from_revision', '?')}, cost {format_number(learned['initial_cost'])} -> "
                    f"{format_number(learned['final_cost'])}") if "initial_cost" in learned else "yes"
        table.add_row(str(h["revision"]), _minute(h["created"]), text)
    console.print(table)


@library_app.command("remove")
def remove_cmd(
    name: str = typer.Argument(..., help="Primitive or sequence name."),
    library: Path | None = _lib_opt(),
    json_out: bool = _json_opt(),
) -> None:
    """Remove a primitive or sequence with all its revisions."""
    from aeroprim.library import open_library

    with open_library(library) as lib:
        lib.remove(name)
        left = len(lib)
    if json_out:
        emit_json({"removed": name, "primitives_left": left})
    else:
        console.print(f"removed {name} ({left} primitive(s) left)")


@library_app.command("export")
def export_cmd(
    name: str = typer.Argument(..., help="Primitive name."),
    out: Path = typer.Argument(..., help="Target .npz file."),
    revision: int | None = typer.Option(None, help="An older revision (default: the latest)."),
    library: Path | None = _lib_opt(),
    force: bool = typer.Option(False, "--force", help="Replace OUT even if aeroprim did not write it."),
    json_out: bool = _json_opt(),
) -> None:
    """Export one primitive to a versioned .npz file for sharing."""
    from aeroprim.library import export_primitive, open_library

    target = check_output(out, "OUT", force=force, library=library_path(library))
    with open_library(library, readonly=True) as lib:
        rec = lib.get(name, revision)
    path = export_primitive(rec, target)
    result = {"name": name, "revision": rec.revision, "path": str(path),
              "sha256": hashlib.sha256(path.read_bytes()).hexdigest()}
    if json_out:
        emit_json(result)
    else:
        print_mapping(f"exported {name}", result)


@library_app.command("import")
def import_cmd(
    path: Path = typer.Argument(..., help="A file from `aeroprim library export` or `aeroprim imitate --out`."),
    name: str | None = typer.Option(None, help="Store under this name (default: the exported one)."),
    library: Path | None = _lib_opt(),
    json_out: bool = _json_opt(),
) -> None:
    """Import a primitive exported from another library."""
    from aeroprim.cli._primitive_file import read_record
    from aeroprim.library import open_library

    rec = read_record(path)
    meta = {**rec.metadata, "imported_from": {
        "path": str(path), "sha256": hashlib.sha256(path.read_bytes()).hexdigest(), "name": rec.name,
        "revision": rec.revision, "created": None if rec.created is None else rec.created.isoformat()}}
    with open_library(library) as lib:
        try:
            stored = lib.add(name or rec.name, rec.dmp, system=rec.system, provenance=rec.provenance,
                             learning=rec.learning, certificate=rec.certificate, metadata=meta)
        except DuplicateNameError as exc:
            raise DuplicateNameError(f"{exc}; pass --name NEW to import it under another name") from None
    result = {"name": stored.name, "revision": stored.revision, "system": stored.system, "source": str(path)}
    if json_out:
        emit_json(result)
    else:
        print_mapping(f"imported {stored.name}", result)


def combine(
    names: list[str] = typer.Argument(..., help="Two or more stored primitives."),
    alpha: str | None = typer.Option(None, help="Weights, comma-separated, each > 0, summing to 1, e.g. 0.25,0.75 "
                                                "(default: equal weights, 1/n each)."),
    name: str = typer.Option(..., help="Store the combination under this name."),
    duration: str = typer.Option("weighted", help="Common duration of primitives of different durations: max, "
                                                 "min, weighted (alpha-weighted mean, as synthesize) or seconds."),
    library: Path | None = _lib_opt(),
    json_out: bool = _json_opt(),
) -> None:
    """Combine stored primitives in parallel (eq. 25) and store the result."""
    import numpy as np

    from aeroprim.library import open_library
    from aeroprim.primitives import combine_parallel

    if len(names) < 2:
        raise ValidationError(f"NAMES: a parallel combination needs two or more primitives, got {len(names)} "
                              f"({', '.join(names)}); a single one would only be a copy")
    if len(set(names)) != len(names):
        raise ValidationError(f"NAMES: each primitive once, got {', '.join(names)} (raise its weight instead)")
    n = len(names)
    a = parse_vector(alpha, "--alpha", size=n) if alpha is not None else np.full(n, 1.0 / n)
    with open_library(library) as lib:
        recs = [lib.get(n) for n in names]
        systems = sorted({r.system for r in recs})
        if len(systems) > 1:
            raise IncompatibleError(f"names: primitives of different systems {systems} cannot be combined")
        dmp = combine_parallel([r.dmp for r in recs], a, duration=_duration(duration))  # type: ignore[arg-type]
        prov = {"combined_from": [{"name": r.name, "revision": r.revision} for r in recs], "alpha": a,
                "method": "parallel (eq. 25)"}
        stored = lib.add(name, dmp, system=systems[0], provenance=prov)
    feasibility = feasibility_entry(dmp, stored.system)
    result = {"name": stored.name, "system": stored.system, "parts": names, "alpha": a, "goal": dmp.goal,
              "start": dmp.start, "duration": dmp.duration, "feasibility": feasibility}
    if json_out:
        emit_json(result)
    else:
        print_mapping(f"combined {' + '.join(names)} -> {name}", {**result, "feasibility": feasibility["summary"]},
                      state_units=dmp.units)


def _state_names(lib: Any, system: str, n_dims: int) -> tuple[str, ...]:
    """State names of the system's primitives (from one of them), or s0, s1, ... when there are none."""
    table = lib.goal_table(system, n_dims=n_dims)
    names = tuple(lib.get(table.names[0]).dmp.state_names) if table.names else ()
    return names if len(names) == n_dims else tuple(f"s{i}" for i in range(n_dims))


def _hull_dims(text: str, state_names: tuple[str, ...]) -> list[int]:
    dims = []
    for part in (p.strip() for p in text.split(",") if p.strip()):
        if part in state_names:
            dims.append(state_names.index(part))
        elif part.isdigit() and int(part) < len(state_names):
            dims.append(int(part))
        else:
            raise ValidationError(f"--hull: expected state names among {', '.join(state_names)} (or indices "
                                  f"0..{len(state_names) - 1}), got {part!r}")
    if not dims:
        raise ValidationError(f"--hull: expected at least one state name, got {text!r}")
    return dims


def _cli_hull_error(exc: Any, state_names: tuple[str, ...]) -> Exception:
    """The library's :class:`OutsideHullError` in the command line's terms (options, state names)."""
    over = ",".join(state_names[d] for d in exc.dims)
    vertices = ", ".join(f"{n} ({', '.join(f'{v:.4g}' for v in vtx)})"
                         for n, vtx in zip(exc.names[:6], exc.vertices[:6], strict=False))
    more = f" and {len(exc.names) - 6} more" if len(exc.names) > 6 else ""
    nearest = format_exact(exc.nearest)  # read back, it is inside: the hull test allows 1e-9 of the scale
    return type(exc)(
        f"--goal {','.join(f'{v:.4g}' for v in exc.goal)}: outside the convex hull over {over} of the library's "
        f"goals (spanned by {vertices}{more}). The nearest goal inside is --goal {nearest}; or pass "
        f"--extrapolate to go to the requested goal by goal scaling, or choose the dimensions with --hull.",
        goal=exc.goal, low=exc.low, high=exc.high, vertices=exc.vertices, names=exc.names, nearest=exc.nearest,
        dims=exc.dims,
    )


def _quadrotor_outcome(res: Any, dt: float) -> tuple[Any, dict[str, Any] | None]:
    """``(state at the duration, feasibility)`` of a synthesized quadrotor maneuver as flown (the lazy sum of its
    parts' flat outputs), or ``(None, None)`` when its dimensions are not a quadrotor's."""
    from aeroprim.sim import maneuver_feasibility

    try:
        maneuver = res.maneuver(dt)
    except ValidationError:
        return None, None
    t, flat = maneuver.table()
    final = flat[min(round(res.dmp.duration / dt), t.size - 1), 0]
    return final, maneuver_feasibility(maneuver).to_dict()


def synthesize_cmd(
    system: str | None = typer.Option(None, help="System of the primitives to combine, e.g. uav2d (default: the "
                                      "library's, when all its primitives are for one system)."),
    goal: str = typer.Option(..., help="Requested goal, comma-separated (SI units, radians)."),
    name: str | None = typer.Option(None, help="Store the new maneuver under this name."),
    extrapolate: bool = typer.Option(False, "--extrapolate", help="Allow a goal outside the library's hull."),
    hull: str | None = typer.Option(None, "--hull", help="State names (or indices) the hull test runs over, "
                                    "e.g. x,y,beta (default: x,y for uav2d, x,y,z for quadrotor, all others).",
                                    show_default=False),
    method: str | None = typer.Option(None, "--method", help="Weights: nearest (NNLS, nearest primitives first) "
                                      "or simplex (the Delaunay simplex holding the goal). Default: simplex for "
                                      "quadrotor, nearest for the others.", show_default=False),
    dt: float = typer.Option(0.01, help="Step of the reported rollout, s."),
    library: Path | None = _lib_opt(),
    json_out: bool = _json_opt(),
) -> None:
    """Synthesize a maneuver to a new goal from the library (convex weights of stored primitives)."""
    from aeroprim._checks import check_choice
    from aeroprim.library import OutsideHullError, open_library, synthesize

    g = parse_vector(goal, "--goal")
    if method is not None:
        check_choice(method, "--method", ("nearest", "simplex"))
    with open_library(library) as lib:
        if system is None:
            found = lib.systems()
            if len(found) != 1:
                raise ValidationError("--system: expected the system to synthesize for; the library holds "
                                      + (f"primitives of {', '.join(found)}" if found else "no primitives"))
            system = found[0]
        quad = system == "quadrotor"
        names_of = _state_names(lib, system, g.size)
        dims = None if hull is None else _hull_dims(hull, names_of)
        try:
            # a quadrotor maneuver as RotorPy flies it: the parts' exact flat outputs summed, not rolled out again
            res = synthesize(lib, g, system=system, extrapolate=extrapolate, dt=dt, dims=dims, rollout=not quad,
                             method=method)  # type: ignore[arg-type]
        except OutsideHullError as exc:
            raise _cli_hull_error(exc, names_of) from None
        if name is not None:
            prov = {"synthesized_from": [{"name": n, "revision": r} for n, r in zip(res.names, res.revisions,
                                                                                     strict=True)],
                    "alpha": res.alpha, "requested_goal": g, "residual": res.residual,
                    "extrapolated": res.extrapolated, "method": res.method}
            lib.add(name, res.dmp, system=system, provenance=prov)
        final, feasibility = _quadrotor_outcome(res, dt) if quad else (None, None)
        if final is None or feasibility is None:
            ro = res.rollout if res.rollout is not None else res.dmp.rollout(dt)
            final, feasibility = ro.y[-1], feasibility_entry(res.dmp, system, ro)
    result = {"name": name, "system": system, "goal": g, "parts": list(res.names), "alpha": res.alpha,
              "combined_goal": res.combined_goal, "residual": res.residual, "extrapolated": res.extrapolated,
              "hull": [names_of[d] for d in res.dims], "n_candidates": res.n_candidates, "method": res.method,
              "duration": res.dmp.duration, "final": final, "feasibility": feasibility}
    if json_out:
        emit_json(result)
    else:
        print_mapping(f"synthesized maneuver to {', '.join(f'{v:.4g}' for v in g)}",
                      {**result, "feasibility": result["feasibility"]["summary"]}, state_units=res.dmp.units)


def sequence(
    names: list[str] = typer.Argument(..., help="Stored primitives, in the order they run."),
    name: str = typer.Option(..., help="Store the sequence under this name."),
    blend: float = typer.Option(0.0, help="Blending window at each junction, s."),
    dt: float = typer.Option(0.01, help="Step of the stitched rollout, s."),
    library: Path | None = _lib_opt(),
    json_out: bool = _json_opt(),
) -> None:
    """Chain stored primitives serially (state handed over) and store the sequence by reference.

    Stored: the parts, pinned to their current revisions, and the blending window (not a new primitive).
    """
    from aeroprim.library import open_library
    from aeroprim.primitives import serial_combine

    with open_library(library) as lib:
        recs = [lib.get(n) for n in names]
        res = serial_combine([r.dmp for r in recs], dt=dt, blend=blend)
        lib.add_sequence(name, names, blend=res.blend, metadata={"dt": dt})
    dy, dyd, ydd = res.junction_jumps()
    result = {"name": name, "parts": names, "revisions": [r.revision for r in recs], "blend": res.blend,
              "duration": float(res.t[-1]), "junction_times": res.t[res.junctions], "start": res.y[0],
              "final": res.y[-1], "max_step_y": dy, "max_step_yd": dyd, "max_step_ydd": ydd}
    if json_out:
        emit_json(result)
    else:
        from aeroprim.cli._render import format_number

        units = tuple(recs[0].dmp.units)
        times = [float(v) for v in result["junction_times"]]
        shown = dict(result)
        for key, per in (("max_step_y", ""), ("max_step_yd", "/s"), ("max_step_ydd", "/s^2")):
            # one value per junction: the largest change over the states, each in its own unit (+ per)
            shown[key] = ", ".join(f"{format_number(v)} at {format_number(t)} s" for v, t in
                                   zip(result[key], times, strict=True)) + f" ({', '.join(u + per for u in units)})" \
                if times else "no junction"
        print_mapping(f"sequence {name}", shown, state_units=units)


def register(app: typer.Typer) -> None:
    """Add ``library`` (sub-commands, with ``build`` and ``coverage`` from :mod:`aeroprim.cli._build`),
    ``combine``, ``synthesize`` and ``sequence``."""
    from aeroprim.cli._build import add_commands
    from aeroprim.cli._retime import add_commands as add_retime

    add_commands(library_app)
    add_retime(library_app)
    app.add_typer(library_app, name="library")
    app.command("combine")(combine)
    app.command("synthesize")(synthesize_cmd)
    app.command("sequence")(sequence)
