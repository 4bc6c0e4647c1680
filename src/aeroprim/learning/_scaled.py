"""Eq. 47 made dimensionless for one primitive, with the vehicle's limits as a penalty.

The paper's eq. 47, ``J = sum_t 0.5 Q xdot^T xdot dt + 0.5 R w^T w + r_T`` with ``Q = 1000``, ``R = 1``, mixes
units: ``w`` is in the formulation's forcing units (``ijspeert2013`` weights of an MPC demonstration are ~1e4, so
``R w^T w`` ~ 1e10 dwarfs everything; ``perk2022`` weights are ~5, so it vanishes), velocities are in m/s or rad/s.
:class:`ScaledEq47Cost` measures each quantity against the primitive it learns from:

- positions against ``L_d`` = the demonstration's range (or amplitude) per dimension,
- velocities against ``V_d = L_d / tau``,
- weights against ``W``, the root-mean-square per dimension of the starting weights (``W^2 = ||w_0||^2 / D``),
- time against ``tau``,

so ``J = 0.5 Q sum_d int (yd_d / V_d)^2 dt / tau + 0.5 R ||w||^2 / W^2 + terminal * sum_d ((y_d(T) - g_d) / L_d)^2
+ terminal * terminal_velocity * sum_d (yd_d(T) / V_d)^2 + limit_weight * int sum_c e_c^p dt / tau``
(``p(e) = e^2`` with ``limit_norm="squared"``, ``e + e^2`` with ``"exact"``).
For the imitated primitive the velocity term is about ``0.5 Q D`` (1.4 times that for a minimum-jerk profile)
and the control term exactly ``0.5 R D``: the paper's ``Q = 1000, R = 1`` then weigh speed against weights
1000 : 1 whatever the formulation or units. ``e_c`` is each vehicle limit's excess relative to the limit
(``max(0, |v| - v_max) / v_max``, ...; :func:`aeroprim.systems.limit_quantities`), zero inside the limits.

The squared penalty tolerates a small excess (its slope is zero at the limit), and PI^2 takes it; ``e + e^2``
has the slope ``limit_weight`` at the limit, so beyond a finite weight the penalized optimum is within the limits
(an exact penalty), and its square still weighs the peak. Measured with ``aeroprim learn``'s defaults on
primitives imitated within the uav2d limits (``fit_dmp(limits="uav2d")``) from the default MPC preset's flights
to (1, 1, 0), (1.5, 1.5, 0), (0, 0.6, 0) and (-1.2, 1.2, pi/2), both formulations, 30 bases: with the squared
penalty at ``limit_weight = 1e4`` only 2-39 of the 101 noiseless iterates of a run stayed within the limits and
the best of those was 0.5-16 % cheaper than the imitation; with ``e + e^2`` at 1e5 38-100 of 101 did and the best
was 12-27 % cheaper. Learning through the closed loop (Figure 10's primitive to (1.5, 1.5, 0), 10 bases, flown under
IO linearization) needs more: at 1e5 only 9 of 101 iterates stayed within the limits (the closed loop gains a
little from asking for slightly more than the vehicle can do), 21 with the penalty starting 2.5 % inside the limits,
63 at 1e6, and 96 at 1e6 with the penalty starting 1 % inside (``limit_margin = 0.01``), which ``for_primitive`` and
``aeroprim learn`` use (:data:`DEFAULT_LIMIT_WEIGHT`, :data:`DEFAULT_LIMIT_MARGIN`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from aeroprim._checks import check_array, check_choice, check_positive
from aeroprim._errors import ShapeError, ValidationError
from aeroprim.learning._costs import CostTerms, goal_of
from aeroprim.primitives import DMP
from aeroprim.systems import Trajectories

__all__ = ["DEFAULT_LIMIT_MARGIN", "DEFAULT_LIMIT_WEIGHT", "LIMIT_NORMS", "ScaledEq47Cost", "WithLimits"]

#: How the excess ``e`` over a vehicle limit is penalized: ``e^2``, or ``e + e^2`` (an exact penalty).
LIMIT_NORMS: tuple[str, ...] = ("squared", "exact")

#: ``limit_weight`` of :meth:`ScaledEq47Cost.for_primitive` and ``aeroprim learn`` (see the module docstring).
DEFAULT_LIMIT_WEIGHT = 1.0e6

#: ``limit_margin`` of :meth:`ScaledEq47Cost.for_primitive` and ``aeroprim learn``: the penalty starts 1 % inside.
DEFAULT_LIMIT_MARGIN = 0.01


def _margin(value: float) -> float:
    margin = check_positive(value, "limit_margin", allow_zero=True)
    if margin >= 0.5:
        raise ValidationError(f"limit_margin: expected a fraction in [0, 0.5), got {margin:g}")
    return margin


@dataclass(frozen=True)
class ScaledEq47Cost:
    """Dimensionless eq. 47 plus a penalty on the vehicle's limits (see the module docstring).

    Parameters
    ----------
    position_scale : tuple of float
        ``L_d`` per dimension (> 0).
    duration : float
        ``tau``, s.
    weight_scale : float
        ``W`` (> 0).
    q, r, terminal, terminal_velocity : float
        As in :class:`~aeroprim.learning.Eq47Cost` (1000, 1, 1e4, 1), on the dimensionless quantities.
    goal : tuple of float or None
        Where the movement should end; ``None``: the primitive's goal.
    system : str or None
        Vehicle whose limits are penalized (``"uav2d"``, ``"helicopter"``); ``None``: no penalty.
    state_names : tuple of str
        The primitive's dimension names (which coordinate is which for the limits).
    limit_weight : float
        Weight of the relative excess over the limits (squared or not, ``limit_norm``), per unit of ``t / tau``.
    limit_norm : {"squared", "exact"}
        ``sum_c e_c^2`` or the exact penalty ``sum_c e_c`` (see the module docstring).
    limit_margin : float
        The penalty starts this fraction inside each limit (``e_c`` is the excess over ``(1 - limit_margin)`` times
        the bound), in [0, 0.5): headroom, so that the noiseless iterates PI^2 averages from exploring rollouts
        stay within the limits themselves (0: the penalty starts at the limit).
    """

    position_scale: tuple[float, ...]
    duration: float
    weight_scale: float
    q: float = 1000.0
    r: float = 1.0
    terminal: float = 1.0e4
    terminal_velocity: float = 1.0
    goal: tuple[float, ...] | None = None
    system: str | None = None
    state_names: tuple[str, ...] = ()
    limit_weight: float = 1.0e4
    limit_norm: str = "squared"
    limit_margin: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "limit_norm", check_choice(self.limit_norm, "limit_norm", LIMIT_NORMS))
        object.__setattr__(self, "limit_margin", _margin(self.limit_margin))
        scale = check_array(self.position_scale, "position_scale", ndim=1, min_size=1)
        if np.any(scale <= 0):
            raise ValidationError(f"position_scale: expected values > 0, got {scale.tolist()}")
        object.__setattr__(self, "position_scale", tuple(scale.tolist()))
        object.__setattr__(self, "duration", check_positive(self.duration, "duration"))
        object.__setattr__(self, "weight_scale", check_positive(self.weight_scale, "weight_scale"))
        for name in ("q", "r", "terminal", "terminal_velocity", "limit_weight"):
            object.__setattr__(self, name, check_positive(getattr(self, name), name, allow_zero=True))
        if self.goal is not None:
            object.__setattr__(self, "goal", tuple(check_array(self.goal, "goal", ndim=1, min_size=1).tolist()))
        if self.system is not None:
            from aeroprim.systems import FEASIBILITY_SYSTEMS

            if self.system not in FEASIBILITY_SYSTEMS:
                raise ValidationError(f"system: expected one of {list(FEASIBILITY_SYSTEMS)} or None, "
                                      f"got {self.system!r}")
        object.__setattr__(self, "state_names", tuple(str(s) for s in self.state_names))

    @classmethod
    def for_primitive(cls, dmp: DMP, *, system: str | None = None, q: float = 1000.0, r: float = 1.0,
                      terminal: float = 1.0e4, terminal_velocity: float = 1.0,
                      limit_weight: float = DEFAULT_LIMIT_WEIGHT, goal: tuple[float, ...] | None = None,
                      reference: DMP | None = None, limit_norm: str = "exact",
                      limit_margin: float = DEFAULT_LIMIT_MARGIN) -> ScaledEq47Cost:
        """The scales of ``dmp`` (its demonstration's range, duration and weights); limits of ``system`` if known.

        Parameters
        ----------
        dmp : DMP
        reference : DMP, optional
            Take the weight scale from this primitive instead (e.g. the first revision, the imitation, so that
            every revision learned from it is scored by the same cost). It must have ``dmp``'s weights' shape.
        system : str, optional
            Penalized when it is a vehicle with known limits; any other name (e.g. ``"unknown"``) is not.
        q, r, terminal, terminal_velocity, limit_weight, goal, limit_norm, limit_margin
            See the class (here the exact penalty, :data:`DEFAULT_LIMIT_WEIGHT` and :data:`DEFAULT_LIMIT_MARGIN`).
        """
        from aeroprim.systems import FEASIBILITY_SYSTEMS

        rng = np.asarray(dmp.demo_range if dmp.demo_range is not None else np.abs(dmp.goal - dmp.start))
        length = np.maximum(rng, np.abs(np.asarray(dmp.goal) - np.asarray(dmp.start)))
        fallback = float(length.max()) if float(length.max()) > 1e-9 else 1.0
        length = np.where(length > 1e-9 * fallback, length, fallback)
        w = np.asarray(dmp.weights if reference is None else reference.weights)
        if w.shape != dmp.weights.shape:
            raise ShapeError(f"reference: expected weights of shape {dmp.weights.shape}, got {w.shape}")
        w_scale = float(np.sqrt(np.sum(w * w) / dmp.n_dims))
        return cls(position_scale=tuple(length.tolist()), duration=dmp.duration,
                   weight_scale=w_scale if w_scale > 0 else 1.0, q=q, r=r, terminal=terminal,
                   terminal_velocity=terminal_velocity, goal=goal, limit_weight=limit_weight, limit_norm=limit_norm,
                   limit_margin=limit_margin, system=system if system in FEASIBILITY_SYSTEMS else None,
                   state_names=dmp.state_names)

    @property
    def control_weight(self) -> float:
        """``R / (W^2 tau)``: the learner integrates ``0.5 R' ||w||^2`` over the rollout's ``tau`` seconds."""
        return float(self.r / (self.weight_scale**2 * self.duration))

    def limit_excess(self, traj: Trajectories) -> np.ndarray:
        """``sum_c e_c^2`` (``sum_c (e_c + e_c^2)`` with ``limit_norm="exact"``) per rollout and step, shape
        (K, n) (zeros without a system).

        Closed-loop trajectories (:class:`~aeroprim.learning.ClosedLoopTrajectories`) are checked on their
        ``reference``, the primitive's rollouts the vehicle was asked to fly: what the vehicle flies is within its
        input limits by saturation and has no lateral velocity, whatever the primitive asks for.
        """
        k, n = traj.y.shape[:2]
        out = np.zeros((k, n))
        if self.system is None:
            return out
        reference = getattr(traj, "reference", None)
        if isinstance(reference, Trajectories) and reference.y.shape[:2] == (k, n):
            traj = reference
        from aeroprim.systems import limit_quantities

        if traj.yd is None:
            raise ValidationError("traj: the limits penalty needs velocities")
        for _, values, lo, hi, _ in limit_quantities(self.system, traj.y, traj.yd, traj.ydd,
                                                     state_names=self.state_names):
            half = 0.5 * (hi - lo) if lo < 0 < hi else max(abs(hi), abs(lo))
            if self.limit_margin > 0:
                mid = 0.5 * (hi + lo)  # tightened towards the middle of the allowed range
                lo, hi = mid + (1.0 - self.limit_margin) * (lo - mid), mid + (1.0 - self.limit_margin) * (hi - mid)
            over = np.maximum(values - hi, 0.0) + np.maximum(lo - values, 0.0)
            out += (over / half) ** 2 if self.limit_norm == "squared" else over / half + (over / half) ** 2
        return out

    def __call__(self, traj: Trajectories) -> CostTerms:
        """Costs of a batch; see the module docstring."""
        if traj.yd is None:
            raise ValidationError("traj: ScaledEq47Cost needs velocities, but the trajectories do not carry them")
        d = traj.y.shape[2]
        if len(self.position_scale) != d:
            raise ShapeError(f"position_scale: expected {d} values (one per dimension), got "
                             f"{len(self.position_scale)}")
        goal = goal_of(traj, self.goal, "ScaledEq47Cost")
        length = np.asarray(self.position_scale)
        speed = length / self.duration
        v = traj.yd / speed
        step = traj.dt[None, :] / self.duration
        running = (0.5 * self.q) * np.einsum("knd,knd->kn", v, v) * step
        if self.system is not None and self.limit_weight > 0:
            running = running + self.limit_weight * self.limit_excess(traj) * step
        miss = (traj.y[:, -1, :] - goal[None, :]) / length
        vel = v[:, -1, :]
        terminal = self.terminal * (np.einsum("kd,kd->k", miss, miss)
                                    + self.terminal_velocity * np.einsum("kd,kd->k", vel, vel))
        return CostTerms(running=running, terminal=terminal)


@dataclass(frozen=True)
class WithLimits:
    """Any cost plus the vehicle-limit penalty of :class:`ScaledEq47Cost` (``limit_weight * int sum_c p(e_c) dt/tau``).

    Parameters
    ----------
    base : Cost
        The cost to extend (e.g. a :class:`~aeroprim.learning.ViaPointCost`); its ``control_weight`` is kept.
    system : str
        ``"uav2d"`` or ``"helicopter"``.
    duration : float
        ``tau``, s (time is measured in units of it).
    state_names : tuple of str
    limit_weight : float
    limit_norm : {"squared", "exact"}
    limit_margin : float
        As in :class:`ScaledEq47Cost`.
    """

    base: object
    system: str
    duration: float
    state_names: tuple[str, ...] = ()
    limit_weight: float = 1.0e4
    limit_norm: str = "squared"
    limit_margin: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "limit_norm", check_choice(self.limit_norm, "limit_norm", LIMIT_NORMS))
        object.__setattr__(self, "limit_margin", _margin(self.limit_margin))
        if not callable(self.base):
            raise ValidationError(f"base: expected a cost, got {type(self.base).__name__}")
        object.__setattr__(self, "duration", check_positive(self.duration, "duration"))
        object.__setattr__(self, "limit_weight", check_positive(self.limit_weight, "limit_weight", allow_zero=True))

    @property
    def _penalty(self) -> ScaledEq47Cost:
        return ScaledEq47Cost(position_scale=(1.0,), duration=self.duration, weight_scale=1.0, system=self.system,
                              state_names=self.state_names, limit_weight=self.limit_weight,
                              limit_norm=self.limit_norm, limit_margin=self.limit_margin)

    @property
    def control_weight(self) -> float:
        """The base cost's ``R``."""
        return float(getattr(self.base, "control_weight", 0.0))

    def __call__(self, traj: Trajectories) -> CostTerms:
        """The base cost with the penalty added to its running term."""
        from aeroprim.learning._costs import as_terms

        terms = as_terms(self.base(traj), traj.y.shape[0], traj.y.shape[1])  # type: ignore[operator]
        extra = self.limit_weight * self._penalty.limit_excess(traj) * (traj.dt[None, :] / self.duration)
        return CostTerms(running=terms.running + extra, terminal=terms.terminal)
