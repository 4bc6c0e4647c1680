"""The 3-DOF Quanser helicopter of the paper's section 3.1 (eqs. 29-31).

States ``(alpha, gamma, phi, alpha', gamma', phi')``: pitch/elevation of the arm ``alpha``, travel about
the vertical base ``gamma``, roll of the rotor head about the arm ``phi``. Inputs: collective
``T_col = T_L + T_R`` and cyclic ``T_cyc = T_L - T_R`` thrust (N)::

    alpha'' = c0 sin(alpha + alpha0) + c1 cos(phi) T_col                                  (29)
    gamma'' = (L/J_zz) cos(alpha) sin(phi) T_col - (l_h/J_zz) T_cyc sin(alpha) sin(phi)   (30)
    phi''   = c2 T_cyc + c3 sin(phi)                                                       (31)

with ``c0 = -M g l_alpha / J_yy``, ``c1 = L / J_yy``, ``c2 = l_h / J_xx``, ``c3 = -m g l_phi / J_xx``; the
signs of ``c0`` and ``c3`` are chosen so that the paper's controller eqs. 32-33 read literally.

Parameters. One self-consistent set: the nonlinear Quanser 3-DOF helicopter model with pendulum offsets
of the Springer chapter doi:10.1007/978-94-007-6516-0_11 (masses, arm lengths, pendulum lengths, inertias,
voltage-force gain), as transcribed in the public MATLAB implementation ``quanser_params.m`` of that model.
Axis names differ: the chapter's elevation ``epsilon``, pitch ``theta`` and travel ``phi`` are the paper's
``alpha``, ``phi`` and ``gamma`` (so ``J_yy, J_xx, J_zz`` = the chapter's ``J_epsilon, J_theta, J_phi``).

``alpha0``, ``M`` and ``l_alpha`` of eq. 29 are *derived* here from that geometry: point masses, rotor head
``m_f + m_b`` at ``(L, -(l_d + l_e))`` and counterweight ``m_c`` at ``(-l_c, -l_d)`` in the arm frame, i.e.
both on the straight arm, which hangs ``l_d`` below the elevation axis. The gravity torque is then
``-g [((m_f + m_b) L - m_c l_c) cos(alpha) + ((m_f + m_b)(l_d + l_e) + m_c l_d) sin(alpha)]
= -M g l_alpha sin(alpha + alpha0)``, giving ``alpha0 = 31.7 deg``, ``l_alpha = 69.4 mm``. The chapter's
``cos`` coefficient is the same; its ``sin`` coefficient carries the counterweight term as ``+m_c g l_d``
(counterweight *above* the axis), which contradicts its own head term for a straight arm and would give
``alpha0 = 83.8 deg``, ``l_alpha = 36.7 mm`` (an almost neutrally balanced arm). The physical reading is
kept; it matches in form and size the pendulum term ``-M g l sin(theta - theta_rest)`` of the Quanser
3-DOF model in MIT OCW 16.30 (Feedback Control Systems) Lab 1, hanging equilibrium ``theta_rest = -25 deg``
(another unit's numbers). Either hanging equilibrium lies below the table stop, the initial elevation
``elev_0 = -27.5 deg`` of Quanser's ``setup_lab_heli_3d.m``, so the unpowered arm rests on the table.
The choice does not move the trim at ``alpha = 0``, which needs only the ``cos`` coefficient:
``T_col* = M g l_alpha sin(alpha0) / L = g ((m_f + m_b) L - m_c l_c) / L = 1.772 N``; away from 0 the
trim is ``1.48 N`` at -5.7 deg and ``2.66 N`` at 20.3 deg (the Figure 4 range), far inside the limits.
Actuators. Thrust per motor is ``K_f V`` with Quanser's experimentally identified propeller force-thrust
constant ``K_f = 0.1188 N/V`` (Quanser ``setup_heli_3d_configuration.m``, "Propeller force-thrust constant found
experimentally"; the same 0.1188 N/V in the Quanser 3 DOF Hover manual's Table 2.2 for the same Graupner 8x6
propellers), not the chapter's 0.5 N/V (4.2x too strong). Motor voltages are bounded above by the power
amplifier's maximum output ``VMAX_AMP = 24 V`` (Quanser ``setup_lab_heli_3d.m``) and below by 0 V: the fixed-pitch
propellers are not made to push, so the model has **no reverse thrust** (thrust per motor in [0, 2.85] N,
collective in [0, 5.70] N, cyclic in [-2.85, 2.85] N). A negative ``v_min`` is accepted for a model that is stated
to have reverse thrust. The trims of the Figure 4 range (1.48-2.66 N collective, 6.2-11.2 V per motor) lie inside.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np
from numpy.typing import ArrayLike

from aeroprim._checks import check_positive, check_scalar
from aeroprim._errors import ValidationError
from aeroprim.systems._base import FloatArray, System

__all__ = ["Helicopter3DOF", "HelicopterParams"]


@dataclass(frozen=True)
class HelicopterParams:
    """Physical parameters of the Quanser 3-DOF helicopter (SI units).

    Attributes
    ----------
    j_yy : float
        Moment of inertia about the elevation (pitch, ``alpha``) axis, 0.86 kg m^2 [chapter].
    j_zz : float
        Moment of inertia about the travel (``gamma``) axis, 0.82 kg m^2 [chapter].
    j_xx : float
        Moment of inertia about the roll (``phi``) axis of the rotor head, 0.044 kg m^2 [chapter].
    arm : float
        ``L``: elevation axis to rotor head, 0.62 m [chapter].
    l_c : float
        Elevation axis to counterweight, 0.44 m [chapter].
    l_d : float
        Pendulum length of the elevation axis (arm below the pivot), 0.05 m [chapter].
    l_e : float
        ``l_phi``: pendulum length of the roll axis (head mass below its axis), 0.02 m [chapter].
    l_h : float
        Roll axis to either motor, 0.177 m [chapter].
    m_f, m_b : float
        Front and back rotor sections, 0.69 kg each [chapter].
    m_c : float
        Counterweight, 1.69 kg [chapter].
    k_m : float
        Voltage-to-thrust gain of each motor ``K_f``, 0.1188 N/V [Quanser].
    g : float
        Gravity, 9.81 m/s^2.
    v_min, v_max : float
        Motor voltage bounds, 0 V (no reverse thrust) and 24 V (Quanser amplifier ``VMAX_AMP``). A negative
        ``v_min`` states a model with reverse thrust.

    [chapter]: doi:10.1007/978-94-007-6516-0_11, via ``quanser_params.m`` (see the module docstring).
    [Quanser]: ``setup_heli_3d_configuration.m`` of Quanser's 3-DOF Helicopter laboratory software.
    """

    j_yy: float = 0.86
    j_zz: float = 0.82
    j_xx: float = 0.044
    arm: float = 0.62
    l_c: float = 0.44
    l_d: float = 0.05
    l_e: float = 0.02
    l_h: float = 0.177
    m_f: float = 0.69
    m_b: float = 0.69
    m_c: float = 1.69
    k_m: float = 0.1188
    g: float = 9.81
    v_min: float = 0.0
    v_max: float = 24.0

    def __post_init__(self) -> None:
        for fld in fields(self):
            if fld.name in ("v_min", "v_max"):
                object.__setattr__(self, fld.name, check_scalar(getattr(self, fld.name), fld.name))
            elif fld.name in ("l_d", "l_e"):
                object.__setattr__(self, fld.name, check_positive(getattr(self, fld.name), fld.name, allow_zero=True))
            else:
                object.__setattr__(self, fld.name, check_positive(getattr(self, fld.name), fld.name))
        if self.v_max <= 0:
            raise ValidationError(f"v_max: expected a positive voltage (the motors must lift), got {self.v_max:g}")
        if not self.v_min < self.v_max:
            raise ValidationError(f"v_min, v_max: expected v_min < v_max, got {self.v_min:g} and {self.v_max:g}")
        if self.l_d == 0 and self.l_e == 0 and (self.m_f + self.m_b) * self.arm == self.m_c * self.l_c:
            raise ValidationError("l_d, l_e: the centre of mass is on the elevation axis; eq. 29 needs l_alpha > 0")

    # ---- derived quantities of eqs. 29-31
    @property
    def mass(self) -> float:
        """``M``: total mass moving in elevation (kg)."""
        return self.m_f + self.m_b + self.m_c

    @property
    def _com(self) -> tuple[float, float]:
        head = self.m_f + self.m_b
        x = (head * self.arm - self.m_c * self.l_c) / self.mass
        z = -(head * (self.l_d + self.l_e) + self.m_c * self.l_d) / self.mass
        return x, z

    @property
    def l_alpha(self) -> float:
        """Distance from the elevation axis to the centre of mass (m)."""
        x, z = self._com
        return math.hypot(x, z)

    @property
    def alpha0(self) -> float:
        """Angle of the centre of mass from the downward vertical (rad); gravity torque ``-M g l sin(a + a0)``."""
        x, z = self._com
        return math.atan2(x, -z)

    @property
    def c(self) -> tuple[float, float, float, float]:
        """``(c0, c1, c2, c3)`` of eqs. 29, 31-33 (signed as in the module docstring)."""
        head = self.m_f + self.m_b
        return (
            -self.mass * self.g * self.l_alpha / self.j_yy,
            self.arm / self.j_yy,
            self.l_h / self.j_xx,
            -head * self.g * self.l_e / self.j_xx,
        )

    @property
    def reverse_thrust(self) -> bool:
        """Whether the model is stated to have reverse thrust (``v_min < 0``); the default has none."""
        return self.v_min < 0.0

    @property
    def thrust_min(self) -> float:
        """Least thrust of one motor (N)."""
        return self.k_m * self.v_min

    @property
    def thrust_max(self) -> float:
        """Greatest thrust of one motor (N)."""
        return self.k_m * self.v_max


class Helicopter3DOF(System):
    """The 3-DOF Quanser helicopter, eqs. 29-31.

    Parameters
    ----------
    params : HelicopterParams, optional
    """

    name = "helicopter"
    state_names = ("alpha", "gamma", "phi", "alpha_dot", "gamma_dot", "phi_dot")
    state_units = ("rad", "rad", "rad", "rad/s", "rad/s", "rad/s")
    input_names = ("T_col", "T_cyc")
    input_units = ("N", "N")

    def __init__(self, params: HelicopterParams | None = None) -> None:
        if params is not None and not isinstance(params, HelicopterParams):
            raise ValidationError(f"params: expected HelicopterParams or None, got {type(params).__name__}")
        self.params = params if params is not None else HelicopterParams()
        p = self.params
        self._c0, self._c1, self._c2, self._c3 = p.c
        self._alpha0 = p.alpha0
        self._kz = p.arm / p.j_zz
        self._hz = p.l_h / p.j_zz

    @property
    def input_lower(self) -> FloatArray:
        p = self.params
        return np.array([2 * p.thrust_min, p.thrust_min - p.thrust_max])

    @property
    def input_upper(self) -> FloatArray:
        p = self.params
        return np.array([2 * p.thrust_max, p.thrust_max - p.thrust_min])

    def saturate(self, u: ArrayLike) -> FloatArray:
        """Clip each motor's thrust ``T_L = (T_col + T_cyc)/2``, ``T_R = (T_col - T_cyc)/2`` to its bounds.

        Parameters
        ----------
        u : array_like, shape (..., 2)

        Returns
        -------
        ndarray, shape (..., 2)
        """
        arr = self.check_input(u)
        p = self.params
        t_l = 0.5 * (arr[..., 0] + arr[..., 1])
        t_r = 0.5 * (arr[..., 0] - arr[..., 1])
        cl, cr = np.clip(t_l, p.thrust_min, p.thrust_max), np.clip(t_r, p.thrust_min, p.thrust_max)
        inside = (cl == t_l) & (cr == t_r)
        return np.where(inside[..., None], arr, np.stack([cl + cr, cl - cr], axis=-1))

    def trim(self, alpha: float = 0.0) -> FloatArray:
        """Inputs that hold the helicopter still at pitch ``alpha`` with ``phi = 0``, shape (2,).

        ``T_col* = M g l_alpha sin(alpha + alpha0) / L``; at ``alpha = 0`` this is
        ``g ((m_f + m_b) L - m_c l_c) / L`` (1.772 N for the default parameters), ``T_cyc* = 0``.
        """
        a = check_scalar(alpha, "alpha")
        return np.array([-self._c0 * math.sin(a + self._alpha0) / self._c1, 0.0])

    def _f(self, x: FloatArray, u: FloatArray) -> FloatArray:
        a, phi = x[..., 0], x[..., 2]
        t_col, t_cyc = u[..., 0], u[..., 1]
        sphi = np.sin(phi)
        acc_a = self._c0 * np.sin(a + self._alpha0) + self._c1 * np.cos(phi) * t_col
        acc_g = self._kz * np.cos(a) * sphi * t_col - self._hz * t_cyc * np.sin(a) * sphi
        acc_p = self._c2 * t_cyc + self._c3 * sphi
        return np.stack([x[..., 3], x[..., 4], x[..., 5], acc_a, acc_g, acc_p], axis=-1)

    def _dfdx(self, x: FloatArray, u: FloatArray) -> FloatArray:
        a, phi = x[..., 0], x[..., 2]
        t_col, t_cyc = u[..., 0], u[..., 1]
        sa, ca, sp, cp = np.sin(a), np.cos(a), np.sin(phi), np.cos(phi)
        out = np.zeros((*x.shape[:-1], 6, 6))
        out[..., 0, 3] = out[..., 1, 4] = out[..., 2, 5] = 1.0
        out[..., 3, 0] = self._c0 * np.cos(a + self._alpha0)
        out[..., 3, 2] = -self._c1 * sp * t_col
        out[..., 4, 0] = -self._kz * sa * sp * t_col - self._hz * t_cyc * ca * sp
        out[..., 4, 2] = self._kz * ca * cp * t_col - self._hz * t_cyc * sa * cp
        out[..., 5, 2] = self._c3 * cp
        return out

    def _dfdu(self, x: FloatArray, u: FloatArray) -> FloatArray:
        a, phi = x[..., 0], x[..., 2]
        sa, ca, sp, cp = np.sin(a), np.cos(a), np.sin(phi), np.cos(phi)
        out = np.zeros((*x.shape[:-1], 6, 2))
        out[..., 3, 0] = self._c1 * cp
        out[..., 4, 0] = self._kz * ca * sp
        out[..., 4, 1] = -self._hz * sa * sp
        out[..., 5, 1] = self._c2
        return out

    def __repr__(self) -> str:
        return f"Helicopter3DOF({self.params})"
