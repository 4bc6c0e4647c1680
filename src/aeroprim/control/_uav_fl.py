"""Input-output linearization of the 2D UAV with dynamic extension (eqs. 43-46) and its feedforward (eqs. 37-41).

Output ``eta = (x, y)``; an integrator ``zeta = v`` with input ``a`` is added, so that
``eta'' = [[cos b, -zeta sin b], [sin b, zeta cos b]] (a, w)`` (eq. 43) and::

    (a, w) = M(b, zeta)^-1 (u1, u2)                                     (44)
    u1 = x_d'' + k_p1 (x_d - x) + k_d1 (x_d' - x')                      (45)
    u2 = y_d'' + k_p2 (y_d - y) + k_d2 (y_d' - y')                      (46)

``det M = zeta``: at rest the law is singular. Where ``|zeta| < zeta_min`` the inverse uses
``zeta_min`` with the sign of ``zeta`` (``+`` at exactly zero): ``a = cos b u1 + sin b u2`` is regular and
accelerates the vehicle along the demanded direction, and ``w`` stays bounded (and is clipped to the turn-rate
limit). The integrator stops at the speed limits (no wind-up) and the vehicle receives ``v = zeta``.

The output is ``(x, y)`` only: the heading is whatever the path makes it, and where the vehicle slows to a stop
(the end of a point-to-point maneuver) the regularized ``w = (-sin b u1 + cos b u2) / zeta_min`` turns it by the
residual lateral error, so a flight to ``(x, y, 0)`` can end at any heading (-70.7 deg measured to (1, 1, 0)).
With ``k_beta > 0`` (:class:`UnicycleIOLGains`) and a reference that names ``beta``, the turn rate is blended
with heading regulation where the reference slows down::

    s = min(1, |(x_d', y_d')| / heading_speed)
    w = s w_IO + (1 - s) (beta_d' + k_beta wrap(beta_d - beta))

so the vehicle is steered by its path while it moves and turns to the reference's heading where the reference
stops (at the start and the end of a maneuver). ``k_beta = 0`` (the default) is eqs. 44-46 as above.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from aeroprim._checks import check_positive, check_scalar
from aeroprim._errors import ValidationError
from aeroprim.control._reference import Reference
from aeroprim.control._track import Controller
from aeroprim.systems import Policy, System, Unicycle2D

__all__ = ["UnicycleFeedforward", "UnicycleIOLGains", "UnicycleIOLinearization"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class UnicycleIOLGains:
    """Gains of eqs. 45-46 and the regularization of eq. 44.

    Attributes
    ----------
    kp1, kd1, kp2, kd2 : float
        Position (1/s^2) and velocity (1/s) gains in x and y; default a double pole at -1 rad/s.
    zeta_min : float
        Smallest ``|v|`` used in the inverse of eq. 44, m/s.
    a_max : float
        Bound on the commanded acceleration ``a``, m/s^2.
    v0 : float
        Initial speed of the added integrator, m/s.
    k_beta : float
        Heading gain, 1/s, where the reference slows down (see the module docstring); 0 (default): none.
    heading_speed : float
        Reference speed below which heading regulation takes over (linearly), m/s.
    """

    kp1: float = 1.0
    kd1: float = 2.0
    kp2: float = 1.0
    kd2: float = 2.0
    zeta_min: float = 0.05
    a_max: float = 2.0
    v0: float = 0.0
    k_beta: float = 0.0
    heading_speed: float = 0.1

    def __post_init__(self) -> None:
        for name in ("kp1", "kd1", "kp2", "kd2", "zeta_min", "a_max", "heading_speed"):
            object.__setattr__(self, name, check_positive(getattr(self, name), name))
        object.__setattr__(self, "v0", check_scalar(self.v0, "v0"))
        object.__setattr__(self, "k_beta", check_positive(self.k_beta, "k_beta", allow_zero=True))


class _ExtendedUnicycle(System):
    """The unicycle with the speed as a state: ``(x, y, beta, v)``, inputs ``(a, w)``."""

    name = "uav2d+integrator"
    state_names = ("x", "y", "beta", "v")
    state_units = ("m", "m", "rad", "m/s")
    input_names = ("a", "w")
    input_units = ("m/s^2", "rad/s")

    def __init__(self, base: Unicycle2D, a_max: float) -> None:
        self.base = base
        self.a_max = a_max

    @property
    def input_lower(self) -> FloatArray:
        return np.array([-self.a_max, self.base.params.w_min])

    @property
    def input_upper(self) -> FloatArray:
        return np.array([self.a_max, self.base.params.w_max])

    def _f(self, x: FloatArray, u: FloatArray) -> FloatArray:
        # The closed loops' inner loop (four calls per RK4 step): minimum/maximum and one output array instead of
        # clip and stack, the same numbers with less overhead.
        p = self.base.params
        zeta, a = x[..., 3], u[..., 0]
        v = np.minimum(np.maximum(zeta, p.v_min), p.v_max)
        stop = ((zeta >= p.v_max) & (a > 0)) | ((zeta <= p.v_min) & (a < 0))
        lead = x.shape[:-1] if x.shape[:-1] == u.shape[:-1] else np.broadcast_shapes(x.shape[:-1], u.shape[:-1])
        out = np.empty((*lead, 4))
        out[..., 0] = v * np.cos(x[..., 2])
        out[..., 1] = v * np.sin(x[..., 2])
        out[..., 2] = u[..., 1]
        out[..., 3] = np.where(stop, 0.0, a)
        return out

    def _dfdx(self, x: FloatArray, u: FloatArray) -> FloatArray:  # inside the speed limits
        b, v = x[..., 2], x[..., 3]
        out = np.zeros((*x.shape[:-1], 4, 4))
        out[..., 0, 2], out[..., 0, 3] = -v * np.sin(b), np.cos(b)
        out[..., 1, 2], out[..., 1, 3] = v * np.cos(b), np.sin(b)
        return out

    def _dfdu(self, x: FloatArray, u: FloatArray) -> FloatArray:
        out = np.zeros((*x.shape[:-1], 4, 2))
        out[..., 2, 1] = out[..., 3, 0] = 1.0
        return out


def _unicycle(system: System) -> Unicycle2D:
    if not isinstance(system, Unicycle2D):
        raise ValidationError(f"system: expected a Unicycle2D, got {type(system).__name__}")
    return system


def _xy(reference: Reference) -> tuple[int, int]:
    if "x" not in reference.names or "y" not in reference.names:
        raise ValidationError(f"reference: expected a reference that names 'x' and 'y', got {reference.names}")
    return reference.names.index("x"), reference.names.index("y")


class UnicycleIOLinearization(Controller):
    """Eqs. 43-46 with the ``v = 0`` singularity regularized (see the module docstring).

    Accepts a batch of references (one reference row per state row, see :class:`Controller`).

    Parameters
    ----------
    gains : UnicycleIOLGains, optional
    """

    batched_references = True

    def __init__(self, gains: UnicycleIOLGains | None = None) -> None:
        if gains is not None and not isinstance(gains, UnicycleIOLGains):
            raise ValidationError(f"gains: expected UnicycleIOLGains or None, got {type(gains).__name__}")
        self.gains = gains if gains is not None else UnicycleIOLGains()

    def plant(self, system: System) -> System:
        return _ExtendedUnicycle(_unicycle(system), self.gains.a_max)

    def initial_state(self, system: System, x0: FloatArray) -> FloatArray:
        return np.append(x0, self.gains.v0)

    def vehicle_state(self, system: System, x_plant: FloatArray) -> FloatArray:
        return np.asarray(x_plant[..., :3])

    def vehicle_input(self, system: System, x_plant: FloatArray, u_plant: FloatArray) -> FloatArray:
        p = _unicycle(system).params
        return np.stack([np.clip(x_plant[..., 3], p.v_min, p.v_max), u_plant[..., 1]], axis=-1)

    def policy(self, system: System, reference: Reference) -> Policy:
        p = _unicycle(system).params
        ix, iy = _xy(reference)
        g = self.gains
        ib = reference.names.index("beta") if g.k_beta > 0 and "beta" in reference.names else None

        def law(t: float, x: FloatArray) -> FloatArray:
            y, yd, ydd = reference.at(t)
            b, zeta = x[..., 2], x[..., 3]
            v = np.minimum(np.maximum(zeta, p.v_min), p.v_max)  # np.clip's numbers, less overhead
            cb, sb = np.cos(b), np.sin(b)
            u1 = ydd[..., ix] + g.kp1 * (y[..., ix] - x[..., 0]) + g.kd1 * (yd[..., ix] - v * cb)
            u2 = ydd[..., iy] + g.kp2 * (y[..., iy] - x[..., 1]) + g.kd2 * (yd[..., iy] - v * sb)
            sign = np.where(zeta < 0, -1.0, 1.0)
            zeta_eff = np.where(np.abs(zeta) < g.zeta_min, sign * g.zeta_min, zeta)
            w = (-sb * u1 + cb * u2) / zeta_eff
            if ib is not None:
                s = np.minimum(1.0, np.hypot(yd[..., ix], yd[..., iy]) / g.heading_speed)
                err = np.angle(np.exp(1j * (y[..., ib] - b)))
                w = s * w + (1.0 - s) * (yd[..., ib] + g.k_beta * err)
            out = np.empty((*np.shape(w), 2))
            out[..., 0] = cb * u1 + sb * u2
            out[..., 1] = w
            return out

        return law


class UnicycleFeedforward(Controller):
    """Open-loop inputs from the reference's derivatives (eqs. 37-41): the DMP drives the UAV directly.

    ``v_d = sign * sqrt(x_d'^2 + y_d'^2)``, ``w_d = (x_d' y_d'' - y_d' x_d'') / (x_d'^2 + y_d'^2)`` (the
    derivative of ``atan2(y_d', x_d')``; eq. 38 as printed repeats a factor). Below ``speed_min`` the turn
    rate is set to zero (the heading of a reference at rest is undefined). Accepts a batch of references.

    Parameters
    ----------
    reverse : bool
        Drive backwards (the minus sign of eq. 37).
    speed_min : float
        m/s.
    """

    batched_references = True

    def __init__(self, *, reverse: bool = False, speed_min: float = 1e-3) -> None:
        self.sign = -1.0 if reverse else 1.0
        self.speed_min = check_positive(speed_min, "speed_min")

    def _law(self, yd: FloatArray, ydd: FloatArray, ix: int, iy: int) -> FloatArray:
        """Eqs. 37-41 on reference rates (..., D) and accelerations (..., D): ``(v_d, w_d)``, shape (..., 2)."""
        xd, yv = yd[..., ix], yd[..., iy]
        sq = xd**2 + yv**2
        moving = sq > self.speed_min**2
        w = np.where(moving, (xd * ydd[..., iy] - yv * ydd[..., ix]) / np.where(moving, sq, 1.0), 0.0)
        return np.stack([self.sign * np.sqrt(sq), w], axis=-1)

    def inputs(self, reference: Reference, t: ArrayLike) -> FloatArray:
        """The feedforward inputs ``(v_d, w_d)`` at times ``t`` (N,): shape (N, 2), or (*B, N, 2) for a batch."""
        _, yd, ydd = reference.at(np.atleast_1d(np.asarray(t, dtype=np.float64)))
        return self._law(yd, ydd, *_xy(reference))

    def policy(self, system: System, reference: Reference) -> Policy:
        _unicycle(system)
        ix, iy = _xy(reference)

        def law(t: float, x: FloatArray) -> FloatArray:
            _, yd, ydd = reference.at(t)
            u = self._law(yd, ydd, ix, iy)
            return np.broadcast_to(u, (*np.broadcast_shapes(x.shape[:-1], u.shape[:-1]), 2))

        return law
