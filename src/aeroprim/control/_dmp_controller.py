"""The DMP as the controller (the paper's eq. 28 and section 2.3.1).

For a model ``x' = f(x) + B(x) u`` whose tracked coordinates ``q`` are second order (states ``q`` and
``q_dot``, the acceleration rows affine in ``u``), the input is chosen so that the vehicle's acceleration *is*
the DMP's transformation system evaluated at the vehicle's own position and velocity::

    q'' = q_d'' + K (q_d - q) + D (q_d' - q'),    K = alpha_z beta_z / tau^2,  D = alpha_z / tau,
    u   = B_q(x)^+ (q'' - f_q(x))

where ``(q_d, q_d', q_d'')`` is the DMP's rollout. This is exact: the Ijspeert 2013 transformation system
``tau^2 y'' = alpha_z (beta_z (g - y) - tau y') + f(phase)`` minus itself along its rollout leaves only the
spring ``K`` and damper ``D`` acting on the deviation (and likewise for the paper's Appendix A form, whose
forcing enters the velocity equation), so the closed loop is the DMP with the vehicle in its place: it
contracts to the primitive at the DMP's own rate ``alpha_z / (2 tau)`` (critically damped for
``beta_z = alpha_z / 4``). Inputs are the least-norm solution when ``u`` has more entries than ``q``.
A batch of references (e.g. K rollouts) gives one reference row per state row, broadcast over leading axes.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from aeroprim._checks import check_positive
from aeroprim._errors import ValidationError
from aeroprim.control._reference import Reference
from aeroprim.control._track import Controller
from aeroprim.systems import Policy, System

__all__ = ["DMPController"]

FloatArray = NDArray[np.float64]


class DMPController(Controller):
    """Use a DMP's spring and damper around its own rollout as the control law (eq. 28).

    Parameters
    ----------
    stiffness : float
        ``K = alpha_z beta_z / tau^2``, 1/s^2.
    damping : float
        ``D = alpha_z / tau``, 1/s.
    """

    batched_references = True

    def __init__(self, stiffness: float, damping: float) -> None:
        self.stiffness = check_positive(stiffness, "stiffness")
        self.damping = check_positive(damping, "damping")

    @classmethod
    def from_dmp(cls, dmp: Any) -> DMPController:
        """Gains of a :class:`~aeroprim.primitives.DMP`: ``K = alpha_z beta_z / tau^2``, ``D = alpha_z / tau``."""
        try:
            az, bz, tau = float(dmp.params.alpha_z), float(dmp.params.beta), float(dmp.duration)
        except AttributeError as exc:
            raise ValidationError(
                f"dmp: expected a DMP with params.alpha_z, params.beta and duration ({exc})"
            ) from None
        return cls(stiffness=az * bz / tau**2, damping=az / tau)

    def policy(self, system: System, reference: Reference) -> Policy:
        pos = reference.index_in(system.state_names)
        rate_names = tuple(f"{n}_dot" for n in reference.names)
        missing = [n for n in rate_names if n not in system.state_names]
        if missing:
            raise ValidationError(
                f"reference: the DMP controller needs second-order coordinates; {system.name} has no states "
                f"{tuple(missing)} (states: {system.state_names})"
            )
        rows = [system.state_names.index(n) for n in rate_names]
        k, d = self.stiffness, self.damping
        zero_u = np.zeros(system.n_inputs)

        def law(t: float, x: FloatArray) -> FloatArray:
            y, yd, ydd = reference.at(t)
            q, qd = x[..., pos], x[..., rows]
            acc = ydd + k * (y - q) + d * (yd - qd)
            u0 = np.broadcast_to(zero_u, (*x.shape[:-1], system.n_inputs))
            drift = system.f(x, u0, check=False)[..., rows]
            b = system.dfdu(x, u0, check=False)[..., rows, :]
            return np.einsum("...ij,...j->...i", np.linalg.pinv(b), acc - drift)

        return law
