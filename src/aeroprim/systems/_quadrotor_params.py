"""Quadrotor parameter sets (Crazyflie 2.x, PX4 SIH quad-x) and the limits that make a maneuver flyable.

Every physical number is RotorPy 3.0.0's (``rotorpy/vehicles/crazyflie_params.py`` and
``rotorpy/vehicles/px4_sihsim_quadx_params.py``, https://github.com/spencerfolk/rotorpy), read from the
installed package at construction so the model flies exactly the vehicle RotorPy simulates:

- Crazyflie 2.x: mass 0.03 kg, inertia diag(1.43e-5, 1.43e-5, 2.89e-5) kg m^2, arm 0.043 m, thrust coefficient
  k_eta = 2.3e-8 N/(rad/s)^2 (Forster 2015, "System Identification of the Crazyflie 2.0 Nano Quadrocopter"),
  rotor speeds 0..2500 rad/s: at most 4 * 0.144 N = 0.575 N of thrust, a thrust-to-weight ratio of 1.95.
- PX4 SIH quad-x (PX4's ``10040_sihsim_quadx`` airframe: SIH_MASS, SIH_IXX..., SIH_T_MAX): mass 1 kg,
  inertia diag(0.025, 0.025, 0.03) kg m^2, k_eta = 5e-6, rotor speeds 0..1000 rad/s: 20 N, thrust-to-weight 2.04.

The tilt and body-rate limits are not RotorPy's (it has none); they are stated tolerances of the feasibility
check: 45 deg of tilt for both (PX4's default ``MPC_TILTMAX_AIR``), body rates 220 deg/s for the PX4 vehicle
(PX4's default ``MC_ROLLRATE_MAX``/``MC_PITCHRATE_MAX``) and 2000 deg/s for the Crazyflie (the full range of
the BMI088 gyroscope of the Crazyflie 2.1).
"""

from __future__ import annotations

import importlib
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from aeroprim._checks import check_array, check_choice, check_positive
from aeroprim._errors import ValidationError

__all__ = ["QUADROTOR_PARAMS", "QuadrotorLimits", "QuadrotorParams", "quadrotor_params"]

FloatArray = NDArray[np.float64]

#: Parameter sets by name, with the RotorPy module that holds them.
_SOURCES: dict[str, str] = {
    "crazyflie": "rotorpy.vehicles.crazyflie_params",
    "px4-sih": "rotorpy.vehicles.px4_sihsim_quadx_params",
}
QUADROTOR_PARAMS: tuple[str, ...] = tuple(_SOURCES)

_LIMITS: dict[str, tuple[float, float]] = {  # (tilt_max, body_rate_max), rad and rad/s; see the module docstring
    "crazyflie": (math.radians(45.0), math.radians(2000.0)),
    "px4-sih": (math.radians(45.0), math.radians(220.0)),
}


@dataclass(frozen=True)
class QuadrotorLimits:
    """What a maneuver may demand of the vehicle.

    Attributes
    ----------
    rotor_speed_min, rotor_speed_max : float
        Range of every rotor's speed, rad/s (RotorPy's); the thrust and torque limits follow from it.
    tilt_max : float
        Largest angle between the body z axis and the vertical, rad.
    body_rate_max : float
        Largest magnitude of any body rate, rad/s.
    """

    rotor_speed_min: float
    rotor_speed_max: float
    tilt_max: float
    body_rate_max: float

    def __post_init__(self) -> None:
        lo = check_positive(self.rotor_speed_min, "rotor_speed_min", allow_zero=True)
        hi = check_positive(self.rotor_speed_max, "rotor_speed_max")
        if not lo < hi:
            raise ValidationError(f"rotor_speed_min, rotor_speed_max: expected min < max, got {lo:g} and {hi:g}")
        tilt = check_positive(self.tilt_max, "tilt_max")
        if tilt >= math.pi / 2:
            raise ValidationError(f"tilt_max: expected an angle below pi/2 rad, got {tilt:g}")
        check_positive(self.body_rate_max, "body_rate_max")


@dataclass(frozen=True, eq=False)
class QuadrotorParams:
    """A rigid quadrotor with fixed-pitch rotors along its body z axis.

    Attributes
    ----------
    name : str
        ``"crazyflie"``, ``"px4-sih"`` or a user's name.
    mass : float
        kg.
    inertia : ndarray, shape (3, 3)
        About the centre of mass in body axes, kg m^2.
    rotor_positions : ndarray, shape (n_rotors, 3)
        Relative to the centre of mass, body axes (x forward, y left, z up), m.
    rotor_directions : ndarray, shape (n_rotors,)
        +1 or -1: the sign of each rotor's reaction torque about body z (RotorPy's convention).
    k_eta : float
        Thrust coefficient: a rotor at speed w pushes ``k_eta w^2``, N/(rad/s)^2.
    k_m : float
        Yaw-moment coefficient, N m/(rad/s)^2.
    limits : QuadrotorLimits
    gravity : float
        m/s^2 (RotorPy's 9.81).
    rotorpy : dict
        The RotorPy parameter dictionary the vehicle was made from (what :mod:`aeroprim.sim` flies).
    """

    name: str
    mass: float
    inertia: FloatArray
    rotor_positions: FloatArray
    rotor_directions: FloatArray
    k_eta: float
    k_m: float
    limits: QuadrotorLimits
    gravity: float = 9.81
    rotorpy: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        check_positive(self.mass, "mass")
        inertia = check_array(self.inertia, "inertia", shape=(3, 3))
        if not np.allclose(inertia, inertia.T) or np.any(np.linalg.eigvalsh(inertia) <= 0):
            raise ValidationError(f"inertia: expected a symmetric positive definite matrix, got {inertia.tolist()}")
        pos = check_array(self.rotor_positions, "rotor_positions", ndim=2)
        if pos.shape[1] != 3 or pos.shape[0] < 4:
            raise ValidationError(f"rotor_positions: expected shape (n_rotors >= 4, 3), got {pos.shape}")
        dirs = check_array(self.rotor_directions, "rotor_directions", shape=(pos.shape[0],))
        if not np.all(np.abs(dirs) == 1.0):
            raise ValidationError(f"rotor_directions: expected +1 or -1 per rotor, got {dirs.tolist()}")
        check_positive(self.k_eta, "k_eta")
        check_positive(self.k_m, "k_m")
        check_positive(self.gravity, "gravity")
        if not isinstance(self.limits, QuadrotorLimits):
            raise ValidationError(f"limits: expected QuadrotorLimits, got {type(self.limits).__name__}")
        for name, arr in (("inertia", inertia), ("rotor_positions", pos), ("rotor_directions", dirs)):
            arr = arr.copy()
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        object.__setattr__(self, "mass", float(self.mass))

    @property
    def n_rotors(self) -> int:
        """Number of rotors."""
        return int(self.rotor_positions.shape[0])

    @property
    def weight(self) -> float:
        """``m g``, N."""
        return self.mass * self.gravity

    @property
    def thrust_max(self) -> float:
        """Largest collective thrust, every rotor at full speed, N."""
        return self.n_rotors * self.k_eta * self.limits.rotor_speed_max**2

    @property
    def thrust_min(self) -> float:
        """Smallest collective thrust, every rotor at its lowest speed, N."""
        return self.n_rotors * self.k_eta * self.limits.rotor_speed_min**2

    @property
    def thrust_to_weight(self) -> float:
        """``thrust_max / weight``."""
        return self.thrust_max / self.weight

    @property
    def allocation(self) -> FloatArray:
        """Rotor thrusts -> (collective thrust, body torques): shape (4, n_rotors), as RotorPy's ``f_to_TM``."""
        arm = np.cross(self.rotor_positions, np.array([0.0, 0.0, 1.0]))[:, :2].T  # torque of unit thrust
        return np.vstack([np.ones(self.n_rotors), arm, (self.k_m / self.k_eta) * self.rotor_directions])

    def __repr__(self) -> str:
        return (f"QuadrotorParams({self.name!r}, mass={self.mass:g} kg, thrust_to_weight="
                f"{self.thrust_to_weight:.2f})")


def _from_rotorpy(name: str, d: dict[str, Any]) -> QuadrotorParams:
    inertia = np.array([[d["Ixx"], d["Ixy"], d["Ixz"]], [d["Ixy"], d["Iyy"], d["Iyz"]],
                        [d["Ixz"], d["Iyz"], d["Izz"]]], dtype=np.float64)
    rotors = np.array([d["rotor_pos"][k] for k in d["rotor_pos"]], dtype=np.float64)
    tilt, rate = _LIMITS[name]
    limits = QuadrotorLimits(rotor_speed_min=float(d["rotor_speed_min"]),
                             rotor_speed_max=float(d["rotor_speed_max"]), tilt_max=tilt, body_rate_max=rate)
    return QuadrotorParams(name=name, mass=float(d["mass"]), inertia=inertia, rotor_positions=rotors,
                           rotor_directions=np.asarray(d["rotor_directions"], dtype=np.float64),
                           k_eta=float(d["k_eta"]), k_m=float(d["k_m"]), limits=limits, rotorpy=dict(d))


def quadrotor_params(name: str = "crazyflie") -> QuadrotorParams:
    """A published parameter set by name.

    Parameters
    ----------
    name : {"crazyflie", "px4-sih"}

    Raises
    ------
    UnknownNameError
        ``name`` is not one of :data:`QUADROTOR_PARAMS`.
    """
    check_choice(name, "name", QUADROTOR_PARAMS)
    module = importlib.import_module(_SOURCES[name])
    return _from_rotorpy(name, dict(module.quad_params))
