"""Is a trajectory flyable by a vehicle? Its positions and derivatives against the vehicle's limits.

A primitive moves some of a vehicle's coordinates; what it implies for the vehicle follows from the model:

- ``uav2d`` (eq. 34, ``x' = v cos(beta)``, ``y' = v sin(beta)``, ``beta' = w``), coordinates ``(x, y, beta)``:
  speed ``|(x', y')| <= v_max``, turn rate ``|beta'| <= w_max`` (the inputs' limits, :class:`UnicycleParams`),
  and the nonholonomic constraint: the lateral velocity ``-x' sin(beta) + y' cos(beta)`` a unicycle cannot have,
  at most ``lateral_tolerance`` (default 10 % of ``v_max``: 0.06 m/s).
- ``helicopter`` (eqs. 29-30), coordinates ``(alpha, gamma)`` (pitch, travel): the collective thrust and the roll
  the motion needs, ``T cos(phi) = (alpha'' - c0 sin(alpha + alpha0)) / c1`` and
  ``T sin(phi) = gamma'' J_zz / (L cos(alpha))`` (the cyclic term of eq. 30 neglected: it only steers ``phi``),
  so ``T = hypot(.,.)`` within the motors' range ``[2 T_min, 2 T_max]`` (24 V amplifier, :class:`HelicopterParams`)
  and ``|phi| <= roll_max`` (default 45 deg: a stated tolerance of this check, not a Quanser number).

Everything is vectorized over leading batch dimensions, so PI^2 can penalize violations of a whole batch.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from aeroprim._checks import check_array, check_positive
from aeroprim._errors import ShapeError, ValidationError
from aeroprim.systems._base import System
from aeroprim.systems._helicopter import Helicopter3DOF
from aeroprim.systems._registry import SYSTEM_NAMES, get_system
from aeroprim.systems._unicycle import Unicycle2D

__all__ = ["FEASIBILITY_SYSTEMS", "Feasibility", "LimitCheck", "check_feasibility", "limit_quantities"]

FloatArray = NDArray[np.float64]

#: Systems whose limits :func:`check_feasibility` knows.
FEASIBILITY_SYSTEMS: tuple[str, ...] = SYSTEM_NAMES


@dataclass(frozen=True)
class LimitCheck:
    """One limit checked along a trajectory.

    Attributes
    ----------
    kind : str
        ``"speed"``, ``"turn_rate"``, ``"lateral_velocity"``, ``"collective_thrust"`` or ``"roll"``.
    maximum : float
        The worst value along the trajectory: the largest magnitude (``side="abs"``), or the value farthest
        beyond (or nearest to) the bound it is held to.
    limit : float
        That bound.
    time : float
        When the worst value occurs, s from the start.
    unit : str
    side : {"abs", "upper", "lower"}
        ``|value| <= limit``, ``value <= limit`` or ``value >= limit``.
    """

    kind: str
    maximum: float
    limit: float
    time: float
    unit: str
    side: str = "abs"

    @property
    def violated(self) -> bool:
        """Whether the limit is exceeded (beyond rounding: 1e-9 relative)."""
        slack = 1e-9 * max(abs(self.limit), 1.0)
        if self.side == "lower":
            return self.maximum < self.limit - slack
        return self.maximum > self.limit + slack

    def to_dict(self) -> dict[str, Any]:
        """Plain data."""
        return {"kind": self.kind, "maximum": self.maximum, "limit": self.limit, "time": self.time,
                "unit": self.unit, "side": self.side, "violated": self.violated}

    def describe(self) -> str:
        """E.g. ``speed 0.79 m/s > 0.6 at 1.20 s``."""
        bad, good = ("<", ">=") if self.side == "lower" else (">", "<=")
        sign = bad if self.violated else good
        return f"{self.kind} {self.maximum:.3g} {self.unit} {sign} {self.limit:.3g} at {self.time:.2f} s"


@dataclass(frozen=True)
class Feasibility:
    """A trajectory's verdict against a vehicle's limits.

    Attributes
    ----------
    system : str
    checks : tuple of LimitCheck
        Every limit checked, violated or not (the margins are useful too).
    """

    system: str
    checks: tuple[LimitCheck, ...]

    @property
    def feasible(self) -> bool:
        """No limit is exceeded."""
        return not self.violations

    @property
    def violations(self) -> tuple[LimitCheck, ...]:
        """The limits exceeded."""
        return tuple(c for c in self.checks if c.violated)

    def check(self, kind: str) -> LimitCheck:
        """The check of one kind (a :class:`ValidationError` naming the kinds checked if absent)."""
        for c in self.checks:
            if c.kind == kind:
                return c
        raise ValidationError(f"kind: expected one of {[c.kind for c in self.checks]}, got {kind!r}")

    def summary(self) -> str:
        """One line for people: ``feasible`` or each violation with its maximum, limit and time."""
        if self.feasible:
            return f"feasible for {self.system}"
        return f"infeasible for {self.system}: " + "; ".join(c.describe() for c in self.violations)

    def to_dict(self) -> dict[str, Any]:
        """Plain data for ``--json`` and the library: verdict, summary line, violations and all checks."""
        return {"system": self.system, "feasible": self.feasible, "summary": self.summary(),
                "violations": [c.to_dict() for c in self.violations], "checks": [c.to_dict() for c in self.checks]}


def _index(names: tuple[str, ...], name: str, default: int, n_dims: int) -> int | None:
    if name in names:
        return names.index(name)
    return default if default < n_dims and not any(names) else None


def _system(system: str | System) -> System:
    if isinstance(system, System):
        return system
    return get_system(system)


def limit_quantities(
    system: str | System,
    y: ArrayLike,
    yd: ArrayLike,
    ydd: ArrayLike | None = None,
    *,
    state_names: tuple[str, ...] | list[str] = (),
    lateral_tolerance: float | None = None,
    roll_max: float = math.pi / 4,
) -> list[tuple[str, FloatArray, float, float, str]]:
    """The limited quantities along a trajectory: ``(kind, values, lower, upper, unit)`` per limit.

    Parameters
    ----------
    system : str or System
        ``"uav2d"`` or ``"helicopter"`` (or a model instance, whose limits are used).
    y, yd, ydd : array_like, shape (..., n_steps, n_dims)
        Positions, velocities, accelerations (``ydd`` is needed for the helicopter).
    state_names : sequence of str
        Names of the dimensions (``x, y, beta`` / ``alpha, gamma``); without names the model's order is assumed.
    lateral_tolerance : float, optional
        uav2d: allowed lateral velocity, m/s (default ``0.1 v_max``).
    roll_max : float
        helicopter: largest roll the travel motion may need, rad.

    Returns
    -------
    list of (str, ndarray of shape (..., n_steps), float, float, str)
        Values are signed where the limit is two-sided (``lower < 0 < upper``).
    """
    sys_ = _system(system)
    ya = check_array(y, "y")
    yda = check_array(yd, "yd", shape=ya.shape)
    if ya.ndim < 2:
        raise ShapeError(f"y: expected shape (..., n_steps, n_dims), got {ya.shape}")
    n_dims = ya.shape[-1]
    names = tuple(state_names)
    out: list[tuple[str, FloatArray, float, float, str]] = []
    if isinstance(sys_, Unicycle2D):
        ix, iy, ib = (_index(names, n, i, n_dims) for n, i in (("x", 0), ("y", 1), ("beta", 2)))
        if ix is None or iy is None:
            raise ValidationError(f"state_names: a uav2d primitive needs x and y, got {list(names)}")
        p = sys_.params
        vx, vy = yda[..., ix], yda[..., iy]
        v_max = max(abs(p.v_min), abs(p.v_max))
        out.append(("speed", np.hypot(vx, vy), -v_max, v_max, "m/s"))
        if ib is not None:
            beta = ya[..., ib]
            out.append(("turn_rate", yda[..., ib], p.w_min, p.w_max, "rad/s"))
            tol = 0.1 * v_max if lateral_tolerance is None else check_positive(lateral_tolerance,
                                                                                "lateral_tolerance")
            out.append(("lateral_velocity", -vx * np.sin(beta) + vy * np.cos(beta), -tol, tol, "m/s"))
        return out
    if isinstance(sys_, Helicopter3DOF):
        ia, ig = _index(names, "alpha", 0, n_dims), _index(names, "gamma", 1, n_dims)
        if ia is None:
            raise ValidationError(f"state_names: a helicopter primitive needs alpha, got {list(names)}")
        if ydd is None:
            raise ValidationError("ydd: the helicopter's thrust check needs accelerations")
        ydda = check_array(ydd, "ydd", shape=ya.shape)
        hp = sys_.params
        c0, c1, _, _ = hp.c
        a = ya[..., ia]
        vertical = (ydda[..., ia] - c0 * np.sin(a + hp.alpha0)) / c1
        lateral = np.zeros_like(a) if ig is None else ydda[..., ig] * hp.j_zz / (hp.arm * np.cos(a))
        thrust = np.hypot(vertical, lateral) * np.where(vertical < 0, -1.0, 1.0)
        out.append(("collective_thrust", thrust, 2 * hp.thrust_min, 2 * hp.thrust_max, "N"))
        if ig is not None:
            out.append(("roll", np.arctan2(lateral, np.abs(vertical)), -check_positive(roll_max, "roll_max"),
                        roll_max, "rad"))
        return out
    raise ValidationError(f"system: feasibility is known for {list(FEASIBILITY_SYSTEMS)}, got {sys_.name!r}")


def check_feasibility(
    system: str | System,
    t: ArrayLike,
    y: ArrayLike,
    yd: ArrayLike,
    ydd: ArrayLike | None = None,
    *,
    state_names: tuple[str, ...] | list[str] = (),
    lateral_tolerance: float | None = None,
    roll_max: float = math.pi / 4,
) -> Feasibility:
    """Check one trajectory against a vehicle's limits (see the module docstring for what is checked).

    Parameters
    ----------
    system : str or System
    t : array_like, shape (n_steps,)
        Times, s.
    y, yd, ydd : array_like, shape (n_steps, n_dims)
    state_names, lateral_tolerance, roll_max
        See :func:`limit_quantities`.

    Returns
    -------
    Feasibility
    """
    tt = check_array(t, "t", ndim=1)
    ya = check_array(y, "y", ndim=2)
    if ya.shape[0] != tt.size:
        raise ShapeError(f"y: expected {tt.size} rows (one per time in t), got {ya.shape[0]}")
    sys_ = _system(system)
    checks = []
    for kind, values, lo, hi, unit in limit_quantities(sys_, ya, yd, ydd, state_names=state_names,
                                                       lateral_tolerance=lateral_tolerance, roll_max=roll_max):
        if lo < 0 < hi and math.isclose(-lo, hi):  # symmetric: the largest magnitude
            k = int(np.argmax(np.abs(values)))
            checks.append(LimitCheck(kind, float(abs(values[k])), float(hi), float(tt[k]), unit))
            continue
        # Asymmetric: the sample farthest outside (or nearest to) either bound.
        over, under = (values - hi), (lo - values)
        k_hi, k_lo = int(np.argmax(over)), int(np.argmax(under))
        if over[k_hi] >= under[k_lo]:
            checks.append(LimitCheck(kind, float(values[k_hi]), float(hi), float(tt[k_hi]), unit, "upper"))
        else:
            checks.append(LimitCheck(kind, float(values[k_lo]), float(lo), float(tt[k_lo]), unit, "lower"))
    return Feasibility(system=sys_.name, checks=tuple(checks))
