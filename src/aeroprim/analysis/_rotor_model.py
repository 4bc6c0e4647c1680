"""RotorPy's rotors as its ``Multirotor`` flies them: motor lag, thrust and moments from rotor speeds, rotor drag.

What ``rotorpy.vehicles.multirotor.Multirotor`` (RotorPy 3.0.0, ``_s_dot_fn`` and ``compute_body_wrench``, with
``aero=True`` as :func:`aeroprim.sim.fly` builds it) does between the controller's command and the rigid body::

    w_cmd = clip(sign(f) sqrt(|f| / k_eta), w_min, w_max),   f = A^-1 (u1, u2)   (the commanded rotor thrusts)
    w_i' = (w_cmd_i - w_i) / tau_m
    a_i = R^T (v - wind) + w x r_i                               (rotor i's airspeed in body axes)
    H_i = -w_i diag(k_d, k_d, k_z) a_i,   T_i = k_eta w_i^2 + k_h (a_i,x^2 + a_i,y^2)
    F_body = sum_i (H_i + T_i e3) + D,   D = -|R^T (v - wind)| diag(c_Dx, c_Dy, c_Dz) R^T (v - wind)
    M_body = sum_i r_i x (H_i + T_i e3) + sum_i dir_i k_m w_i^2 e3 - k_flap sum_i w_i (a_i x e3)

The formulas here work on any numbers with ``+``, ``-`` and ``*`` (floats, arrays,
:class:`~aeroprim.analysis._interval.Dual`, :class:`~aeroprim.analysis._interval.Dual2`), so the certificate's
field, its interval enclosures and its defect bound are one set of formulas. The frame's parasitic drag ``D``
(``|v|`` is not smooth at rest) is not among them: a vehicle with ``c_D != 0`` is refused (the Crazyflie's is 0).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from aeroprim._errors import ValidationError

__all__ = ["RotorModel", "body_wrench"]


@dataclass(frozen=True)
class RotorModel:
    """The rotors of a RotorPy vehicle, read from its parameter dictionary.

    Attributes
    ----------
    tau : float
        Motor time constant ``tau_m``, s.
    k_eta, k_m : float
        Thrust and yaw-moment coefficients, N/(rad/s)^2 and N m/(rad/s)^2.
    k_d, k_z, k_h, k_flap : float
        Rotor drag (H force), induced inflow, translational lift and flapping coefficients (0 when ``aero`` is off).
    positions : tuple of 3-tuples
        Rotor hubs in body axes, m.
    directions : tuple of float
        Spin directions (+-1).
    speed_min, speed_max : float
        Rotor speed limits, rad/s.
    unit : float
        rad/s per unit of the loop's rotor-speed states: they are ``W / unit``, with ``unit`` the hover speed
        ``sqrt(m g / (n k_eta))``, so that they are of the size of the other states' deviations and the metric
        stays well conditioned (a linear change of coordinates: rates are unchanged).
    """

    tau: float
    k_eta: float
    k_m: float
    k_d: float
    k_z: float
    k_h: float
    k_flap: float
    positions: tuple[tuple[float, float, float], ...]
    directions: tuple[float, ...]
    speed_min: float
    speed_max: float
    unit: float = 1.0

    @staticmethod
    def of(rotorpy: dict[str, Any], *, aero: bool = True) -> RotorModel:
        """From RotorPy's parameter dictionary (``QuadrotorParams.rotorpy``), as ``Multirotor(aero=aero)`` uses it."""
        drag = [float(rotorpy.get(k, 0.0)) for k in ("c_Dx", "c_Dy", "c_Dz")]
        if aero and any(drag):
            raise ValidationError(
                f"params: the frame's parasitic drag c_D = {drag} is not in the certified rotor model (its |v| is "
                f"not smooth at rest); certify this vehicle with model='rigid'")
        tau = float(rotorpy["tau_m"])
        if not tau > 0:
            raise ValidationError(f"params: expected a positive motor time constant tau_m, got {tau}")
        coef = {k: (float(rotorpy.get(k, 0.0)) if aero else 0.0) for k in ("k_d", "k_z", "k_h", "k_flap")}
        pos = tuple(tuple(float(c) for c in np.asarray(v, dtype=np.float64)) for v in rotorpy["rotor_pos"].values())
        hover = float(np.sqrt(float(rotorpy["mass"]) * 9.81 / (len(pos) * float(rotorpy["k_eta"]))))  # RotorPy's g
        return RotorModel(tau=tau, k_eta=float(rotorpy["k_eta"]), k_m=float(rotorpy["k_m"]), unit=hover,
                          positions=pos,  # type: ignore[arg-type]
                          directions=tuple(float(d) for d in rotorpy["rotor_directions"]),
                          speed_min=float(rotorpy["rotor_speed_min"]), speed_max=float(rotorpy["rotor_speed_max"]),
                          **coef)

    @property
    def n(self) -> int:
        """Number of rotors."""
        return len(self.positions)


def _sq(a: Any) -> Any:
    return a.sqr() if hasattr(a, "sqr") else a * a


def _total(terms: list[Any]) -> Any:
    out = terms[0]
    for t in terms[1:]:
        out = out + t
    return out


def body_wrench(rm: RotorModel, v_body: list[Any], w: list[Any], speeds: list[Any]) -> tuple[list[Any], list[Any]]:
    """Force and moment on the body (body axes) from the rotor speeds, RotorPy's ``compute_body_wrench``.

    Parameters
    ----------
    rm : RotorModel
    v_body : list of 3 numbers
        ``R^T (v - wind)``, m/s.
    w : list of 3 numbers
        Body rates, rad/s.
    speeds : list of ``rm.n`` numbers
        Rotor speeds, rad/s.

    Returns
    -------
    force, moment : list of 3 numbers each
        N and N m.
    """
    forces: list[list[Any]] = []
    moments: list[list[Any]] = []
    for i, r in enumerate(rm.positions):
        om = speeds[i]
        thrust = _sq(om) * rm.k_eta
        if rm.k_d or rm.k_z or rm.k_h or rm.k_flap:
            air = [v_body[0] + (w[1] * r[2] - w[2] * r[1]), v_body[1] + (w[2] * r[0] - w[0] * r[2]),
                   v_body[2] + (w[0] * r[1] - w[1] * r[0])]
            f = [om * air[0] * (-rm.k_d), om * air[1] * (-rm.k_d), om * air[2] * (-rm.k_z) + thrust]
            if rm.k_h:
                f[2] = f[2] + (_sq(air[0]) + _sq(air[1])) * rm.k_h
        else:
            air = []
            f = [om * 0.0, om * 0.0, thrust]
        m = [f[2] * r[1] - f[1] * r[2], f[0] * r[2] - f[2] * r[0], f[1] * r[0] - f[0] * r[1]]  # r x f
        m[2] = m[2] + _sq(om) * (rm.directions[i] * rm.k_m)
        if rm.k_flap:  # -k_flap w_i (a_i x e3) = -k_flap w_i (a_y, -a_x, 0)
            m[0] = m[0] - om * air[1] * rm.k_flap
            m[1] = m[1] + om * air[0] * rm.k_flap
        forces.append(f)
        moments.append(m)
    return ([_total([f[k] for f in forces]) for k in range(3)], [_total([m[k] for m in moments]) for k in range(3)])
