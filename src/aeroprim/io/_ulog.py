"""Demonstrations from PX4 ULog topics.

Time origin: ``ulog.start_timestamp`` (the file header's timestamp, microseconds since boot). A log time is
``(timestamp - start_timestamp) / 1e6`` seconds; windows and report entries use log time, the returned
``Demonstration.t`` is log time minus the window start (log time itself when no window start is given).

Fields are the topic's own (``x``, ``vx``, ``q[0]``, ``position[2]`` ...) plus, on topics with a quaternion
``q[0..3]`` (``vehicle_attitude``), the derived ``roll``, ``pitch``, ``yaw`` in radians
(see :mod:`aeroprim.io._quaternion` for the convention), unwrapped to be continuous. Where the topic carries
the derivatives of the chosen fields (``vehicle_local_position`` x/y/z -> vx/vy/vz and ax/ay/az,
``trajectory_setpoint`` position[i] -> velocity[i], acceleration[i]) they can fill ``yd`` and ``ydd``
(``derivatives=True``).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from aeroprim._checks import check_int
from aeroprim._errors import DataError, UnknownNameError, ValidationError
from aeroprim.io._clean import clean_series
from aeroprim.io._demonstration import Defect, Demonstration
from aeroprim.io._quaternion import quaternion_to_euler
from aeroprim.io._ulog_file import log_times, open_ulog, topic_data
from aeroprim.io._window import parse_window, window_json, window_offset

__all__ = ["DEFAULT_FIELDS", "field_unit", "load_ulog", "topic_fields"]

CLOCK = "seconds since ulog.start_timestamp"
#: Fields used when none are given.
DEFAULT_FIELDS = {"vehicle_local_position": ("x", "y", "z"), "vehicle_attitude": ("roll", "pitch", "yaw")}
_EULER = ("roll", "pitch", "yaw")
_ANGLES = {"roll", "pitch", "yaw", "heading"}
_UNITS = {
    **dict.fromkeys(("x", "y", "z", "dist_bottom"), "m"),
    **dict.fromkeys(("vx", "vy", "vz", "z_deriv"), "m/s"),
    **dict.fromkeys(("ax", "ay", "az"), "m/s^2"),
    **dict.fromkeys((*_EULER, "heading"), "rad"),
    **dict.fromkeys(("rollspeed", "pitchspeed", "yawspeed"), "rad/s"),
    **{f"q[{i}]": "1" for i in range(4)},
    **{f"position[{i}]": "m" for i in range(3)},
    **{f"velocity[{i}]": "m/s" for i in range(3)},
    **{f"acceleration[{i}]": "m/s^2" for i in range(3)},
    **{f"jerk[{i}]": "m/s^3" for i in range(3)},
}
_DERIVATIVES = {
    "vehicle_local_position": {k: (f"v{k}", f"a{k}") for k in "xyz"},
    "trajectory_setpoint": {f"position[{i}]": (f"velocity[{i}]", f"acceleration[{i}]") for i in range(3)},
}


def field_unit(field: str) -> str:
    """The SI unit of a PX4 field name, ``""`` when unknown."""
    return _UNITS.get(field, "")


def topic_fields(data: Any) -> tuple[list[str], list[str]]:
    """The numeric fields of a pyulog ``Data`` (no timestamp, no padding) and the derived ones."""
    own = [k for k in data.data if k != "timestamp" and "_padding" not in k]
    derived = [] if not all(f"q[{i}]" in data.data for i in range(4)) else [e for e in _EULER if e not in own]
    return own, derived


def _column(data: Any, name: str, euler: NDArray[np.float64] | None) -> NDArray[np.float64]:
    if name in data.data:
        return np.asarray(data.data[name], dtype=np.float64)
    assert euler is not None
    return euler[:, _EULER.index(name)]


def _derivative_fields(topic: str, fields: Sequence[str], own: Sequence[str]) -> tuple[list[str], list[str]]:
    table = _DERIVATIVES.get(topic, {})
    if not fields or any(f not in table for f in fields):
        return [], []
    yd = [table[f][0] for f in fields]
    ydd = [table[f][1] for f in fields]
    return (yd if all(f in own for f in yd) else []), (ydd if all(f in own for f in ydd) else [])


def load_ulog(
    path: str | Path,
    *,
    topic: str | None,
    fields: Sequence[str] | None = None,
    window: str | Sequence[float | None] | None = None,
    resample_hz: float | None = None,
    nan_policy: str = "refuse",
    instance: int = 0,
    max_gap: float | None = None,
    derivatives: bool = False,
    allow_damaged: bool = False,
) -> Demonstration:
    """Read one topic of a PX4 ULog file as a demonstration.

    Parameters
    ----------
    path : str or Path
    topic : str
        e.g. ``"vehicle_local_position"``; None is refused with the list of topics.
    fields : sequence of str, optional
        Fields of the topic, or derived ``roll``/``pitch``/``yaw``; defaults per topic (x, y, z;
        roll, pitch, yaw).
    window : "start:end" or (start, end), optional
        Seconds since ``ulog.start_timestamp``; open ends allowed.
    resample_hz, nan_policy, max_gap
        See :func:`aeroprim.io._clean.clean_series`.
    instance : int
        Which instance (``multi_id``) of a topic logged several times.
    derivatives : bool
        Fill ``yd``/``ydd`` from the topic's velocity/acceleration fields where it has them. Off by default:
        the estimator's velocities are not the derivative of its logged positions (on the PX4 hop, a
        30-basis DMP fitted with them misses the altitude by 12 cm RMSE, by 1.3 mm with finite differences).
    allow_damaged : bool
        Load the intact part of a truncated or corrupt file (with a ``truncated`` report entry) instead of
        refusing it.

    Returns
    -------
    Demonstration
        ``y`` of shape (n, len(fields)).
    """
    instance = check_int(instance, "instance", minimum=0)
    win = parse_window(window)
    if topic is None:
        names = sorted({n for n, _ in open_ulog(path).topics()})
        raise ValidationError(f"topic: a ULog file needs a topic; topics with data in {path}: {', '.join(names)}")
    ufile = open_ulog(path)  # unfiltered: pyulog dates dropouts by the last message of any topic
    report: list[Defect] = []
    if ufile.damage is not None:
        last = ufile.intact_until()
        if not allow_damaged:
            raise DataError(
                f"{path}: {ufile.damage}; data are intact up to t = {last:.3f} s ({CLOCK}). "
                "Use --allow-damaged (allow_damaged=True in Python) to load the intact part"
            )
        report.append(Defect("truncated", None, last, last, 1, "loaded the intact part", f"{path}: {ufile.damage}"))
    data = topic_data(ufile, topic, instance)
    own, derived = topic_fields(data)
    chosen = list(fields) if fields is not None else list(DEFAULT_FIELDS.get(topic, ()))
    if not chosen:
        raise ValidationError(f"fields: topic {topic!r} has no default fields; choose from {', '.join(own)}")
    for f in chosen:
        if f not in own and f not in derived:
            raise UnknownNameError(f"field: topic {topic!r} has no field {f!r}; fields: {', '.join(own + derived)}")
    if len(set(chosen)) != len(chosen):
        raise ValidationError(f"fields: expected distinct names, got {chosen}")
    euler = None
    if any(f in derived for f in chosen):
        q = np.stack([np.asarray(data.data[f"q[{i}]"], dtype=np.float64) for i in range(4)], axis=-1)
        euler = quaternion_to_euler(q)
        bad = np.isnan(euler[:, 0]) & np.all(np.isfinite(q), axis=-1)
        if bad.any():
            tb = log_times(ufile, data.data["timestamp"])[bad]
            report.append(
                Defect(
                    "invalid_quaternion",
                    f"{topic}.q",
                    float(tb[0]),
                    float(tb[-1]),
                    int(bad.sum()),
                    "treated as NaN",
                    f"{topic}.q: {int(bad.sum())} quaternion(s) of near-zero norm",
                )
            )
    yd_f, ydd_f = _derivative_fields(topic, chosen, own) if derivatives else ([], [])
    all_fields = chosen + yd_f + ydd_f
    values = np.stack([_column(data, f, euler) for f in all_fields], axis=-1)
    t_log = log_times(ufile, data.data["timestamp"])
    what = f"{topic}[{instance}]"
    cleaned = clean_series(
        t_log,
        values,
        [f"{topic}.{f}" for f in all_fields],
        window=win,
        nan_policy=nan_policy,
        max_gap=max_gap,
        resample_hz=resample_hz,
        what=what,
        clock=CLOCK,
        angle_columns=[j for j, f in enumerate(all_fields) if f in _ANGLES],
    )
    report.extend(cleaned.report)
    t0, t1 = float(cleaned.t[0]), float(cleaned.t[-1])
    for when, dur in ufile.dropouts():
        if t0 <= when <= t1:
            report.append(
                Defect(
                    "logger_dropout",
                    None,
                    when,
                    when + dur,
                    1,
                    "reported",
                    f"the logger lost {dur * 1e3:.0f} ms of data at t = {when:.3f} s ({CLOCK})",
                )
            )
    offset = window_offset(win)
    d = len(chosen)
    out = cleaned.values
    info = ufile.ulog.msg_info_dict
    metadata: dict[str, Any] = {
        "format": "ulog",
        "topic": topic,
        "instance": instance,
        "fields": chosen,
        "window": window_json(win),
        "time_origin": f"ulog.start_timestamp = {ufile.start_timestamp} us since boot",
        "start_timestamp_us": ufile.start_timestamp,
        "t_offset": offset,
        "clock": CLOCK,
        "data_span": [t0, t1],
        "nan_policy": nan_policy,
        "max_gap": max_gap,
        "resample_hz": resample_hz,
        "yd_fields": yd_f or None,
        "ydd_fields": ydd_f or None,
        "repairs": [e.detail for e in report if e.action not in ("reported",)],
        **{k: str(info[k]) for k in ("sys_name", "ver_hw", "ver_sw") if k in info},
    }
    return Demonstration(
        t=cleaned.t - offset,
        y=out[:, :d],
        yd=out[:, d : 2 * d] if yd_f else None,
        ydd=out[:, d + len(yd_f) :] if ydd_f else None,
        state_names=tuple(chosen),
        units=tuple(field_unit(f) for f in chosen),
        system=None,
        source=str(path),
        sha256=ufile.sha256,
        metadata=metadata,
        report=tuple(report),
    )
