"""Fly a maneuver in RotorPy: its ``Multirotor`` (aerodynamics, motor lag) under its ``SE3Control``.

The trajectory is any RotorPy trajectory (a :class:`PrimitiveTrajectory`, RotorPy's ``MinSnap``, ...). The
flight starts at rest on the trajectory's start (its attitude level at the start heading, the rotors at
hover speed) and runs until RotorPy's exit condition, tested once the maneuver has ended: hovering at the
end within 2 cm, 3 cm/s and 0.02 rad (``complete``), a failure (``over_speed``, ``over_spin``, ...), or
``t_final`` (``timeout``: flown to the end, but not settled). What the flight reports is measured on what RotorPy flew.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from aeroprim._checks import check_positive
from aeroprim._errors import ValidationError
from aeroprim.sim._wind import DrydenWind, WindSpec
from aeroprim.systems import QuadrotorParams, quadrotor_params

__all__ = ["Flight", "fly"]

log = logging.getLogger(__name__)
FloatArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class Flight:
    """A flight as RotorPy flew it.

    Attributes
    ----------
    params : str
        The vehicle's parameter set.
    wind : WindSpec
    exit_status : str
        RotorPy's ``ExitStatus`` name, lower case (``complete``, ``timeout``, ``over_speed``, ...).
    t : ndarray, shape (n,)
        s.
    position, reference : ndarray, shape (n, 3)
        Flown and commanded position, m (world ENU).
    velocity : ndarray, shape (n, 3)
    quaternion : ndarray, shape (n, 4)
        ``[qx, qy, qz, qw]``.
    body_rates : ndarray, shape (n, 3)
    rotor_speeds : ndarray, shape (n, n_rotors)
        The rotors' actual speeds, rad/s.
    commanded_speeds : ndarray, shape (n, n_rotors)
        What SE3Control asked for before RotorPy clipped it to the rotors' range, rad/s.
    thrust : ndarray, shape (n,)
        The rotors' actual collective thrust, N.
    wind_velocity : ndarray, shape (n, 3)
    maneuver_end : float
        The time the trajectory reaches its end (``t_end`` of a primitive), s; the metrics cover [0, this].
    rotor_speed_range : tuple of float
    """

    params: str
    wind: WindSpec
    exit_status: str
    t: FloatArray
    position: FloatArray
    reference: FloatArray
    velocity: FloatArray
    quaternion: FloatArray
    body_rates: FloatArray
    rotor_speeds: FloatArray
    commanded_speeds: FloatArray
    thrust: FloatArray
    wind_velocity: FloatArray
    maneuver_end: float
    rotor_speed_range: tuple[float, float]

    @property
    def ok(self) -> bool:
        """Flown without failure (``complete`` or ``timeout``)."""
        return self.exit_status in ("complete", "timeout")

    @property
    def error(self) -> FloatArray:
        """Distance between flown and commanded position, m, shape (n,)."""
        return np.asarray(np.linalg.norm(self.position - self.reference, axis=1))

    def _during(self) -> NDArray[np.bool_]:
        return np.asarray(self.t <= self.maneuver_end + 1e-9)

    @property
    def rmse(self) -> float:
        """Root-mean-square tracking error over the maneuver, m."""
        e = self.error[self._during()]
        return float(np.sqrt(np.mean(e * e)))

    @property
    def max_error(self) -> float:
        """Largest tracking error over the maneuver, m."""
        return float(self.error[self._during()].max())

    @property
    def tilt(self) -> FloatArray:
        """Angle between body z and world z, rad, shape (n,)."""
        q = self.quaternion
        zz = 1.0 - 2.0 * (q[:, 0] ** 2 + q[:, 1] ** 2)
        return np.asarray(np.arccos(np.clip(zz, -1.0, 1.0)))

    @property
    def max_tilt(self) -> float:
        """Largest tilt of the flight, rad."""
        return float(self.tilt.max())

    @property
    def peak_thrust(self) -> float:
        """Largest collective thrust of the flight, N."""
        return float(self.thrust.max())

    @property
    def saturation_time(self) -> float:
        """Time during which SE3Control asked some rotor for more (or less) than it has, s."""
        lo, hi = self.rotor_speed_range
        c = self.commanded_speeds
        sat = np.any((c > hi * (1 + 1e-9)) | (c < lo - 1e-9 * hi), axis=1)
        return float(sat.sum() * (self.t[1] - self.t[0])) if self.t.size > 1 else 0.0

    @property
    def final_error(self) -> float:
        """Distance from the trajectory's end at the last sample, m."""
        return float(np.linalg.norm(self.position[-1] - self.reference[-1]))

    def metrics(self) -> dict[str, Any]:
        """The numbers people and ``--json`` see (SI units, radians)."""
        return {"params": self.params, "wind": self.wind.to_dict(), "exit_status": self.exit_status,
                "ok": self.ok, "duration": float(self.t[-1]), "maneuver_end": self.maneuver_end,
                "rmse": self.rmse, "max_error": self.max_error, "final_error": self.final_error,
                "max_tilt": self.max_tilt, "peak_thrust": self.peak_thrust,
                "saturation_time": self.saturation_time}

    def time_series(self) -> dict[str, FloatArray]:
        """Columns for a CSV/NPZ: t, position, reference, velocity, quaternion, rates, rotors, thrust, wind."""
        cols: dict[str, FloatArray] = {"t": self.t}
        for name, arr, labels in (("", self.position, "xyz"), ("ref_", self.reference, "xyz"),
                                  ("v", self.velocity, "xyz"), ("q", self.quaternion, "xyzw"),
                                  ("w", self.body_rates, "xyz"), ("wind_", self.wind_velocity, "xyz")):
            for i, c in enumerate(labels):
                cols[f"{name}{c}"] = arr[:, i]
        for i in range(self.rotor_speeds.shape[1]):
            cols[f"rotor{i + 1}"] = self.rotor_speeds[:, i]
        cols["thrust"] = self.thrust
        return cols


def _wind_profile(spec: WindSpec, dt: float, t_final: float, rng: np.random.Generator | int | None) -> Any:
    from rotorpy.wind.default_winds import ConstantWind, NoWind

    if spec.kind == "none":
        return NoWind()
    if spec.kind == "constant":
        return ConstantWind(*spec.mean)
    return DrydenWind(spec, dt, t_final, rng)


class _NoSensor:
    """RotorPy's simulate() asks an IMU and a motion-capture system for a reading every step; SE3Control is
    given the true state and the flight reads neither, so no reading is made (nor noise drawn)."""

    with_artifacts = False

    def measurement(self, *args: Any, **kwargs: Any) -> dict[str, FloatArray]:
        return {}


def fly(
    trajectory: Any,
    params: QuadrotorParams | str = "crazyflie",
    *,
    wind: WindSpec | None = None,
    dt: float = 0.01,
    t_final: float | None = None,
    maneuver_end: float | None = None,
    rng: np.random.Generator | int | None = None,
    start_offset: Any = None,
) -> Flight:
    """Fly ``trajectory`` in RotorPy with its SE3 controller.

    Parameters
    ----------
    trajectory : object with ``update(t) -> dict``
        E.g. :class:`PrimitiveTrajectory` (its ``t_end`` is the maneuver's end) or RotorPy's ``MinSnap``.
    params : QuadrotorParams or str
        ``"crazyflie"`` or ``"px4-sih"`` (RotorPy's parameter sets).
    wind : WindSpec, optional
        Default: none.
    dt : float
        Simulator step, s (RotorPy's 100 Hz by default).
    t_final : float, optional
        Longest flight, s; default the maneuver's end + 3 s.
    maneuver_end : float, optional
        End of the maneuver, s (default the trajectory's ``t_end``, else ``t_final - 3``).
    rng : numpy.random.Generator, int or None
        Seeds the Dryden gusts.
    start_offset : array_like, shape (3,) or (6,), optional
        The flight starts this far off the trajectory's start: position (m)[, then velocity (m/s)], for
        Monte-Carlo draws of the initial state.

    Returns
    -------
    Flight
    """
    from rotorpy.controllers.quadrotor_control import SE3Control
    from rotorpy.estimators.nullestimator import NullEstimator
    from rotorpy.simulate import simulate, traj_end_exit
    from rotorpy.vehicles.multirotor import Multirotor
    from rotorpy.world import World

    p = quadrotor_params(params) if isinstance(params, str) else params
    if not isinstance(p, QuadrotorParams):
        raise ValidationError(f"params: expected QuadrotorParams or a name, got {type(params).__name__}")
    dt = check_positive(dt, "dt")
    end = maneuver_end if maneuver_end is not None else getattr(trajectory, "t_end", None)
    if t_final is None:
        if end is None:
            raise ValidationError("t_final: expected a flight length for a trajectory without t_end")
        t_final = float(end) + 3.0
    t_final = check_positive(t_final, "t_final")
    end = float(t_final - 3.0 if end is None else end)
    spec = WindSpec() if wind is None else wind
    first = trajectory.update(0.0)
    yaw0 = float(first["yaw"])
    hover = float(np.sqrt(p.weight / (p.n_rotors * p.k_eta)))
    x0 = {"x": np.array(first["x"], dtype=np.float64), "v": np.array(first["x_dot"], dtype=np.float64),
          "q": np.array([0.0, 0.0, np.sin(yaw0 / 2), np.cos(yaw0 / 2)]), "w": np.zeros(3),
          "wind": np.zeros(3), "rotor_speeds": np.full(p.n_rotors, hover)}
    if start_offset is not None:
        off = np.asarray(start_offset, dtype=np.float64).ravel()
        if off.shape not in ((3,), (6,)) or not np.all(np.isfinite(off)):
            raise ValidationError(f"start_offset: expected 3 or 6 finite numbers, got shape {off.shape}")
        x0["x"] = x0["x"] + off[:3]
        if off.size == 6:
            x0["v"] = x0["v"] + off[3:]
    vehicle = Multirotor(p.rotorpy, initial_state=x0, control_abstraction="cmd_motor_speeds")
    controller = SE3Control(p.rotorpy)
    world = World({"bounds": {"extents": [-1e4, 1e4, -1e4, 1e4, -1e4, 1e4]}, "blocks": []})
    settled = traj_end_exit(x0, trajectory)

    def terminate(t: float, s: dict[str, Any]) -> Any:  # RotorPy's hover-at-the-end exit, after the maneuver
        return settled(t, s) if t >= end - 1e-9 else None

    out = simulate(world, x0, vehicle, controller, trajectory, _wind_profile(spec, dt, t_final, rng), _NoSensor(),
                   _NoSensor(), NullEstimator(), t_final, dt, 0.0, False, terminate=terminate)
    time, state, control, flat, exit_status = out[0], out[1], out[2], out[3], out[8]
    rotors = np.asarray(state["rotor_speeds"], dtype=np.float64)
    flight = Flight(
        params=p.name, wind=spec, exit_status=str(exit_status.name).lower(), t=np.asarray(time),
        position=np.asarray(state["x"]), reference=np.asarray(flat["x"]), velocity=np.asarray(state["v"]),
        quaternion=np.asarray(state["q"]), body_rates=np.asarray(state["w"]), rotor_speeds=rotors,
        commanded_speeds=np.asarray(control["cmd_motor_speeds"], dtype=np.float64),
        thrust=p.k_eta * np.sum(rotors * rotors, axis=1), wind_velocity=np.asarray(state["wind"]),
        maneuver_end=end, rotor_speed_range=(p.limits.rotor_speed_min, p.limits.rotor_speed_max))
    log.info("flew %s on %s: %s, rmse %.3g m", type(trajectory).__name__, p.name, flight.exit_status, flight.rmse)
    return flight
