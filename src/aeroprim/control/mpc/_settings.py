"""Frozen settings of the multiple-shooting MPC of the 2D UAV (unicycle, eq. 34 of Perk & Inalhan 2022).

The defaults are the point-stabilization setup of the paper's ref. [43] (M. W. Mehrez, "MPC and MHE
implementation in MATLAB using CasADi"), as fixed in DESIGN.md: sample time 0.2 s, horizon 10,
v in [-0.6, 0.6] m/s, w in [-pi/4, pi/4] rad/s, Q = diag(1, 5, 0.1), R = diag(0.5, 0.05), x and y in [-2, 2] m,
stop when ||x - x_goal|| <= 1e-2 or after 20 s.

Like ref. [43] (a quadratic cost without terminal ingredients), the stabilizer reaches the reference goal
but may stall a few centimetres short of other goals (a nonholonomic vehicle has to manoeuvre to correct a
lateral offset, which the short horizon does not pay for). The command line and library builds use the
named preset ``stabilize_preset("default")`` (:mod:`aeroprim.control.mpc._presets`: a terminal constraint over
30 samples, which reaches every goal of a grid over the box) and offer ref. [43] as ``"paper"``.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from dataclasses import fields as dataclass_fields
from typing import Any

import numpy as np

from aeroprim._checks import check_array, check_choice, check_int, check_positive, check_scalar
from aeroprim._errors import UnknownNameError, ValidationError

__all__ = ["COLD_STARTS", "INTEGRATORS", "MPCSettings", "TrackingSettings", "settings_from_dict"]

#: Prediction models inside the NLP: explicit Euler (as in ref. [43]) or classical Runge-Kutta 4.
INTEGRATORS: tuple[str, ...] = ("euler", "rk4")

#: First guesses of a cold solve: the vehicle at rest, or a turn-drive-turn path to the goal
#: (:func:`aeroprim.control.mpc._guess.turn_drive_turn`).
COLD_STARTS: tuple[str, ...] = ("rest", "path")

_INF = math.inf


def _pair(value: Any, name: str) -> tuple[float, float]:
    arr = check_array(value, name, shape=(2,))
    if not arr[0] < arr[1]:
        raise ValidationError(f"{name}: expected (lower, upper) with lower < upper, got {tuple(arr.tolist())}")
    return (float(arr[0]), float(arr[1]))


def _weights(value: Any, name: str, size: int) -> tuple[float, ...]:
    arr = check_array(value, name, shape=(size,))
    if np.any(arr < 0):
        raise ValidationError(f"{name}: expected non-negative diagonal weights, got {tuple(arr.tolist())}")
    return tuple(float(a) for a in arr)


def _bounds(lower: Any, upper: Any) -> tuple[tuple[float, ...], tuple[float, ...]]:
    lo = check_array(lower, "state_lower", shape=(3,), finite=False)
    hi = check_array(upper, "state_upper", shape=(3,), finite=False)
    if np.any(np.isnan(lo)) or np.any(np.isnan(hi)):
        raise ValidationError("state_lower/state_upper: expected numbers or +-inf, got NaN")
    if np.any(lo >= hi):
        i = int(np.argmax(lo >= hi))
        raise ValidationError(
            f"state_lower/state_upper: expected lower < upper for every state, got {lo[i]} >= {hi[i]} at index {i}"
        )
    return tuple(float(a) for a in lo), tuple(float(a) for a in hi)


@dataclass(frozen=True)
class _CommonSettings:
    """Settings shared by point stabilization and tracking (see the subclasses for the fields)."""

    dt: float = 0.2
    horizon: int = 10
    v_limits: tuple[float, float] = (-0.6, 0.6)
    w_limits: tuple[float, float] = (-math.pi / 4, math.pi / 4)
    state_lower: tuple[float, float, float] = (-2.0, -2.0, -_INF)
    state_upper: tuple[float, float, float] = (2.0, 2.0, _INF)
    q: tuple[float, float, float] = (1.0, 5.0, 0.1)
    r: tuple[float, float] = (0.5, 0.05)
    r_delta: tuple[float, float] = (0.0, 0.0)
    q_terminal: tuple[float, float, float] = (0.0, 0.0, 0.0)
    integrator: str = "rk4"
    terminal_constraint: bool = False
    warm_start: bool = True
    tol: float = 1e-8
    max_iter: int = 100
    plant_substeps: int = 10
    plant_integrator: str = "rk4"
    cold_start: str = "rest"

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "dt", check_positive(self.dt, "dt"))
        set_(self, "horizon", check_int(self.horizon, "horizon", minimum=1))
        set_(self, "v_limits", _pair(self.v_limits, "v_limits"))
        set_(self, "w_limits", _pair(self.w_limits, "w_limits"))
        lo, hi = _bounds(self.state_lower, self.state_upper)
        set_(self, "state_lower", lo)
        set_(self, "state_upper", hi)
        set_(self, "q", _weights(self.q, "q", 3))
        set_(self, "r", _weights(self.r, "r", 2))
        set_(self, "r_delta", _weights(self.r_delta, "r_delta", 2))
        set_(self, "q_terminal", _weights(self.q_terminal, "q_terminal", 3))
        set_(self, "integrator", check_choice(self.integrator, "integrator", INTEGRATORS))
        for flag in ("terminal_constraint", "warm_start"):
            if not isinstance(getattr(self, flag), bool):
                raise ValidationError(f"{flag}: expected True or False, got {getattr(self, flag)!r}")
        set_(self, "tol", check_positive(self.tol, "tol"))
        set_(self, "max_iter", check_int(self.max_iter, "max_iter", minimum=1))
        set_(self, "plant_substeps", check_int(self.plant_substeps, "plant_substeps", minimum=1))
        set_(self, "plant_integrator", check_choice(self.plant_integrator, "plant_integrator", INTEGRATORS))
        set_(self, "cold_start", check_choice(self.cold_start, "cold_start", COLD_STARTS))
        if sum(self.q) + sum(self.r) + sum(self.r_delta) + sum(self.q_terminal) == 0:
            raise ValidationError("q, r, r_delta, q_terminal: expected at least one positive weight, got all zero")

    @property
    def input_lower(self) -> np.ndarray:
        """Lower input bounds ``(v_min, w_min)``, shape (2,)."""
        return np.array([self.v_limits[0], self.w_limits[0]])

    @property
    def input_upper(self) -> np.ndarray:
        """Upper input bounds ``(v_max, w_max)``, shape (2,)."""
        return np.array([self.v_limits[1], self.w_limits[1]])

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-compatible mapping (infinite bounds as ``None``) with a ``kind`` entry."""
        out: dict[str, Any] = {"kind": type(self).__name__}
        for key, value in asdict(self).items():
            if isinstance(value, tuple):
                value = [None if isinstance(v, float) and not math.isfinite(v) else v for v in value]
            out[key] = value
        return out


@dataclass(frozen=True)
class MPCSettings(_CommonSettings):
    """Point-stabilization MPC of the 2D UAV, state ``(x, y, beta)``, input ``(v, w)``.

    Attributes
    ----------
    dt : float
        Sample time in s (the input is held constant over a sample). Default 0.2.
    horizon : int
        Prediction horizon N in samples. Default 10.
    v_limits, w_limits : (float, float)
        Bounds of the airspeed v in m/s and of the turn rate w in rad/s.
    state_lower, state_upper : (float, float, float)
        Bounds of (x, y, beta) in m, m, rad on every predicted state; +-inf for none.
    q : (float, float, float)
        Diagonal of the stage weight Q on ``x_k - x_goal``. Default (1, 5, 0.1).
    r : (float, float)
        Diagonal of the stage weight R on ``u_k``. Default (0.5, 0.05).
    r_delta : (float, float)
        Diagonal weight on the input change ``u_k - u_{k-1}`` (``u_{-1}`` is the input applied last). Default 0.
    q_terminal : (float, float, float)
        Diagonal of the terminal weight on ``x_N - x_goal``. Default 0 (as in ref. [43]).
    integrator : {"rk4", "euler"}
        Prediction model inside the NLP, one step per sample. Default RK4: ref. [43] predicts with Euler
        and moves its vehicle with the same Euler step (``integrator="euler", plant_integrator="euler",
        plant_substeps=1`` reproduces that); with Euler prediction on the accurately integrated plant the
        reference setup stalls about 2 cm short of the goal, with RK4 it arrives.
    terminal_constraint : bool
        Require ``x_N = x_goal`` (makes short horizons infeasible far from the goal).
    warm_start : bool
        Start each solve from the shifted previous solution and its multipliers.
    tol : float
        IPOPT's convergence tolerance.
    max_iter : int
        IPOPT's iteration limit per step.
    plant_substeps : int
        Integration steps per sample with which the plant (:class:`aeroprim.systems.Unicycle2D`) is
        simulated under the held input; the fine trajectory is kept (``dt / plant_substeps`` apart).
    plant_integrator : {"rk4", "euler"}
        How the plant is integrated: RK4 (close to the exact solution; default) or explicit Euler (ref. [43]
        moves its simulated vehicle by one Euler step per sample: ``plant_substeps=1``).
    cold_start : {"rest", "path"}
        First guess of a cold solve (the first sample, or after a failure): the vehicle held at rest
        (default, ref. [43]), or a feasible turn-drive-turn path to the goal (escapes the saddle point of
        a vehicle at rest with a purely lateral goal; meets a terminal constraint when the horizon is long).
    goal_tolerance : float
        Stop when the Euclidean norm of ``x - x_goal`` (all three states) is at most this. Default 1e-2.
    max_time : float
        Stop after this many seconds of simulated time. Default 20.
    relax_terminal : bool
        With ``terminal_constraint``: a sample whose constrained problem IPOPT cannot solve (the goal is
        beyond what the horizon can reach) is solved without the constraint, with the terminal weight
        ``q_terminal`` instead. Default False (such a sample raises :class:`SolverError`).
    """

    goal_tolerance: float = 1e-2
    max_time: float = 20.0
    relax_terminal: bool = False

    def __post_init__(self) -> None:
        super().__post_init__()
        if not isinstance(self.relax_terminal, bool):
            raise ValidationError(f"relax_terminal: expected True or False, got {self.relax_terminal!r}")
        object.__setattr__(self, "goal_tolerance", check_positive(self.goal_tolerance, "goal_tolerance"))
        object.__setattr__(self, "max_time", check_positive(self.max_time, "max_time"))

    @property
    def max_steps(self) -> int:
        """Number of samples that fit in ``max_time`` (at least one)."""
        return max(1, math.floor(self.max_time / self.dt + 1e-9))


@dataclass(frozen=True)
class TrackingSettings(_CommonSettings):
    """Tracking MPC of the 2D UAV along a time-varying reference (e.g. a DMP rollout).

    The stage cost is ``(x_k - x_ref,k)' Q (.) + (u_k - u_ref,k)' R (.) + (u_k - u_{k-1})' R_delta (.)``
    over the horizon plus ``(x_N - x_ref,N)' Q_terminal (.)``; ``u_ref`` comes from the reference's
    derivatives (eqs. 37-38). Same fields as :class:`MPCSettings` (without the stopping rule) with
    tracking defaults: ``q = (10, 10, 1)``, ``r = (0.1, 0.01)``, ``r_delta = (0.5, 0.05)``,
    ``q_terminal = (10, 10, 1)``, and:

    Attributes
    ----------
    extra_time : float
        Simulated seconds after the end of the reference (which is then held at its final state).
    """

    q: tuple[float, float, float] = (10.0, 10.0, 1.0)
    r: tuple[float, float] = (0.1, 0.01)
    r_delta: tuple[float, float] = (0.5, 0.05)
    q_terminal: tuple[float, float, float] = (10.0, 10.0, 1.0)
    extra_time: float = 0.0

    def __post_init__(self) -> None:
        super().__post_init__()
        object.__setattr__(self, "extra_time", check_positive(self.extra_time, "extra_time", allow_zero=True))


def settings_from_dict(data: dict[str, Any]) -> MPCSettings | TrackingSettings:
    """Inverse of :meth:`MPCSettings.to_dict` (``None`` bounds become +-inf)."""
    kind = check_choice(str(data.get("kind", "MPCSettings")), "kind", ("MPCSettings", "TrackingSettings"))
    fields = {k: v for k, v in data.items() if k != "kind"}
    for key, sign in (("state_lower", -1.0), ("state_upper", 1.0)):
        if key in fields:
            fields[key] = tuple(sign * _INF if v is None else check_scalar(v, key) for v in fields[key])
    cls = MPCSettings if kind == "MPCSettings" else TrackingSettings
    known = {f.name for f in dataclass_fields(cls)}
    unknown = sorted(set(fields) - known)
    if unknown:
        raise UnknownNameError(
            f"data: unknown {kind} field(s) {', '.join(map(repr, unknown))}; known: {', '.join(sorted(known))}"
        )
    return cls(**fields)
