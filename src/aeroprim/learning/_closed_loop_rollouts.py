"""Batched closed loop for learning: the vehicle models of :mod:`aeroprim.systems` flying K DMP rollouts at once.

:class:`ClosedLoopRollouts` is a ready-made ``closed_loop=`` hook of :func:`aeroprim.learning.learn`. It turns the
batched DMP rollout (the desired trajectories, ``y``/``yd``/``ydd`` of shape (K, n, D)) into what the vehicle flies
under a controller of :mod:`aeroprim.control`, integrating one (K, n_plant) state with fixed-step RK4 (the input
held over each step, saturated by the model, as in :func:`aeroprim.control.track`). The K rollouts are one batched
:class:`~aeroprim.control.Reference` (K, n, D); a controller with ``batched_references`` (those of
:mod:`aeroprim.control`) builds one policy for all of them, reading one reference row per state row; any other
controller gets one policy per rollout, evaluated row by row.
A rollout whose state leaves the finite numbers is NaN from then on: its cost is not finite and PI^2 gives it
probability 0.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.integrate import solve_ivp

from aeroprim._checks import check_array, check_choice, check_positive
from aeroprim._errors import ShapeError, ValidationError
from aeroprim.control import Controller, Reference
from aeroprim.systems import Policy, System, Trajectories

__all__ = ["ClosedLoopRollouts", "ClosedLoopTrajectories"]

logger = logging.getLogger(__name__)

FloatArray = NDArray[np.float64]


def _empty() -> FloatArray:
    return np.zeros((0,))


@dataclass(frozen=True, eq=False)
class ClosedLoopTrajectories(Trajectories):
    """The flown trajectories (``y``, ``yd``, ``ydd`` of the referenced states, (K, n, D)) and what it took.

    Attributes
    ----------
    x : ndarray, shape (K, n, n_x)
        Vehicle states on the grid (NaN after a divergence).
    u : ndarray, shape (K, n, m)
        Inputs the vehicle received (after saturation); the last row is not applied.
    saturated_steps : ndarray of int, shape (K,)
        Integration steps at which at least one plant input was clipped.
    saturation_counts : ndarray of int, shape (K, m_plant)
        Steps at which each plant input was clipped.
    diverged : ndarray of bool, shape (K,)
        Rollouts whose state became non-finite.
    reference : Trajectories or None
        The DMP rollouts the vehicle was asked to fly (K, n, D). A cost that penalizes the vehicle's limits
        (:class:`~aeroprim.learning.ScaledEq47Cost`) checks them on it: the flown trajectories are within the
        input limits by saturation and have no lateral velocity by construction, so only the reference can show
        that a primitive asks for more than the vehicle can fly.
    """

    x: FloatArray = field(default_factory=_empty)
    u: FloatArray = field(default_factory=_empty)
    saturated_steps: NDArray[np.int64] = field(default_factory=lambda: np.zeros((0,), dtype=np.int64))
    saturation_counts: NDArray[np.int64] = field(default_factory=lambda: np.zeros((0, 0), dtype=np.int64))
    diverged: NDArray[np.bool_] = field(default_factory=lambda: np.zeros((0,), dtype=bool))
    reference: Trajectories | None = None


def _policy(ctrl: Controller, system: System, ref: Reference) -> Policy:
    """One batched policy for the references (K, n, D): the controller's own, else one per rollout, row by row."""
    if ctrl.batched_references:
        return ctrl.policy(system, ref)
    laws = [ctrl.policy(system, ref[j]) for j in range(ref.batch_shape[0])]

    def law(t: float, x: FloatArray) -> FloatArray:
        return np.stack([np.asarray(fn(t, x[j]), dtype=np.float64) for j, fn in enumerate(laws)])

    return law


class ClosedLoopRollouts:
    """A batched closed loop: ``controller`` makes ``system`` fly each DMP rollout of a batch.

    Parameters
    ----------
    system : System
        The vehicle (e.g. :class:`~aeroprim.systems.Unicycle2D`).
    controller : Controller
        E.g. :class:`~aeroprim.control.UnicycleIOLinearization` (tracks ``x``, ``y`` with their derivatives).
    names : tuple of str, optional
        The vehicle states the DMP's D dimensions refer to (default: the first D state names, e.g.
        ``("x", "y", "beta")`` or ``("x", "y")`` for the 2D UAV). The flown trajectories report these states.
    dt : float, optional
        Integration (and control) step, s; a whole fraction of the rollout grid's step (default: that step).
    x0 : array_like, shape (n_x,) or (K, n_x), optional
        Vehicle initial state(s). Default: zeros, with the named states (and any ``<name>_dot`` states) set to each
        rollout's start (and start velocity).
    method : {"rk4", "solve_ivp"}
        Fixed-step RK4 on the whole batch, or RK45 (``rtol``, ``atol``) over each held-input step.
    rtol, atol : float
        Tolerances of ``"solve_ivp"``.

    Notes
    -----
    ``__call__(traj)`` returns :class:`ClosedLoopTrajectories` on ``traj``'s grid: ``yd`` is the model's
    ``f(x, u)`` and ``ydd`` its derivative along the flow ``(df/dx) f`` at each sample, with the applied input.
    """

    def __init__(self, system: System, controller: Controller, *, names: tuple[str, ...] | None = None,
                 dt: float | None = None, x0: ArrayLike | None = None, method: str = "rk4", rtol: float = 1e-8,
                 atol: float = 1e-10) -> None:
        if not isinstance(system, System):
            raise ValidationError(f"system: expected an aeroprim.systems.System, got {type(system).__name__}")
        if not isinstance(controller, Controller):
            raise ValidationError(f"controller: expected an aeroprim.control.Controller, got "
                                  f"{type(controller).__name__}")
        self.system, self.controller = system, controller
        self.names = None if names is None else tuple(str(n) for n in names)
        unknown = [] if self.names is None else [n for n in self.names if n not in system.state_names]
        if unknown:
            raise ValidationError(f"names: expected states of {system.name} {system.state_names}, got unknown "
                                  f"{tuple(unknown)}")
        self.dt = None if dt is None else check_positive(dt, "dt")
        self.x0 = None if x0 is None else check_array(x0, "x0", ndim=(1, 2))
        if self.x0 is not None and self.x0.shape[-1] != system.n_states:
            raise ShapeError(f"x0: expected shape ({system.n_states},) or (K, {system.n_states}), got {self.x0.shape}")
        self.method = check_choice(method, "method", ("rk4", "solve_ivp"))
        self.rtol, self.atol = check_positive(rtol, "rtol"), check_positive(atol, "atol")

    def _grid(self, t: FloatArray) -> tuple[int, FloatArray]:
        """Substeps per grid step and the integration grid, shape ((n - 1) s + 1,)."""
        h = np.diff(t)
        if h.size == 0 or not np.allclose(h, h[0], rtol=1e-9, atol=0.0):
            raise ShapeError("traj: expected a uniform time grid of at least 2 samples")
        sub = 1
        if self.dt is not None:
            sub = round(float(h[0]) / self.dt)
            if sub < 1 or abs(sub * self.dt - h[0]) > 1e-9 * h[0]:
                raise ValidationError(f"dt: expected a whole fraction of the rollout step {h[0]:g} s, got "
                                      f"{self.dt:g} s")
        n = (t.size - 1) * sub + 1
        return sub, np.linspace(float(t[0]), float(t[-1]), n)

    def _initial(self, traj: Trajectories, idx: list[int]) -> FloatArray:
        k, sys = traj.n_rollouts, self.system
        if self.x0 is not None:
            if self.x0.ndim == 2 and self.x0.shape[0] != k:
                raise ShapeError(f"x0: expected {k} initial states (one per rollout), got {self.x0.shape[0]}")
            return np.array(np.broadcast_to(self.x0, (k, sys.n_states)))
        x0 = np.zeros((k, sys.n_states))
        x0[:, idx] = traj.y[:, 0, :]
        for j, name in enumerate(self.names_for(traj)):
            if f"{name}_dot" in sys.state_names and traj.yd is not None:
                x0[:, sys.state_names.index(f"{name}_dot")] = traj.yd[:, 0, j]
        return x0

    def names_for(self, traj: Trajectories) -> tuple[str, ...]:
        """The state names of ``traj``'s D dimensions."""
        d = traj.y.shape[2]
        names = self.system.state_names[:d] if self.names is None else self.names
        if len(names) != d:
            raise ShapeError(f"traj: expected {len(names)} dimensions (names {names}), got {d}")
        return names

    def __call__(self, traj: Trajectories) -> ClosedLoopTrajectories:
        """Fly the batch ``traj`` (y, yd, ydd of shape (K, n, D)); see the class docstring."""
        if traj.yd is None or traj.ydd is None or traj.y.ndim != 3:
            raise ValidationError("traj: expected DMP rollouts with y, yd, ydd of shape (K, n, D)")
        names = self.names_for(traj)
        sys, ctrl = self.system, self.controller
        idx = [sys.state_names.index(n) for n in names]
        sub, tt = self._grid(traj.t)
        ref = Reference(t=traj.t, y=traj.y, yd=traj.yd, ydd=traj.ydd, names=names)
        law = _policy(ctrl, sys, ref)
        plant = ctrl.plant(sys)
        x0 = self._initial(traj, idx)
        xp0 = np.stack([np.asarray(ctrl.initial_state(sys, row), dtype=np.float64) for row in x0])
        xs, us, ureq = self._integrate(plant, law, tt, xp0)
        with np.errstate(all="ignore"):
            pidx = [plant.state_names.index(n) for n in names]
            f = plant.f(xs, us, check=False)
            yd = f[..., pidx]
            ydd = np.einsum("...ij,...j->...i", plant.dfdx(xs, us, check=False)[..., pidx, :], f)
            excess = np.abs(ureq - us)[:-1]
        clipped = excess > 1e-12
        diverged = ~np.isfinite(xs[-1]).all(axis=-1)
        sat_counts = np.sum(clipped, axis=0).astype(np.int64)  # (K, m_plant)
        sat_steps = np.sum(np.any(clipped, axis=-1), axis=0).astype(np.int64)
        x_v = ctrl.vehicle_state(sys, xs)
        u_v = ctrl.vehicle_input(sys, xs, us)

        def grid(a: FloatArray) -> FloatArray:  # (N, K, ...) on the integration grid -> (K, n, ...) on traj's
            return np.ascontiguousarray(np.moveaxis(a[::sub], 0, 1))

        logger.debug("closed loop %s: %d rollouts, %d saturated, %d diverged", sys.name, traj.n_rollouts,
                     int(np.count_nonzero(sat_steps)), int(diverged.sum()))
        return ClosedLoopTrajectories(
            t=traj.t, y=grid(xs[..., pidx]), yd=grid(yd), ydd=grid(ydd), goal=traj.goal, names=names,
            units=tuple(plant.state_units[i] for i in pidx),
            step_weights=traj.step_weights, x=grid(x_v), u=grid(u_v), saturated_steps=sat_steps,
            saturation_counts=sat_counts, diverged=diverged, reference=traj)

    def _integrate(self, plant: System, law: Policy, tt: FloatArray,
                   x0: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """States, applied and requested inputs, time-major: (N, K, n_plant), (N, K, m), (N, K, m)."""
        n, (k, nx), m = tt.size, x0.shape, plant.n_inputs
        xs, us, ureq = np.full((n, k, nx), np.nan), np.full((n, k, m), np.nan), np.full((n, k, m), np.nan)
        xs[0] = x0
        alive = np.isfinite(x0).all(axis=1)
        with np.errstate(all="ignore"):
            for i in range(n):
                xk = xs[i]
                req = np.asarray(law(float(tt[i]), xk), dtype=np.float64)
                ureq[i] = req
                alive &= np.isfinite(req).all(axis=1)
                if alive.all():
                    us[i] = plant.saturate(req)
                elif alive.any():
                    us[i, alive] = plant.saturate(req[alive])
                if i == n - 1:
                    break
                h, uk = float(tt[i + 1] - tt[i]), us[i]
                if self.method == "rk4":
                    nxt = plant.step_rk4(xk, uk, h, check=False)
                else:
                    nxt = np.full((k, nx), np.nan)
                    for j in np.flatnonzero(alive):
                        sol = solve_ivp(lambda _t, y, u=uk[j]: plant.f(y, u, check=False), (tt[i], tt[i + 1]), xk[j],
                                        method="RK45", rtol=self.rtol, atol=self.atol)
                        nxt[j] = sol.y[:, -1] if sol.success else np.nan
                alive &= np.isfinite(nxt).all(axis=1)
                nxt[~alive] = np.nan
                xs[i + 1] = nxt
        return xs, us, ureq

