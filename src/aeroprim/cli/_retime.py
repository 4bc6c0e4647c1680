"""``aeroprim library retime``: a stored primitive stretched (or shortened) in time, exactly, as a new revision."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import typer

from aeroprim._errors import ValidationError
from aeroprim.cli._output import emit_json, print_mapping

__all__ = ["add_commands"]


def retime_cmd(
    name: str = typer.Argument(..., help="Primitive name."),
    duration: float | None = typer.Option(None, "--duration", help="New duration, s."),
    factor: float | None = typer.Option(None, "--factor", help="Or: the duration times this factor (> 1 slower)."),
    new_name: str | None = typer.Option(None, "--name", help="Store under a new name (default: a new revision of "
                                        "NAME; the old one is kept)."),
    library: Path | None = typer.Option(None, "--library", help="Library path (else $AEROPRIM_LIBRARY, else the "
                                        "user data directory)."),
    json_out: bool = typer.Option(False, "--json", help="Print one JSON object."),
) -> None:
    """Retime a primitive: the same path at another speed (DMP temporal scaling is exact; speeds scale 1/k).

    A uav2d primitive that `certify --system uav2d` finds too fast to fly (its path turning faster than the
    vehicle can) is flown, and certified, once it is slow enough: certify names the duration.
    """
    from aeroprim._checks import check_positive
    from aeroprim.cli._feasibility import feasibility_entry
    from aeroprim.cli._limits import check_duration
    from aeroprim.library import open_library

    if (duration is None) == (factor is None):
        raise ValidationError("--duration/--factor: expected exactly one of them (the new duration in s, or a "
                              "factor on the old one)")
    with open_library(library) as lib:
        rec = lib.get(name)
        old = float(rec.dmp.duration)
        new = check_positive(duration, "--duration") if duration is not None else \
            old * check_positive(factor, "--factor")
        check_duration(new, "--duration" if duration is not None else "--factor")
        dmp = rec.dmp.with_(duration=new)
        note = {"retimed": {"from": name, "revision": rec.revision, "duration": old, "factor": new / old}}
        if new_name is None:
            stored = lib.update(name, dmp, metadata={**rec.metadata, **note})
        else:
            stored = lib.add(new_name, dmp, system=rec.system, provenance=rec.provenance,
                             metadata={**rec.metadata, **note})
    result: dict[str, Any] = {"name": stored.name, "revision": stored.revision, "from_revision": rec.revision,
                              "system": stored.system, "duration": new, "previous_duration": old, "factor": new / old,
                              **{"feasibility": feasibility_entry(dmp, stored.system)}}
    if json_out:
        emit_json(result)
    else:
        print_mapping(f"retimed {name}", {**result, "feasibility": result["feasibility"]["summary"]},
                      units={"duration": "s", "previous_duration": "s"})


def add_commands(library_app: typer.Typer) -> None:
    """Add ``retime`` to the ``library`` group (once; :mod:`aeroprim.cli._library` calls this)."""
    if "retime" not in {c.name for c in library_app.registered_commands}:
        library_app.command("retime")(retime_cmd)
