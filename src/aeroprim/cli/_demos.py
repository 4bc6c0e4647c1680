"""``aeroprim demos list`` and ``aeroprim demos segment``: what is in a flight log, and where its maneuvers are."""

from __future__ import annotations

from dataclasses import asdict
from pathlib import Path
from typing import TYPE_CHECKING, Any

import typer

from aeroprim._errors import UnknownNameError
from aeroprim.cli._output import console, emit_json, print_mapping

if TYPE_CHECKING:  # the readers (numpy, pyulog) are imported when a command runs, not at start-up
    from aeroprim.io import TopicInfo

__all__ = ["register"]

demos_app = typer.Typer(
    help="Inspect demonstration files (PX4 ULog, CSV, NPZ) and find maneuvers in them.", no_args_is_help=True
)

_JSON = typer.Option(False, "--json", help="Print one JSON object.")


def _topic_json(topic: TopicInfo, detailed: bool) -> dict[str, Any]:
    out: dict[str, Any] = {
        "name": topic.name,
        "instance": topic.instance,
        "n_samples": topic.n_samples,
        "t_start": topic.t_start,
        "t_end": topic.t_end,
        "duration": topic.duration,
        "rate_hz": topic.rate_hz,
        "n_non_monotonic": topic.n_non_monotonic,
        "derived": list(topic.derived),
        "nan_counts": topic.nan_counts,
    }
    out["fields"] = [asdict(f) for f in topic.fields] if detailed else [f.name for f in topic.fields]
    return out


@demos_app.command("list")
def list_cmd(
    log: Path = typer.Argument(..., help="A PX4 ULog file."),
    topic: str | None = typer.Option(None, "--topic", help="Show this topic's fields in detail."),
    json_out: bool = _JSON,
) -> None:
    """List the topics of a ULog file: instances, fields, rates, time spans (s since log start), NaN counts."""
    from rich import box
    from rich.table import Table

    from aeroprim.cli._render import format_number
    from aeroprim.io import summarize_ulog

    summary = summarize_ulog(log)
    topics = summary.topics
    if topic is not None:
        topics = tuple(t for t in topics if t.name == topic)
        if not topics:
            names = sorted({t.name for t in summary.topics})
            raise UnknownNameError(f"--topic: {topic!r} is not in {log}; topics with data: {', '.join(names)}")
    head = {
        "file": summary.source,
        "sha256": summary.sha256,
        "size": summary.size,
        "start_timestamp_us": summary.start_timestamp_us,
        "duration": summary.duration,
        "sys_name": summary.info.get("sys_name"),
        "ver_hw": summary.info.get("ver_hw"),
        "damage": summary.damage,
        "n_dropouts": len(summary.dropouts),
    }
    if json_out:
        emit_json(
            {
                **head,
                "time_origin": "ulog.start_timestamp",
                "dropouts": [{"t": t, "duration": d} for t, d in summary.dropouts],
                "topics": [_topic_json(t, topic is not None) for t in topics],
            }
        )
        return
    print_mapping(f"ULog {log}", head, units={"size": "B", "start_timestamp_us": "us (of the log's clock)"})
    if topic is None:
        table = Table(title="topics (times in s since log start; name #N: instance N)", box=box.SIMPLE_HEAD,
                      pad_edge=False, collapse_padding=True)
        rows = [(t.name + (f" #{t.instance}" if t.instance else ""), str(t.n_samples),
                 format_number(t.rate_hz) if t.n_samples > 1 else "-", format_number(t.t_start),
                 format_number(t.t_end), str(len(t.fields) + len(t.derived)), str(len(t.nan_counts)))
                for t in topics]
        table.add_column("topic", overflow="fold")  # long names wrap; the numbers never do
        for col in ("samples", "Hz", "from s", "to s", "fields", "NaN"):
            table.add_column(col, justify="right", no_wrap=True)
        for row in rows:
            table.add_row(*row)
        console.print(table)
        return
    for t in topics:
        table = Table(
            title=f"{t.name} instance {t.instance}: {t.n_samples} samples, {t.rate_hz:.4g} Hz, "
            f"{t.t_start:.3f}..{t.t_end:.3f} s"
        )
        for col in ("field", "type", "unit", "NaN/inf", "min", "max"):
            table.add_column(col)
        for f in t.fields:
            table.add_row(f.name, f.type, f.unit, str(f.n_nonfinite), f"{f.minimum:.6g}", f"{f.maximum:.6g}")
        for name in t.derived:
            table.add_row(name, "derived from q[0..3]", "rad", "", "", "")
        console.print(table)


@demos_app.command("segment")
def segment_cmd(
    path: Path = typer.Argument(..., help="A PX4 ULog, CSV or NPZ file."),
    topic: str | None = typer.Option(None, "--topic", help="ULog topic, e.g. vehicle_local_position."),
    field: str = typer.Option(..., "--field", help="The signal to segment, e.g. z or roll."),
    threshold: float | None = typer.Option(
        None,
        "--threshold",
        help="Deviation from rest marking motion, in the field's SI unit (rad for angles); "
        "default a quarter of the largest deviation.",
    ),
    min_duration: float = typer.Option(0.0, "--min-duration", help="Drop maneuvers shorter than this (s)."),
    pad: float = typer.Option(0.5, "--pad", help="Seconds added before and after each maneuver."),
    merge_gap: float = typer.Option(0.0, "--merge-gap", help="Merge maneuvers closer than this (s)."),
    window: str | None = typer.Option(None, "--window", help="Only look in start:end (s of the file's clock)."),
    instance: int = typer.Option(0, "--instance", help="ULog topic instance."),
    allow_damaged: bool = typer.Option(False, "--allow-damaged", help="ULog: use the intact part of a damaged log."),
    nan_policy: str = typer.Option("interpolate", "--nan-policy", help="refuse, drop or interpolate."),
    json_out: bool = _JSON,
) -> None:
    """List candidate maneuvers: intervals where FIELD leaves its rest value (median) by more than a threshold.

    Each maneuver's window (s of the file's clock) can be given to ``aeroprim imitate --window``.
    """
    from rich.table import Table

    from aeroprim.cli._render import format_number
    from aeroprim.io import find_maneuvers, load_demonstration

    demo = load_demonstration(
        path, topic=topic, fields=[field], window=window, nan_policy=nan_policy, instance=instance,
        allow_damaged=allow_damaged,
    )
    offset = float(demo.metadata.get("t_offset", 0.0))
    t_file = demo.t + offset
    segments = find_maneuvers(
        t_file, demo.y, threshold=threshold, min_duration=min_duration, pad=pad, merge_gap=merge_gap
    )
    rows = [
        {
            "window": s.window,
            "start": s.start,
            "end": s.end,
            "duration": s.duration,
            "peak_time": s.peak_time,
            "peak_value": float(s.peak_value[0]),
            "peak_deviation": s.peak_deviation,
            "rest": float(s.rest[0]),
        }
        for s in segments
    ]
    result = {
        "file": str(path),
        "topic": topic,
        "field": field,
        "unit": demo.units[0],
        "threshold": threshold,
        "n_samples": demo.n_samples,
        "n_segments": len(rows),
        "segments": rows,
        "defects": [d.detail for d in demo.report],
    }
    if json_out:
        emit_json(result)
        return
    table = Table(title=f"maneuvers in {field} ({demo.units[0] or 'no unit'}) of {path}")
    unit = f" {demo.units[0]}" if demo.units[0] else ""
    for col in ("window (s)", "duration", "peak at", "peak value", "rest"):
        table.add_column(col)
    for s in segments:
        table.add_row(s.window, f"{format_number(s.duration)} s", f"{format_number(s.peak_time)} s",
                      f"{format_number(s.peak_value[0])}{unit}", f"{format_number(s.rest[0])}{unit}")
    console.print(table)
    if not rows:
        console.print("no maneuver above the threshold" + ("" if threshold is None else f" {threshold:g}"))


def register(app: typer.Typer) -> None:
    """Add the ``demos`` command group to ``app``."""
    app.add_typer(demos_app, name="demos")
