"""An MPC run as a demonstration file that the DMP fit reads directly (NPZ, no pickle)."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from aeroprim import __version__
from aeroprim._checks import check_choice
from aeroprim._errors import ValidationError
from aeroprim.control.mpc._stabilize import StabilizationResult
from aeroprim.control.mpc._tracking import TrackingResult
from aeroprim.io import npz_arrays, save_npz
from aeroprim.systems import Unicycle2D

__all__ = ["demonstration_arrays", "save_demonstration"]

_RESOLUTIONS = ("plant", "mpc")


def _metadata(result: StabilizationResult | TrackingResult, resolution: str) -> dict[str, Any]:
    meta: dict[str, Any] = {
        "source": "aeroprim.control.mpc",
        "aeroprim_version": __version__,
        "system": Unicycle2D.name,
        "resolution": resolution,
        "input_names": list(Unicycle2D.input_names),
        "input_units": list(Unicycle2D.input_units),
        "mpc": result.settings.to_dict(),
        "steps": result.steps,
        "solve_ms_median": result.solve_ms_median if result.steps else None,
        "solve_ms_max": result.solve_ms_max if result.steps else None,
    }
    if isinstance(result, StabilizationResult):
        meta.update(
            kind="point_stabilization",
            start=result.start.tolist(),
            goal=result.goal.tolist(),
            reached=result.reached,
            final_error=result.final_error,
        )
    else:
        meta.update(kind="tracking", rmse=result.rmse.tolist(), max_error=result.max_error.tolist())
    return meta


def _fields(result: StabilizationResult | TrackingResult, resolution: str) -> dict[str, Any]:
    """The arguments of :func:`aeroprim.io.npz_arrays` for ``result``."""
    if not isinstance(result, (StabilizationResult, TrackingResult)):
        raise ValidationError(
            f"result: expected a StabilizationResult or TrackingResult, got {type(result).__name__}"
        )
    check_choice(resolution, "resolution", _RESOLUTIONS)
    if resolution == "plant":
        t, y = result.plant_t, result.plant_states
        u_held = np.repeat(result.inputs, result.settings.plant_substeps, axis=0)
    else:
        t, y, u_held = result.t, result.states, result.inputs
    u = np.vstack([u_held, np.zeros((1, 2))])
    return {
        "t": np.asarray(t, dtype=np.float64),
        "y": np.asarray(y, dtype=np.float64),
        "yd": Unicycle2D().f(y, u),
        "u": u,
        "state_names": Unicycle2D.state_names,
        "units": Unicycle2D.state_units,
        "input_names": Unicycle2D.input_names,
        "input_units": Unicycle2D.input_units,
        "system": Unicycle2D.name,
        "metadata": _metadata(result, resolution),
    }


def demonstration_arrays(
    result: StabilizationResult | TrackingResult, *, resolution: str = "plant"
) -> dict[str, np.ndarray]:
    """The arrays of a demonstration file (the layout of :func:`aeroprim.io.npz_arrays`).

    The vehicle is taken to halt at the end (input zero after the last sample), so the last row of ``u``
    is zero and ``yd`` there is zero. ``yd = f(y, u)`` is the right-hand derivative of the flown trajectory
    (the input is piecewise constant).

    Parameters
    ----------
    result : StabilizationResult or TrackingResult
    resolution : {"plant", "mpc"}
        ``"plant"``: the plant's fine grid (``dt / plant_substeps`` apart); ``"mpc"``: the MPC samples.

    Returns
    -------
    dict
        ``t`` (n,), ``y`` (n, 3), ``yd`` (n, 3), ``u`` (n, 2), ``state_names`` (3,), ``units`` (3,),
        ``input_names`` (2,), ``input_units`` (2,) as ``np.str_`` arrays, ``system`` (``"uav2d"``) and
        ``metadata_json`` (the MPC setup and outcome as a JSON string).
    """
    fields = _fields(result, resolution)
    return npz_arrays(fields.pop("t"), fields.pop("y"), **fields)


def save_demonstration(
    path: str | os.PathLike[str], result: StabilizationResult | TrackingResult, *, resolution: str = "plant"
) -> Path:
    """Write :func:`demonstration_arrays` to an ``.npz`` file readable with ``allow_pickle=False``.

    Written by :func:`aeroprim.io.save_npz` (atomically: a crash leaves the old file or the new one).

    Parameters
    ----------
    path : path-like
        Target file; ``.npz`` is appended when missing.
    result : StabilizationResult or TrackingResult
    resolution : {"plant", "mpc"}

    Returns
    -------
    Path
        The file written.
    """
    target = Path(path)
    if target.suffix != ".npz":
        target = target.with_name(target.name + ".npz")
    fields = _fields(result, resolution)
    target.parent.mkdir(parents=True, exist_ok=True)
    return save_npz(target, fields.pop("t"), fields.pop("y"), **fields)
