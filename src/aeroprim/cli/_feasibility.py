"""The ``feasibility`` entry of the CLI's results: a primitive (or the rollout it made) against its vehicle."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from aeroprim._errors import ValidationError

if TYPE_CHECKING:
    from aeroprim.primitives import DMP, Rollout

__all__ = ["feasibility_entry"]


def feasibility_entry(dmp: DMP, system: str | None, rollout: Rollout | None = None, *,
                      dt: float = 0.01) -> dict[str, Any]:
    """``{"system", "feasible", "summary", "violations", "checks"}`` for ``--json`` (``summary`` is the human line).

    ``feasible`` is None (and ``summary`` says why) when the system's limits are unknown or the primitive's
    dimensions are not the vehicle's.

    Parameters
    ----------
    dmp : DMP
        The primitive (its state names say which coordinate is which).
    system : str or None
        The vehicle it is for (``"uav2d"``, ``"helicopter"``, ``"quadrotor"``; anything else is not checked).
    rollout : Rollout, optional
        The rollout to check (e.g. retargeted); by default the primitive rolled out from rest over its duration.
    dt : float
        Step of that default rollout, s.
    """
    from aeroprim.primitives import primitive_feasibility, rollout_feasibility
    from aeroprim.systems import FEASIBILITY_SYSTEMS

    if system == "quadrotor":  # thrust, rotors, tilt and rates through differential flatness (aeroprim.sim)
        from aeroprim.sim import maneuver_feasibility

        try:
            if rollout is None:
                return maneuver_feasibility(dmp, dt=dt).to_dict()
            return maneuver_feasibility(dmp, dt=dt, goal=rollout.goal, start=rollout.start,
                                        t_end=float(rollout.t[-1])).to_dict()
        except ValidationError as exc:
            return {"system": system, "feasible": None, "violations": [], "checks": [],
                    "summary": f"not checked: {exc}"}
    if system not in FEASIBILITY_SYSTEMS:
        return {"system": system, "feasible": None, "violations": [], "checks": [],
                "summary": f"not checked: no vehicle limits known for system {system!r} "
                           f"(known: {', '.join((*FEASIBILITY_SYSTEMS, 'quadrotor'))})"}
    try:
        if rollout is None:
            f = primitive_feasibility(dmp, system, dt=dt)
        else:
            f = rollout_feasibility(rollout, system, state_names=dmp.state_names)
    except ValidationError as exc:
        return {"system": system, "feasible": None, "violations": [], "checks": [], "summary": f"not checked: {exc}"}
    return f.to_dict()
