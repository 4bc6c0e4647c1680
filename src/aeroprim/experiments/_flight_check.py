"""Is a learned UAV maneuver flyable? Fly it through the 2D UAV under input-output linearization and compare.

PI^2 (Figures 10-12) scores the DMP's own rollout. :func:`flight_check` flies that rollout with the unicycle
(eq. 34) under input-output linearization with dynamic extension (eqs. 43-46), within the vehicle's input limits,
and reports the same cost on what is flown beside the DMP-only cost, how far the flight strays from the
rollout, and the rollout's feasibility (:func:`aeroprim.systems.check_feasibility`). A maneuver whose heading does
not follow its path (sideways flight) shows up as a large tracking error and a lateral-velocity violation.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from aeroprim._checks import check_positive
from aeroprim.learning import Cost, Eq47Cost, LinearRoller, as_cost
from aeroprim.primitives import DMP, rollout_feasibility
from aeroprim.systems import Feasibility

__all__ = ["FlightCheck", "flight_check"]


@dataclass(frozen=True)
class FlightCheck:
    """A primitive's DMP-only cost against the cost of what the UAV flies when it follows it.

    Attributes
    ----------
    dmp_cost : float
        The cost of the DMP rollout, control cost included, as PI^2's learning curve counts it.
    flown_cost : float
        The same cost of the flown trajectory (same weights, so the same control cost).
    tracking_rmse : float
        Position RMSE of the flight against the rollout, m.
    max_tracking_error : float
        Largest position error, m.
    final_error : float
        Distance of the flight's end from the primitive's goal (x, y), m.
    heading_rmse : float
        RMS of the flown heading against the primitive's ``beta`` (wrapped), rad: the controller tracks ``(x, y)``,
        so a primitive whose heading does not follow its path is flown with another heading.
    feasibility : Feasibility
        Of the DMP rollout against the uav2d's limits.
    """

    dmp_cost: float
    flown_cost: float
    tracking_rmse: float
    max_tracking_error: float
    final_error: float
    heading_rmse: float
    feasibility: Feasibility

    def to_dict(self) -> dict[str, Any]:
        """Plain data."""
        return {"dmp_cost": self.dmp_cost, "flown_cost": self.flown_cost, "tracking_rmse_m": self.tracking_rmse,
                "max_tracking_error_m": self.max_tracking_error, "final_error_m": self.final_error,
                "heading_rmse_rad": self.heading_rmse, "feasibility": self.feasibility.summary()}


def flight_check(dmp: DMP, cost: Cost | None = None, *, dt: float = 0.02) -> FlightCheck:
    """Fly ``dmp`` (``(x, y, beta)`` of the 2D UAV) under IO linearization and score rollout and flight.

    Parameters
    ----------
    dmp : DMP
        A uav2d primitive.
    cost : Cost, optional
        The learning's cost (the paper's eq. 47 by default); its ``control_weight`` gives the control cost.
    dt : float
        Step of the rollout and of the flight, s (that of the learning).

    Returns
    -------
    FlightCheck
    """
    from aeroprim.experiments._figure10_pi2_transfer import uav_closed_loop

    dt = check_positive(dt, "dt")
    fn = as_cost(Eq47Cost() if cost is None else cost)
    roller = LinearRoller.build(dmp, dt)
    w = np.asarray(dmp.weights)
    traj = roller.roll(w[None])
    flown = uav_closed_loop()(traj)
    # As the learner counts it: 0.5 R ||w||^2 per step, on every step after the first.
    control = 0.5 * fn.control_weight * float(np.sum(roller.step_weights[1:])) * float(np.sum(w * w))
    dmp_cost = float(fn(traj).total()[0]) + control  # as_cost's costs return CostTerms, shapes checked
    flown_cost = float(fn(flown).total()[0]) + control
    err = np.linalg.norm(flown.y[0, :, :2] - traj.y[0, :, :2], axis=1)
    dbeta = np.angle(np.exp(1j * (flown.y[0, :, 2] - traj.y[0, :, 2])))
    ro = dmp.rollout(dt)
    return FlightCheck(dmp_cost=dmp_cost, flown_cost=flown_cost, tracking_rmse=float(np.sqrt(np.mean(err**2))),
                       max_tracking_error=float(err.max()),
                       final_error=float(np.linalg.norm(flown.y[0, -1, :2] - np.asarray(dmp.goal)[:2])),
                       heading_rmse=float(np.sqrt(np.mean(dbeta**2))),
                       feasibility=rollout_feasibility(ro, "uav2d", state_names=dmp.state_names))
