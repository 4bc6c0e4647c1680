"""Feedback linearization of the 3-DOF helicopter (eqs. 32-33) with an outer travel loop through roll.

Inner loops (the paper's eqs. 32-33, consistent with the model eqs. 29 and 31)::

    T_col = (V_alpha - c0 sin(alpha + alpha0)) / (c1 cos(phi))
    T_cyc = (V_phi - c3 sin(phi)) / c2
    V_q   = q_d'' - 2 lambda_q (q' - q_d') - lambda_q^2 (q - q_d)

so that each error obeys ``e'' + 2 lambda e' + lambda^2 e = 0`` (critically damped, rate ``lambda``). The
paper's eq. 33 prints ``cos(alpha)`` in the denominator where its model eq. 29 multiplies ``T_col`` by
``cos(phi)``; we follow the model, which is what makes the pitch loop exactly linear. ``cos(phi)`` is
bounded below by ``cos_min`` (a head rolled past ~84 deg cannot lift; the bound is reported nowhere else,
so keep ``phi_max`` well below it).

Outer travel loop: travel is driven by ``(L/J_zz) cos(alpha) sin(phi) T_col`` (eq. 30, the small term in
``T_cyc`` neglected), so a desired travel acceleration ``V_gamma`` (same form, rate ``lambda_gamma``) asks
for ``sin(phi_d) = V_gamma J_zz / (L cos(alpha) T_col)``, clipped to ``|phi_d| <= phi_max``. The roll loop
treats ``phi_d`` as quasi-static (``phi_d' = phi_d'' = 0``), which needs ``lambda_phi`` several times
``lambda_gamma`` (time-scale separation).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from aeroprim._checks import check_positive, check_range
from aeroprim._errors import ValidationError
from aeroprim.control._reference import Reference
from aeroprim.control._track import Controller
from aeroprim.systems import Helicopter3DOF, Policy, System

__all__ = ["HelicopterFLGains", "HelicopterFeedbackLinearization"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class HelicopterFLGains:
    """Gains of :class:`HelicopterFeedbackLinearization`.

    Attributes
    ----------
    lambda_alpha : float
        Pitch error rate, 1/s.
    lambda_phi : float
        Roll error rate, 1/s.
    lambda_gamma : float
        Travel (outer loop) error rate, 1/s.
    phi_max : float
        Largest roll the travel loop may ask for, rad (default 30 deg).
    cos_min : float
        Lower bound on ``cos(phi)`` in eq. 33's denominator.
    """

    lambda_alpha: float = 4.0
    lambda_phi: float = 8.0
    lambda_gamma: float = 1.0
    phi_max: float = math.radians(30.0)
    cos_min: float = 0.1

    def __post_init__(self) -> None:
        for name in ("lambda_alpha", "lambda_phi", "lambda_gamma"):
            object.__setattr__(self, name, check_positive(getattr(self, name), name))
        object.__setattr__(self, "phi_max", check_range(self.phi_max, "phi_max", 0.0, math.pi / 2, inclusive=False))
        object.__setattr__(self, "cos_min", check_range(self.cos_min, "cos_min", 0.0, 1.0, inclusive=False))


class HelicopterFeedbackLinearization(Controller):
    """Eqs. 32-33 with an outer travel loop.

    The reference may name ``alpha`` (required), and either ``gamma`` (tracked through roll) or ``phi``
    (tracked directly); with neither, roll is held at zero. Accepts a batch of references (one reference row per
    state row, see :class:`~aeroprim.control.Controller`).

    Parameters
    ----------
    gains : HelicopterFLGains, optional
    """

    batched_references = True

    def __init__(self, gains: HelicopterFLGains | None = None) -> None:
        if gains is not None and not isinstance(gains, HelicopterFLGains):
            raise ValidationError(f"gains: expected HelicopterFLGains or None, got {type(gains).__name__}")
        self.gains = gains if gains is not None else HelicopterFLGains()

    def policy(self, system: System, reference: Reference) -> Policy:
        if not isinstance(system, Helicopter3DOF):
            raise ValidationError(f"system: expected a Helicopter3DOF, got {type(system).__name__}")
        names = reference.names
        if "alpha" not in names:
            raise ValidationError(f"reference: expected a reference that names 'alpha', got {names}")
        if "gamma" in names and "phi" in names:
            raise ValidationError("reference: name either 'gamma' (travel through roll) or 'phi', not both")
        ia = names.index("alpha")
        ig = names.index("gamma") if "gamma" in names else None
        ip = names.index("phi") if "phi" in names else None
        p = system.params
        c0, c1, c2, c3 = p.c
        a0, kz = p.alpha0, p.arm / p.j_zz
        gn = self.gains
        la, lp, lg = gn.lambda_alpha, gn.lambda_phi, gn.lambda_gamma
        s_max = math.sin(gn.phi_max)

        def law(t: float, x: FloatArray) -> FloatArray:
            y, yd, ydd = reference.at(t)
            a, g, phi, ad, gd, phid = (x[..., i] for i in range(6))
            v_a = ydd[..., ia] - 2 * la * (ad - yd[..., ia]) - la**2 * (a - y[..., ia])
            t_col = (v_a - c0 * np.sin(a + a0)) / (c1 * np.maximum(np.cos(phi), gn.cos_min))
            phi_d: FloatArray | float
            phid_d: FloatArray | float
            phidd_d: FloatArray | float
            if ig is not None:
                v_g = ydd[..., ig] - 2 * lg * (gd - yd[..., ig]) - lg**2 * (g - y[..., ig])
                denom = kz * np.cos(a) * t_col
                safe = np.abs(denom) > 1e-9
                ratio = np.where(safe, v_g / np.where(safe, denom, 1.0), 0.0)
                phi_d, phid_d, phidd_d = np.arcsin(np.clip(ratio, -s_max, s_max)), 0.0, 0.0
            elif ip is not None:
                phi_d, phid_d, phidd_d = y[..., ip], yd[..., ip], ydd[..., ip]
            else:
                phi_d, phid_d, phidd_d = 0.0, 0.0, 0.0
            v_p = phidd_d - 2 * lp * (phid - phid_d) - lp**2 * (phi - phi_d)
            t_cyc = (v_p - c3 * np.sin(phi)) / c2
            return np.stack(np.broadcast_arrays(t_col, t_cyc), axis=-1)  # t_cyc has no reference rows without roll

        return law
