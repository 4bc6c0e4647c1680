"""The quadrotor tube's calibration cached on disk, keyed on everything the RotorPy flights depend on.

A calibration (:func:`calibrate_tube`) is 1-4 minutes of RotorPy flights; what it measures depends only on

* the calibration maneuver: the library's primitives (a hash of their weights, starts, goals, durations and
  DMP settings) and the planner's construction (overlap, speed and acceleration limits), and, to catch any
  change in how the maneuver is built from them, a hash of the commanded flat outputs themselves;
* the vehicle: RotorPy's parameter set (every number of it) and SE3Control's gains as RotorPy builds them;
* the uncertainty (start box, wind spec), the number of flights, the seed, the settling time;
* the code that flies: a hash of the source of :mod:`aeroprim.planning._quad_tube`,
  :mod:`aeroprim.planning._quad_maneuver` (the maneuver's RotorPy trajectory and its table),
  :mod:`aeroprim.sim._flight`, :mod:`aeroprim.sim._wind` and the batched flights that fly the calibration
  (:mod:`aeroprim.sim._batched_flight`, :mod:`aeroprim.sim._batched_engine`), aeroprim's, RotorPy's and
  numpy's versions (numpy draws the gusts).

The flights' error and positions are stored in one ``.npz`` file (no pickle: ``allow_pickle=False``) named by
the key's SHA-256 (16 hex digits) and holding the key itself as JSON (compared in full on reading), written
atomically (temporary file, ``os.replace``). The safety factor is applied when the file is read, so changing
it flies nothing. The folder is
``$AEROPRIM_CACHE``, else ``$XDG_CACHE_HOME/aeroprim``, else ``~/.cache/aeroprim``; the files live in its
``quad-tube/``. A file that cannot be read, or whose key or shapes do not match, is reported in the log and
measured again (the file is replaced), never trusted.
"""

from __future__ import annotations

import hashlib
import importlib.metadata
import importlib.util
import json
import logging
import os
import time
from pathlib import Path
from typing import Any

import numpy as np

from aeroprim._atomic import write_npz_atomic
from aeroprim._checks import check_int, check_positive
from aeroprim._errors import DataError
from aeroprim._json import to_json_value
from aeroprim.planning._quad_maneuver import QuadManeuver
from aeroprim.planning._quad_pieces import QuadPieceSource
from aeroprim.planning._quad_tube import (
    QuadFlights,
    QuadUncertainty,
    TubeCalibration,
    calibration_maneuver,
    fly_plan,
    tube_radius,
)

__all__ = ["CACHE_FORMAT", "cache_folder", "cached_calibration", "calibration_key"]

logger = logging.getLogger(__name__)

#: Version of the cache file's layout (part of the key).
CACHE_FORMAT = 1
#: Modules whose source the flights depend on (hashed into the key).
_CODE = ("aeroprim.planning._quad_tube", "aeroprim.planning._quad_maneuver", "aeroprim.sim._flight",
         "aeroprim.sim._wind", "aeroprim.sim._batched_flight", "aeroprim.sim._batched_engine")
_SETTLE = 3.0


def cache_folder() -> Path:
    """``$AEROPRIM_CACHE``, else ``$XDG_CACHE_HOME/aeroprim``, else ``~/.cache/aeroprim`` (not created)."""
    given = os.environ.get("AEROPRIM_CACHE")
    if given:
        return Path(given).expanduser()
    xdg = os.environ.get("XDG_CACHE_HOME")
    return (Path(xdg).expanduser() if xdg else Path.home() / ".cache") / "aeroprim"


def _sha(*parts: bytes) -> str:
    h = hashlib.sha256()
    for p in parts:
        h.update(len(p).to_bytes(8, "little"))
        h.update(p)
    return h.hexdigest()


def _arrays_sha(arrays: list[Any]) -> str:
    return _sha(*[np.ascontiguousarray(np.asarray(a, dtype=np.float64)).tobytes() for a in arrays])


def _library_sha(source: QuadPieceSource) -> str:
    source.frame()
    parts: list[bytes] = []
    for name, dmp in zip(source._names, source._dmps, strict=True):
        parts.append(name.encode())
        parts.append(_arrays_sha([dmp.weights, dmp.start, dmp.goal, [dmp.duration], dmp.demo_amplitude,
                                  dmp.demo_range]).encode())
        parts.append(repr(dmp.params).encode())
    return _sha(*parts)


def _maneuver_sha(m: QuadManeuver) -> str:
    return _arrays_sha([m.t, m.y, m.yd, m.ydd, m.yddd, m.ydddd, [m.yaw]])


def _code_sha() -> str:
    parts = []
    for mod in _CODE:
        spec = importlib.util.find_spec(mod)
        origin = spec.origin if spec is not None else None
        parts.append(mod.encode())
        parts.append(Path(origin).read_bytes() if origin else b"?")
    return _sha(*parts)


def _vehicle(params: str) -> dict[str, Any]:
    from rotorpy.controllers.quadrotor_control import SE3Control

    from aeroprim.systems import quadrotor_params

    p = quadrotor_params(params)
    ctrl = SE3Control(p.rotorpy)
    gains = {k: to_json_value(getattr(ctrl, k, None)) for k in ("kp_pos", "kd_pos", "kp_att", "kd_att")}
    quad = json.dumps(to_json_value(p.rotorpy), sort_keys=True)
    return {"params": params, "rotorpy_params_sha256": _sha(quad.encode()), "se3_gains": gains}


def _version(dist: str) -> str:
    try:
        return importlib.metadata.version(dist)
    except importlib.metadata.PackageNotFoundError:
        return "?"


def calibration_key(source: QuadPieceSource, maneuver: QuadManeuver, uncertainty: QuadUncertainty, *,
                    flights: int, overlap: float, speed_limit: float, accel_limit: float, params: str,
                    seed: int) -> dict[str, Any]:
    """What a calibration depends on, as JSON-ready values (see the module docstring).

    Parameters
    ----------
    source : QuadPieceSource
    maneuver : QuadManeuver
        The calibration maneuver built from ``source`` (:func:`calibration_maneuver`).
    uncertainty : QuadUncertainty
    flights : int
    overlap, speed_limit, accel_limit : float
    params : str
    seed : int

    Returns
    -------
    dict
    """
    import aeroprim

    return {
        "format": CACHE_FORMAT, "library_sha256": _library_sha(source), "maneuver_sha256": _maneuver_sha(maneuver),
        "dt": source.dt, "overlap": float(overlap), "speed_limit": float(speed_limit),
        "accel_limit": float(accel_limit), "vehicle": _vehicle(params),
        "uncertainty": {"position": uncertainty.position, "velocity": uncertainty.velocity,
                        "wind": uncertainty.wind},
        "flights": int(flights), "seed": int(seed), "settle": _SETTLE, "code_sha256": _code_sha(),
        "aeroprim": aeroprim.__version__, "rotorpy": _version("rotorpy"), "numpy": np.__version__,
    }


def _read(path: Path, key_text: str, flights: int) -> QuadFlights:
    """The flights stored in ``path``; :class:`DataError` if it is unreadable or not for this key."""
    try:
        with np.load(path, allow_pickle=False) as z:
            stored = str(z["key"][()])
            if stored != key_text:
                raise DataError(f"{path}: its key does not match this calibration's")
            t = np.asarray(z["t"], dtype=np.float64)
            pos = np.asarray(z["position"], dtype=np.float64)
            ref = np.asarray(z["reference"], dtype=np.float64)
            offsets = np.asarray(z["offsets"], dtype=np.float64)
            status = tuple(str(s) for s in z["exit_status"])
            seconds = float(z["seconds"][()])
    except DataError:
        raise
    except Exception as exc:  # a truncated zip, a missing array, a wrong dtype: unreadable, whatever the cause
        raise DataError(f"{path}: unreadable calibration cache ({type(exc).__name__}: {exc})") from None
    n = t.size
    if (pos.shape != (flights, n, 3) or ref.shape != (n, 3) or offsets.shape != (flights, 6)
            or len(status) != flights or not (np.all(np.isfinite(pos)) and np.all(np.isfinite(ref)))):
        raise DataError(f"{path}: calibration cache with unexpected shapes or values")
    return QuadFlights(t=t, position=pos, reference=ref, exit_status=status, offsets=offsets, seconds=seconds)


def cached_calibration(source: QuadPieceSource, uncertainty: QuadUncertainty, *, flights: int = 4,
                       safety: float = 1.25, overlap: float = 0.6, speed_limit: float = 1.0,
                       accel_limit: float = 1.5, params: str = "crazyflie", seed: int = 0,
                       folder: str | os.PathLike[str] | None = None, recalibrate: bool = False) -> TubeCalibration:
    """:func:`calibrate_tube`, read from the cache when its key matches, else measured and stored.

    Parameters
    ----------
    source, uncertainty, flights, safety, overlap, speed_limit, accel_limit, params
        As :func:`calibrate_tube`.
    seed : int
        Of the flights.
    folder : path, optional
        The cache folder; default :func:`cache_folder`.
    recalibrate : bool
        Fly even if the cache has this key (the file is replaced).

    Returns
    -------
    TubeCalibration
        ``origin`` is ``"cache"`` or ``"measured"``; ``cache_file`` the file.
    """
    flights = check_int(flights, "flights", minimum=1)
    safety = check_positive(safety, "safety")
    maneuver = calibration_maneuver(source, overlap=overlap, speed_limit=speed_limit, accel_limit=accel_limit)
    key = calibration_key(source, maneuver, uncertainty, flights=flights, overlap=overlap, speed_limit=speed_limit,
                          accel_limit=accel_limit, params=params, seed=seed)
    key_text = json.dumps(key, sort_keys=True, allow_nan=False)
    root = (Path(folder).expanduser() if folder is not None else cache_folder()) / "quad-tube"
    path = root / f"{hashlib.sha256(key_text.encode()).hexdigest()[:16]}.npz"  # the file holds the whole key
    if not recalibrate and path.is_file():
        try:
            flown = _read(path, key_text, flights)
        except DataError as exc:
            logger.warning("%s; measuring the tube again", exc)
        else:
            worst = float(np.max(flown.error))
            logger.info("quadrotor tube from the cache %s: max error %.3g m", path, worst)
            return TubeCalibration(radius=tube_radius(worst, safety, uncertainty), max_error=worst, safety=safety,
                                   flights=flown, maneuver=maneuver, uncertainty=uncertainty, origin="cache",
                                   cache_file=str(path))
    t0 = time.perf_counter()
    flown = fly_plan(maneuver, uncertainty, flights, params=params, rng=seed, settle=_SETTLE)
    worst = float(np.max(flown.error))
    logger.info("quadrotor tube: %d RotorPy flights in %.1f s, max error %.3g m", flights,
                time.perf_counter() - t0, worst)
    stored: str | None = None
    try:
        root.mkdir(parents=True, exist_ok=True)
        write_npz_atomic(path, {"key": np.array(key_text), "t": flown.t, "position": flown.position,
                                "reference": flown.reference, "offsets": flown.offsets,
                                "exit_status": np.array(flown.exit_status, dtype=str),
                                "seconds": np.array(flown.seconds)})
        stored = str(path)
    except OSError as exc:
        logger.warning("could not store the tube's calibration in %s: %s", root, exc)
    return TubeCalibration(radius=tube_radius(worst, safety, uncertainty), max_error=worst, safety=safety,
                           flights=flown, maneuver=maneuver, uncertainty=uncertainty, origin="measured",
                           cache_file=stored)
