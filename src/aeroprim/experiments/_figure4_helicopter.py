"""The paper's Figure 4: two pilot-like pitch maneuvers, imitated by DMPs, combined in parallel, flown.

Demonstrations (our choice; the paper does not publish its data). A pilot's aggressive maneuver is
modelled as what the helicopter itself does when a pilot snaps the stick: a step command in pitch (from
-5.7 deg to 13.7 deg, or to 20.3 deg) and in travel (to 30 deg, or to 50 deg), passed through the pilot's
critically damped "hand" filter of rate ``pilot_rate`` and flown by the feedback-linearizing controller on the
model (eqs. 29-33), motor limits included. The recorded pitch and travel are therefore feasible by
construction. Each is imitated by a two-dimensional DMP ``(alpha, gamma)``; the two are combined in parallel
(eq. 25) with weights ``(a, 1 - a)`` where ``a`` is found by root bracketing so that the combined reference's
peak pitch is the paper's 16.7 deg; the combined rollout is then tracked by the controller from the
demonstrations' common start.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import brentq

from aeroprim._checks import check_int, check_positive, check_range, check_samples
from aeroprim._errors import ValidationError
from aeroprim.control import ClosedLoopResult, HelicopterFeedbackLinearization, HelicopterFLGains, Reference, track
from aeroprim.primitives import DMP, DMPParams, combine_parallel, fit_dmp
from aeroprim.systems import Helicopter3DOF, HelicopterParams

__all__ = ["Figure4Result", "figure4_helicopter"]

logger = logging.getLogger(__name__)

FloatArray = NDArray[np.float64]

#: Pitch start and the two demonstrated goals (paper, section 3.1), deg.
START_PITCH_DEG = -5.7
GOAL_PITCH_DEG = (13.7, 20.3)
#: Travel goals of the two demonstrations (our choice), deg.
GOAL_TRAVEL_DEG = (30.0, 50.0)
#: The paper's peak pitch of the combined reference, deg.
PAPER_PEAK_DEG = 16.7


@dataclass(frozen=True)
class Figure4Result:
    """Everything Figure 4 needs, in SI units (``*_deg`` fields in degrees).

    Attributes
    ----------
    demo_t : ndarray, shape (n,)
    demos : ndarray, shape (2, n, 2)
        The two demonstrations' ``(alpha, gamma)``, rad.
    demo_fit_rmse : ndarray, shape (2, 2)
        Imitation RMSE of each DMP per dimension, rad.
    dmps : tuple of DMP
        The two fitted primitives; ``combined`` is their parallel combination.
    alpha : ndarray, shape (2,)
        Combination weights (sum 1).
    reference : Reference
        The combined rollout ``(alpha, gamma)`` that is tracked.
    closed_loop : ClosedLoopResult
    target_peak_deg, reference_peak_deg, achieved_peak_deg : float
        Requested and obtained peak pitch of the reference, and the helicopter's peak pitch.
    pitch_rmse_deg, pitch_max_error_deg, travel_rmse_deg, travel_max_error_deg : float
    n_saturated : int
        Control steps with a clipped motor in the tracking run.
    """

    demo_t: FloatArray
    demos: FloatArray
    demo_fit_rmse: FloatArray
    dmps: tuple[DMP, DMP]
    combined: DMP
    alpha: FloatArray
    reference: Reference
    closed_loop: ClosedLoopResult
    target_peak_deg: float
    reference_peak_deg: float
    achieved_peak_deg: float
    pitch_rmse_deg: float
    pitch_max_error_deg: float
    travel_rmse_deg: float
    travel_max_error_deg: float
    n_saturated: int

    def summary(self) -> dict[str, float | int | list[float]]:
        """Scalar numbers of the scenario (for the CLI and reports)."""
        return {
            "alpha": [float(a) for a in self.alpha],
            "target_peak_pitch_deg": self.target_peak_deg,
            "reference_peak_pitch_deg": self.reference_peak_deg,
            "achieved_peak_pitch_deg": self.achieved_peak_deg,
            "pitch_rmse_deg": self.pitch_rmse_deg,
            "pitch_max_error_deg": self.pitch_max_error_deg,
            "travel_rmse_deg": self.travel_rmse_deg,
            "travel_max_error_deg": self.travel_max_error_deg,
            "final_pitch_deg": math.degrees(float(self.closed_loop.state("alpha")[-1])),
            "final_travel_deg": math.degrees(float(self.closed_loop.state("gamma")[-1])),
            "peak_roll_deg": math.degrees(float(np.max(np.abs(self.closed_loop.state("phi"))))),
            "n_saturated": self.n_saturated,
        }


def _pilot_command(t: FloatArray, start: float, goal: float, rate: float) -> tuple[FloatArray, ...]:
    """A step from ``start`` to ``goal`` through a critically damped filter of rate ``rate``: y, y', y''."""
    d = goal - start
    e = np.exp(-rate * t)
    return start + d * (1 - (1 + rate * t) * e), d * rate**2 * t * e, d * rate**2 * (1 - rate * t) * e


def _demonstration(
    sys: Helicopter3DOF, t: FloatArray, goal_pitch: float, goal_travel: float, rate: float, gains: HelicopterFLGains
) -> FloatArray:
    a0 = math.radians(START_PITCH_DEG)
    a, ad, add = _pilot_command(t, a0, goal_pitch, rate)
    g, gd, gdd = _pilot_command(t, 0.0, goal_travel, 0.5 * rate)
    cmd = Reference(
        t=t, y=np.stack([a, g], 1), yd=np.stack([ad, gd], 1), ydd=np.stack([add, gdd], 1), names=("alpha", "gamma")
    )
    x0 = np.array([a0, 0.0, 0.0, 0.0, 0.0, 0.0])
    flown = track(sys, HelicopterFeedbackLinearization(gains), cmd, x0, dt=float(t[1] - t[0]))
    return flown.x[:, :2]


def figure4_helicopter(
    *,
    target_peak_deg: float = PAPER_PEAK_DEG,
    duration: float = 8.0,
    dt: float = 0.01,
    n_basis: int = 30,
    pilot_rate: float = 2.5,
    gains: HelicopterFLGains | None = None,
    params: HelicopterParams | None = None,
) -> Figure4Result:
    """Run the Figure 4 scenario.

    Parameters
    ----------
    target_peak_deg : float
        Peak pitch the combined reference must reach, deg; strictly between the two primitives' peaks.
    duration : float
        Length of each demonstration and of the flight, s.
    dt : float
        Sample and control step, s.
    n_basis : int
        Basis functions per DMP.
    pilot_rate : float
        Rate of the pilot's critically damped stick filter, 1/s (travel moves at half of it).
    gains : HelicopterFLGains, optional
    params : HelicopterParams, optional

    Returns
    -------
    Figure4Result
    """
    check_range(target_peak_deg, "target_peak_deg", -90.0, 90.0)
    tau = check_positive(duration, "duration")
    h = check_positive(dt, "dt")
    nb = check_int(n_basis, "n_basis", minimum=2)
    rate = check_positive(pilot_rate, "pilot_rate")
    gn = gains if gains is not None else HelicopterFLGains()
    sys = Helicopter3DOF(params)
    t = np.linspace(0.0, tau, check_samples(tau, h, nb))
    demos = np.stack(
        [
            _demonstration(sys, t, math.radians(gp), math.radians(gt), rate, gn)
            for gp, gt in zip(GOAL_PITCH_DEG, GOAL_TRAVEL_DEG, strict=True)
        ]
    )
    dmp_params = DMPParams(n_basis=nb)
    fits = [fit_dmp(t, d, params=dmp_params, state_names=["alpha", "gamma"], units=["rad", "rad"]) for d in demos]
    dmps = (fits[0].dmp, fits[1].dmp)

    def peak(a: float) -> float:
        roll = combine_parallel(list(dmps), [a, 1.0 - a]).rollout(dt=h, t_end=tau)
        return math.degrees(float(np.max(roll.y[:, 0])))

    lo, hi = 1e-6, 1.0 - 1e-6
    p_lo, p_hi = peak(lo), peak(hi)  # mostly the 20.3 deg primitive, mostly the 13.7 deg one
    target = float(target_peak_deg)
    if not min(p_lo, p_hi) < target < max(p_lo, p_hi):
        raise ValidationError(
            f"target_peak_deg: expected a peak between the primitives' {min(p_lo, p_hi):.3f} and "
            f"{max(p_lo, p_hi):.3f} deg (convex weights cannot leave their span), got {target}"
        )
    a1 = float(brentq(lambda a: peak(a) - target, lo, hi, xtol=1e-12))
    alpha = np.array([a1, 1.0 - a1])
    combined = combine_parallel(list(dmps), alpha)
    roll = combined.rollout(dt=h, t_end=tau)
    ref = Reference.from_rollout(roll, names=("alpha", "gamma"))
    x0 = np.array([roll.y[0, 0], roll.y[0, 1], 0.0, 0.0, 0.0, 0.0])
    cl = track(sys, HelicopterFeedbackLinearization(gn), ref, x0, dt=h)
    logger.info("figure 4: alpha = %s, reference peak %.3f deg", alpha, math.degrees(float(roll.y[:, 0].max())))
    return Figure4Result(
        demo_t=t,
        demos=demos,
        demo_fit_rmse=np.stack([np.asarray(f.rmse) for f in fits]),
        dmps=dmps,
        combined=combined,
        alpha=alpha,
        reference=ref,
        closed_loop=cl,
        target_peak_deg=target,
        reference_peak_deg=math.degrees(float(np.max(roll.y[:, 0]))),
        achieved_peak_deg=math.degrees(float(np.max(cl.state("alpha")))),
        pitch_rmse_deg=math.degrees(float(cl.rmse[0])),
        pitch_max_error_deg=math.degrees(float(cl.max_error[0])),
        travel_rmse_deg=math.degrees(float(cl.rmse[1])),
        travel_max_error_deg=math.degrees(float(cl.max_error[1])),
        n_saturated=cl.n_saturated,
    )
