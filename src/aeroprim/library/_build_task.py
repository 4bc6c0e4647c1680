"""One task of a library build: MPC demonstration -> imitation -> feasibility -> (certificate), as plain data.

A task is pure: its inputs are the build settings (a JSON-ready dict) and one start/goal pair; its output is a
dict of plain Python values (strings, numbers, lists, raw little-endian bytes), never a pickled aeroprim object,
so that it can run in any Dask worker and the client stores it as it is. Every exception inside the task is
caught and returned as a failure with its kind and message: a bad goal never stops a build.

Failure kinds: ``"not_reached"`` (the MPC stopped outside its goal tolerance), ``"solver"`` (IPOPT failed),
``"infeasible"`` (the primitive's reference exceeds the vehicle's speed or turn-rate limits), ``"invalid"``
(a start or goal the MPC refuses, e.g. outside its state bounds, or a demonstration too short to imitate),
``"not_certified"`` and ``"error"`` (anything else, with its type).
"""

from __future__ import annotations

import hashlib
import json
import math
import time
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from aeroprim._checks import check_choice, check_int, check_positive
from aeroprim._errors import SolverError, ValidationError
from aeroprim.library._codec import encode_array, encode_json

__all__ = ["FAILURE_KINDS", "SYSTEMS", "BuildSettings", "run_task", "task_key", "task_name"]

#: Systems a build can demonstrate with MPC.
SYSTEMS: tuple[str, ...] = ("uav2d",)
#: Reasons a goal is recorded as failed.
FAILURE_KINDS: tuple[str, ...] = ("not_reached", "solver", "infeasible", "invalid", "not_certified", "error")
#: Version of the task's recipe; part of every task key, so a changed recipe never reuses old results.
TASK_VERSION = 1


def _default_mpc() -> dict[str, Any]:
    """The MPC preset of ``aeroprim mpc stabilize`` (:func:`aeroprim.control.mpc.stabilize_preset`)."""
    from aeroprim.control.mpc import stabilize_preset

    return stabilize_preset("default").to_dict()


@dataclass(frozen=True)
class BuildSettings:
    """What every task of a build shares.

    Attributes
    ----------
    system : {"uav2d"}
    mpc : dict
        :meth:`MPCSettings.to_dict` of the point-stabilization MPC that flies each demonstration (default:
        ``stabilize_preset("default")``, what ``aeroprim mpc stabilize`` uses).
    n_basis : int
        Basis functions per primitive. Default 10 (the paper's UAV primitives).
    formulation : {"ijspeert2013", "perk2022"}
    certify : bool
        Also issue each primitive's contraction certificate (:func:`aeroprim.analysis.certify_dmp`).
    dt : float
        Step of the rollout on which feasibility is measured, s.
    retime : bool
        Stretch a primitive whose reference is too fast onto the duration at which it respects the vehicle's
        limits (:func:`aeroprim.primitives.primitive_feasibility`: speed, turn rate, lateral velocity) by the
        DMP's exact temporal scaling; the factor is stored in ``feasibility.retime_factor``. Default on.
    """

    system: str = "uav2d"
    mpc: dict[str, Any] = field(default_factory=_default_mpc)
    n_basis: int = 10
    formulation: str = "ijspeert2013"
    certify: bool = False
    dt: float = 0.01
    retime: bool = True

    def __post_init__(self) -> None:
        from aeroprim.control.mpc import settings_from_dict
        from aeroprim.primitives import FORMULATIONS

        check_choice(self.system, "system", SYSTEMS)
        check_int(self.n_basis, "n_basis", minimum=1, maximum=10_000)
        check_choice(self.formulation, "formulation", FORMULATIONS)
        for flag in ("certify", "retime"):
            if not isinstance(getattr(self, flag), bool):
                raise ValidationError(f"{flag}: expected True or False, got {getattr(self, flag)!r}")
        check_positive(self.dt, "dt")
        settings_from_dict(dict(self.mpc))  # validates; a bad preset fails here, not in every task

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-ready mapping (what the tasks receive and the task key hashes)."""
        return json.loads(encode_json(asdict(self), "settings") or "{}")


def task_key(settings: dict[str, Any], start: np.ndarray, goal: np.ndarray) -> str:
    """SHA-256 (hex) of (task version, settings, start, goal): equal inputs, equal key, on any machine.

    Floats enter by their exact hexadecimal form, so keys never depend on printing.

    Parameters
    ----------
    settings : dict
        :meth:`BuildSettings.to_dict`.
    start, goal : ndarray, shape (n_states,)

    Returns
    -------
    str
        64 hexadecimal digits.
    """
    doc = {"task_version": TASK_VERSION, "settings": settings,
           "start": [float(v).hex() for v in np.asarray(start, dtype=np.float64)],
           "goal": [float(v).hex() for v in np.asarray(goal, dtype=np.float64)]}
    text = json.dumps(doc, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()


def _tag(values: np.ndarray) -> str:
    return ",".join(f"{float(v):.6g}" for v in values)


def task_name(system: str, start: np.ndarray, goal: np.ndarray, key: str) -> str:
    """Library name of a built primitive: ``uav2d/grid/(start)->(goal)/<key prefix>``."""
    return f"{system}/grid/({_tag(start)})->({_tag(goal)})/{key[:10]}"


def _fail(out: dict[str, Any], kind: str, reason: str) -> dict[str, Any]:
    out.update(status="failed", kind=kind, reason=reason[:2000])
    return out


def _fit_limits(dmp: Any, system: str, dt: float, retime: bool) -> tuple[Any, Any, float]:
    """Feasibility of ``dmp`` (:func:`aeroprim.primitives.primitive_feasibility`); with ``retime``, first
    stretch its duration just enough to meet the limits.

    A DMP's temporal scaling is exact: with duration ``k * tau`` the path is the same and every velocity is
    divided by ``k``; the uav2d limits (speed, turn rate, lateral velocity) are all on velocities, so
    ``k = max(1, max_i value_i / limit_i)``, rounded up to a multiple of ``dt`` (and once more by a step if
    the samples' shift leaves a violation), meets them.

    Returns
    -------
    (DMP, Feasibility, float)
        The (retimed) primitive, its feasibility and the factor ``k``.
    """
    from aeroprim.primitives import primitive_feasibility

    feas = primitive_feasibility(dmp, system, dt=dt)
    tau = dmp.duration
    for attempt in range(8 if retime else 0):
        if feas.feasible or any(c.side != "abs" for c in feas.violations):
            break
        need = max(c.maximum / c.limit for c in feas.violations)
        dmp = dmp.with_(duration=math.ceil(dmp.duration * need / dt - 1e-9) * dt + (0.0 if attempt == 0 else dt))
        feas = primitive_feasibility(dmp, system, dt=dt)
    return dmp, feas, dmp.duration / tau


def _run(settings: dict[str, Any], start: np.ndarray, goal: np.ndarray, out: dict[str, Any]) -> dict[str, Any]:
    from aeroprim.analysis import certify_dmp
    from aeroprim.control.mpc import MPCSettings, settings_from_dict, stabilize
    from aeroprim.primitives import DMPParams, dmp_to_record, fit_dmp
    from aeroprim.systems import Unicycle2D

    timings = out["timings"]
    mpc = settings_from_dict(dict(settings["mpc"]))
    assert isinstance(mpc, MPCSettings)
    t0 = time.perf_counter()
    try:
        run = stabilize(start, goal, mpc)
    except SolverError as exc:
        return _fail(out, "solver", f"MPC: {exc}")
    except ValidationError as exc:
        return _fail(out, "invalid", f"MPC: {exc}")
    finally:
        timings["mpc"] = time.perf_counter() - t0
    out["mpc"] = {"steps": run.steps, "reached": run.reached, "final_error": run.final_error,
                  "time": float(run.t[-1])}
    if not run.reached:
        return _fail(out, "not_reached", f"MPC stopped {run.final_error:.4g} from the goal after "
                                         f"{float(run.t[-1]):.4g} s (tolerance {mpc.goal_tolerance:g})")
    t0 = time.perf_counter()
    try:
        params = DMPParams(n_basis=int(settings["n_basis"]), formulation=settings["formulation"])
        fit = fit_dmp(run.plant_t, run.plant_states, params=params, state_names=Unicycle2D.state_names,
                      units=Unicycle2D.state_units)
    except ValidationError as exc:
        return _fail(out, "invalid", f"imitation: {exc}")
    finally:
        timings["fit"] = time.perf_counter() - t0
    dmp = fit.dmp.with_(goal=np.asarray(goal, dtype=np.float64))
    assert fit.rmse is not None
    out["imitation_rmse"] = [float(v) for v in fit.rmse]
    t0 = time.perf_counter()
    dmp, feas, factor = _fit_limits(dmp, str(settings["system"]), float(settings["dt"]), bool(settings["retime"]))
    timings["feasibility"] = time.perf_counter() - t0
    out["feasibility"] = {"feasible": feas.feasible, "retime_factor": factor,
                          "checks": [c.to_dict() for c in feas.checks]}
    if not feas.feasible:
        return _fail(out, "infeasible", "; ".join(c.describe() for c in feas.violations))
    certificate = None
    if settings["certify"]:
        t0 = time.perf_counter()
        cert = certify_dmp(dmp)
        timings["certificate"] = time.perf_counter() - t0
        if not cert.contracting:
            return _fail(out, "not_certified", f"not contracting (rate {cert.rate:.4g})")
        certificate = cert.to_dict()
    meta, arrays = dmp_to_record(dmp)
    out.update(status="stored", dmp_meta=encode_json(meta, "dmp"), certificate=certificate,
               arrays={k: encode_array(v, k) for k, v in arrays.items()})
    return out


def run_task(settings: dict[str, Any], start: list[float], goal: list[float]) -> dict[str, Any]:
    """Run one build task; never raises (a failure is returned with its kind and reason).

    Parameters
    ----------
    settings : dict
        :meth:`BuildSettings.to_dict`.
    start, goal : list of float, length n_states

    Returns
    -------
    dict
        ``key``, ``name``, ``start``, ``goal``, ``status`` (``"stored"`` or ``"failed"``), ``timings`` (s per
        stage), and either ``dmp_meta`` (JSON text), ``arrays`` (``{key: (dtype, shape_json, bytes)}``),
        ``certificate``, ``feasibility``, ``imitation_rmse``, ``mpc`` or ``kind`` and ``reason``.
    """
    from threadpoolctl import threadpool_limits  # type: ignore[import-untyped]

    s = np.asarray(start, dtype=np.float64)
    g = np.asarray(goal, dtype=np.float64)
    key = task_key(settings, s, g)
    out: dict[str, Any] = {"key": key, "name": task_name(str(settings["system"]), s, g, key),
                           "start": s.tolist(), "goal": g.tolist(), "timings": {}}
    try:
        with threadpool_limits(limits=1):  # the same arithmetic in every worker, whatever its core count
            return _run(settings, s, g, out)
    except Exception as exc:  # a task never crashes the build: its failure is recorded with the reason
        return _fail(out, "error", f"{type(exc).__name__}: {exc}")
