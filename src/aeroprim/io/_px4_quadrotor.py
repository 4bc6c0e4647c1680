"""3-D quadrotor demonstrations from PX4 logs: position and yaw, converted from PX4's NED to RotorPy's ENU.

PX4 logs ``vehicle_local_position`` x, y, z in its local NED frame (x north, y east, z down) and the attitude
``vehicle_attitude.q`` of the FRD body in NED; RotorPy (and aeroprim's quadrotor) use ENU (x east, y north,
z up) with an FLU body. The conversion is the fixed rotation that swaps the horizontal axes and flips z::

    x_ENU = y_NED,   y_ENU = x_NED,   z_ENU = -z_NED,   yaw_ENU = pi/2 - yaw_NED

(the heading of the body's forward axis, from north clockwise in NED, from east anticlockwise in ENU), so a
climb (z_NED decreasing) is a climb in ENU (z_ENU increasing). The yaw is read from the attitude topic,
unwrapped, and interpolated onto the position samples' times (the two topics are logged at their own rates).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from aeroprim.io._demonstration import Demonstration
from aeroprim.io._ulog import load_ulog

__all__ = ["NED_TO_ENU", "QUADROTOR_FRAME", "load_px4_quadrotor", "ned_to_enu"]

#: Position rotation NED -> ENU: ``p_ENU = NED_TO_ENU @ p_NED``.
NED_TO_ENU = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
#: How the frame is recorded with a demonstration (and the primitive imitating it).
QUADROTOR_FRAME = ("ENU (RotorPy world: x east, y north, z up; yaw about z from x, rad), from PX4 NED by "
                   "x = y_NED, y = x_NED, z = -z_NED, yaw = pi/2 - yaw_NED")


def ned_to_enu(position: np.ndarray, yaw: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Convert PX4 NED positions and yaw to ENU (see the module docstring).

    Parameters
    ----------
    position : ndarray, shape (n, 3)
        x north, y east, z down, m.
    yaw : ndarray, shape (n,)
        Heading from north, clockwise, rad.

    Returns
    -------
    position, yaw : ndarray, shapes (n, 3) and (n,)
        x east, y north, z up (m); heading from east, anticlockwise (rad).
    """
    return np.asarray(position, dtype=np.float64) @ NED_TO_ENU.T, math.pi / 2 - np.asarray(yaw, dtype=np.float64)


def load_px4_quadrotor(
    path: str | Path,
    *,
    window: str | Sequence[float | None] | None = None,
    resample_hz: float | None = None,
    nan_policy: str = "refuse",
    allow_damaged: bool = False,
) -> Demonstration:
    """A 4-D demonstration (x, y, z, yaw in ENU) from a PX4 log's local position and attitude.

    Parameters
    ----------
    path : str or Path
        A ULog file.
    window : "start:end" or (start, end), optional
        Seconds since ``ulog.start_timestamp``.
    resample_hz, nan_policy, allow_damaged
        As for :func:`aeroprim.io.load_ulog` (applied to both topics).

    Returns
    -------
    Demonstration
        ``y`` of shape (n, 4), state names ``x, y, z, yaw``, system ``"quadrotor"``, the frame and its
        conversion in ``metadata["frame"]``; the report holds both topics' defects.
    """
    kw: dict[str, Any] = {"window": window, "resample_hz": resample_hz, "nan_policy": nan_policy,
                          "allow_damaged": allow_damaged}
    pos = load_ulog(path, topic="vehicle_local_position", fields=("x", "y", "z"), **kw)
    att = load_ulog(path, topic="vehicle_attitude", fields=("yaw",), **kw)
    yaw_ned = np.interp(pos.t, att.t, att.y[:, 0])
    p_enu, yaw_enu = ned_to_enu(pos.y, yaw_ned)
    metadata = {**pos.metadata, "topic": "vehicle_local_position + vehicle_attitude",
                "fields": ["x", "y", "z", "yaw"], "frame": QUADROTOR_FRAME,
                "attitude": {k: att.metadata.get(k) for k in ("topic", "data_span", "repairs")}}
    return Demonstration(t=pos.t, y=np.column_stack([p_enu, yaw_enu]), yd=None, ydd=None,
                         state_names=("x", "y", "z", "yaw"), units=("m", "m", "m", "rad"), system="quadrotor",
                         source=pos.source, sha256=pos.sha256, metadata=metadata,
                         report=tuple(pos.report) + tuple(att.report))
