"""Imitation: fit a DMP's weights to a demonstration ``(t, y)`` by regularized least squares.

Two formulations of the same least-squares problem:

- ``"trajectory"`` (default): the exact rollout is affine in the weights,
  ``y(t_k) = exp(A t_k) (s_0 - (g, 0)) + g + G_k (s w)`` (see :mod:`aeroprim.primitives._operator`), so ``w``
  minimizes ``||y_rollout - y_demo||^2 (+ velocity_weight^2 ||yd_rollout - yd_demo||^2) + lambda ||w||^2`` for the
  rollout from the start the primitive is used with: its stored start, **at rest** (every consumer -- rollout,
  combination, synthesis, PI^2, the controllers -- starts a primitive from rest), optionally with a terminal
  condition (arrive at the goal, at rest, at ``tau``). This is the best the stored primitive can do on the
  demonstration in the least-squares sense, also when the demonstration starts moving.
- ``"forcing"``: the classic regression of the forcing term the demonstration needs (Ijspeert et al. 2013; for
  ``perk2022`` the z-filtered form). It matches the demonstration only from the demonstration's own initial
  velocity, which no consumer uses.

Whatever the method, the reported imitation error is that of the stored primitive rolled out exactly as
downstream code rolls it out (stored start and goal, zero start velocity, the demonstration's times).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.signal import lfilter

from aeroprim._checks import check_array, check_choice, check_increasing, check_positive
from aeroprim._errors import ShapeError, ValidationError
from aeroprim._threads import single_threaded
from aeroprim.primitives._dmp import DMP
from aeroprim.primitives._fit_design import fit_features, trajectory_design
from aeroprim.primitives._operator import rollout_operator
from aeroprim.primitives._params import DMPParams
from aeroprim.primitives._rollout import Rollout

__all__ = ["FIT_METHODS", "LIMIT_CHECK_DT", "FitMethod", "FitResult", "fit_dmp"]

FloatArray = NDArray[np.float64]
FitMethod = Literal["trajectory", "forcing"]
FIT_METHODS: tuple[str, ...] = ("trajectory", "forcing")

#: Step (s) of the grid on which ``fit_dmp(limits=...)`` enforces the limits: that of
#: :func:`~aeroprim.primitives.primitive_feasibility`'s default check.
LIMIT_CHECK_DT = 0.01


@dataclass(frozen=True, eq=False)
class FitResult:
    """A fitted primitive and how well it imitates its demonstration.

    Attributes
    ----------
    dmp : DMP
    t : ndarray, shape (n,)
        Demonstration times from its start, s.
    y : ndarray, shape (n, n_dims)
        The demonstration.
    forcing_target : ndarray, shape (n, n_dims)
        The forcing term the demonstration needs (from its own initial velocity); the fitted forcing is
        ``reproduction.forcing``.
    rmse, max_error : ndarray, shape (n_dims,) or None
        Imitation error: the stored primitive (``dmp``) rolled out exactly from its start at rest, as every
        consumer rolls it out, on the demonstration's times, against the demonstration (None when not evaluated).
    relative_rmse : ndarray, shape (n_dims,) or None
        ``rmse`` over the demonstration's range per dimension.
    reproduction : Rollout or None
        That rollout.
    method : {"trajectory", "forcing"}
        How the weights were fitted.
    forcing_rmse : ndarray, shape (n_dims,) or None
        RMS of the fitted forcing term against ``forcing_target``: a regression residual, not an imitation error.
    start_velocity : ndarray, shape (n_dims,)
        Velocity the error's rollout starts from (zeros: primitives are always started from rest).
    demo_start_velocity : ndarray, shape (n_dims,)
        The demonstration's own initial velocity (which the primitive does not reproduce when it is not zero).
    limits : dict or None
        ``fit_dmp(limits=...)``: ``system``, ``rounds`` (convex programs solved; 0 when the best fit was within
        the limits already), ``status`` and ``feasible``. None without limits.
    """

    dmp: DMP
    t: FloatArray
    y: FloatArray
    forcing_target: FloatArray
    rmse: FloatArray | None
    max_error: FloatArray | None
    relative_rmse: FloatArray | None
    reproduction: Rollout | None
    method: str = "trajectory"
    forcing_rmse: FloatArray | None = None
    start_velocity: FloatArray | None = None
    demo_start_velocity: FloatArray | None = None
    limits: dict[str, Any] | None = None

    @property
    def n_samples(self) -> int:
        """Number of demonstration samples."""
        return int(self.t.size)


def _uniform_step(t: FloatArray) -> float | None:
    """The step of a uniform grid (to 1e-9 relative), else None."""
    h = np.diff(t)
    h0 = float(h[0])
    return h0 if float(np.max(np.abs(h - h0))) <= 1e-9 * abs(h0) else None


def _derivative(y: FloatArray, t: FloatArray, step: float | None) -> FloatArray:
    """Second-order finite differences along time: ``np.gradient(y, t, axis=0, edge_order=2)``.

    Where the grid is uniform (a scalar ``step``) the same formulas as ``np.gradient``'s uniform case, written out
    (equal to it bit for bit; a test checks it), without its generic bookkeeping.
    """
    if y.shape[0] < 3:
        return np.asarray(np.gradient(y, t, axis=0))
    if step is None:
        return np.asarray(np.gradient(y, t, axis=0, edge_order=2))
    out = np.empty_like(y)
    out[1:-1] = (y[2:] - y[:-2]) / (2.0 * step)
    out[0] = (-1.5 / step) * y[0] + (2.0 / step) * y[1] + (-0.5 / step) * y[2]
    out[-1] = (0.5 / step) * y[-3] + (-2.0 / step) * y[-2] + (1.5 / step) * y[-1]
    return out


def _filter_z(tt: FloatArray, y: FloatArray, g: FloatArray, z0: FloatArray, tau: float, p: DMPParams) -> FloatArray:
    """Exact solution of ``tau z' = alpha_z (beta_z (g - y(t)) - z)`` for ``y`` linear between samples."""
    a = p.alpha_z / tau
    u = p.alpha_z * p.beta * (g[None, :] - y) / tau  # (n, D)
    h = np.diff(tt)
    e = np.exp(-a * h)
    rho = (1.0 - e) / a
    kappa = (h / a - (1.0 - e) / a**2) / h
    n = tt.size
    z = np.empty_like(y)
    z[0] = z0
    if np.allclose(h, h[0], rtol=1e-9, atol=0.0):
        c, k, r = float(e[0]), float(kappa[0]), float(rho[0])
        out = lfilter([k, r - k], [1.0, -c], u, axis=0)
        powers = c ** np.arange(n)
        z[:] = out - k * u[0][None, :] * powers[:, None] + z0[None, :] * powers[:, None]
        return z
    for i in range(n - 1):
        z[i + 1] = e[i] * z[i] + (rho[i] - kappa[i]) * u[i] + kappa[i] * u[i + 1]
    return z


def _solve(design: FloatArray, target: FloatArray, ridge: float, what: str) -> FloatArray:
    """``argmin ||design w - target||^2 + lambda ||w||^2`` per column of ``target``, ``lambda`` relative to the
    mean squared column of ``design``. Returns shape (n_dims, n_basis)."""
    b = design.shape[1]
    gram = design.T @ design
    lam = ridge * max(float(np.trace(gram)) / b, 1e-300)
    gram[np.diag_indices(b)] += lam
    try:
        return np.asarray(np.linalg.solve(gram, design.T @ target).T)
    except np.linalg.LinAlgError:
        raise ValidationError(f"y: the {what} regression is singular for n_basis = {b}; use fewer basis functions "
                              "or a positive ridge") from None


def _trajectory_weights(tt: FloatArray, ya: FloatArray, yda: FloatArray, y0: FloatArray, g: FloatArray, tau: float,
                        p: DMPParams, velocity_weight: float, terminal_weight: float,
                        limits: str | None = None, state_names: tuple[str, ...] = ()
                        ) -> tuple[FloatArray, dict[str, Any] | None]:
    """Weights of the rollout from ``y0`` at rest that best matches the demonstration (spatial scale 1 on the
    primitive's own start and goal), within ``limits``' vehicle limits when given (and how that went)."""
    n = tt.size
    prob = trajectory_design(tt, tau, p, velocity_weight, terminal_weight)
    # Columns [y0 - g, z0 = 0, g] of the stacked operator give the weight-free part of each row.
    fixed = np.stack([y0 - g, np.zeros_like(g), g])  # (3, D)
    parts = [ya]
    if velocity_weight > 0:
        parts.append(velocity_weight * yda)
    if terminal_weight > 0:
        parts.append(np.sqrt(n) * terminal_weight * np.stack([g, np.zeros_like(g)]))
    target = (parts[0] if len(parts) == 1 else np.vstack(parts)) - prob.fixed @ fixed
    weights = prob.solve(target)
    design = prob.design
    if limits is None:
        return weights, None
    from aeroprim.primitives._fit_limits import constrained_weights

    # The grid of the feasibility check consumers run (primitive_feasibility's default step).
    check = rollout_operator(tau, p, dt=LIMIT_CHECK_DT, n_steps=round(tau / LIMIT_CHECK_DT) + 1)
    try:
        return constrained_weights(weights, design, target, p.ridge, check, fixed, limits, state_names)
    except np.linalg.LinAlgError:
        raise ValidationError(f"y: the trajectory regression is singular for n_basis = {p.n_basis}; use fewer "
                              "basis functions or a positive ridge") from None


@single_threaded  # small products: one BLAS thread (aeroprim._threads); the caller's setting comes back
def fit_dmp(
    t: ArrayLike,
    y: ArrayLike,
    yd: ArrayLike | None = None,
    ydd: ArrayLike | None = None,
    *,
    params: DMPParams | None = None,
    goal: ArrayLike | None = None,
    method: FitMethod = "trajectory",
    velocity_weight: float = 0.0,
    terminal_weight: float = 0.0,
    limits: str | None = None,
    state_names: Sequence[str] | None = None,
    units: Sequence[str] | None = None,
    evaluate: bool = True,
) -> FitResult:
    """Fit a DMP to one demonstration.

    Parameters
    ----------
    t : array_like, shape (n,)
        Strictly increasing sample times, s (not necessarily uniform).
    y : array_like, shape (n, n_dims) or (n,)
        Demonstrated positions.
    yd, ydd : array_like, same shape as ``y``, optional
        Velocities and accelerations; estimated by second-order finite differences when not given.
    params : DMPParams, optional
    goal : array_like, shape (n_dims,), optional
        The primitive's goal (e.g. the target an MPC flew to); the demonstration's last sample by default.
        The weights are fitted for this goal, so the stored primitive is the one scored.
    method : {"trajectory", "forcing"}
        ``"trajectory"``: least squares of the exact rollout from rest to the demonstration (default);
        ``"forcing"``: the classic forcing-term regression. See the module docstring.
    velocity_weight : float
        ``"trajectory"`` only: weight (s) of the velocity residual beside the position residual (0: positions only).
    terminal_weight : float
        ``"trajectory"`` only: weight of arriving, ``y(tau) = goal`` and ``yd(tau) = 0``, relative to the whole
        demonstration (1: the end counts as much as all samples together; 0: none, the default). Worth setting
        when ``goal`` is not the demonstration's last sample (e.g. an MPC's target that it stopped short of).
    limits : {"uav2d"} or None
        ``"trajectory"`` only: keep the stored primitive within this vehicle's limits (speed, turn rate, lateral
        velocity, as :func:`~aeroprim.primitives.primitive_feasibility` checks them every ``LIMIT_CHECK_DT`` s):
        when the best fit breaks one, the fit is solved as a convex program with the limits as constraints
        (:mod:`aeroprim.primitives._fit_limits`). None (default): unconstrained. ``FitResult.limits`` says what
        happened.
    state_names, units : sequence of str, optional
    evaluate : bool
        Roll the fitted primitive out on the demonstration's times and report the imitation error.

    Returns
    -------
    FitResult
    """
    p = DMPParams() if params is None else params
    check_choice(method, "method", FIT_METHODS)
    velocity_weight = check_positive(velocity_weight, "velocity_weight", allow_zero=True)
    terminal_weight = check_positive(terminal_weight, "terminal_weight", allow_zero=True)
    tt = check_increasing(t, "t", min_size=2)
    ya = check_array(y, "y", ndim=(1, 2))
    ya = ya[:, None] if ya.ndim == 1 else ya
    if ya.shape[0] != tt.size:
        raise ShapeError(f"y: expected {tt.size} rows (one per time in t), got {ya.shape[0]}")
    if ya.shape[1] < 1:
        raise ShapeError(f"y: expected at least one dimension, got shape {ya.shape}")
    n, n_dims = ya.shape
    if n < p.n_basis:
        raise ValidationError(f"y: expected at least n_basis = {p.n_basis} samples to fit, got {n}")
    tt = tt - tt[0]
    tau = float(tt[-1])
    if not tau > 0:
        raise ValidationError(f"t: expected a demonstration of positive duration, got {tau} s")
    step = _uniform_step(tt)
    if yd is None:
        yda = _derivative(ya, tt, step)
    else:
        yda = check_array(yd, "yd", shape=ya.shape if np.ndim(yd) == 2 else (n,)).reshape(n, n_dims)
    if ydd is None:
        ydda = _derivative(yda, tt, step) if n > 2 else np.zeros_like(ya)
    else:
        ydda = check_array(ydd, "ydd", shape=ya.shape if np.ndim(ydd) == 2 else (n,)).reshape(n, n_dims)

    y0 = ya[0].copy()
    g = ya[-1].copy() if goal is None else check_array(goal, "goal", shape=(n_dims,)).copy()
    feats = fit_features(tt, tau, p)  # (n, B), cached per grid
    if p.formulation == "ijspeert2013":
        target = tau**2 * ydda - p.alpha_z * (p.beta * (g[None, :] - ya) - tau * yda)
    else:
        z = _filter_z(tt, ya, g, tau * yda[0], tau, p)
        target = tau * yda - z
    names = tuple(state_names or ())
    limit_info: dict[str, Any] | None = None
    if limits is not None:
        from aeroprim.primitives._fit_limits import LIMIT_FIT_SYSTEMS

        check_choice(limits, "limits", LIMIT_FIT_SYSTEMS)
    if limits is not None and method != "trajectory":
        raise ValidationError(f"limits: the limit-constrained fit is a trajectory fit; got method={method!r}")
    if method == "forcing":
        weights = _solve(feats, target, p.ridge, "forcing")
    else:
        weights, limit_info = _trajectory_weights(tt, ya, yda, y0, g, tau, p, velocity_weight, terminal_weight,
                                                  limits, names)
        if limit_info is not None:
            limit_info = {"system": limits, **limit_info}

    dmp = DMP(weights=weights, start=y0, goal=g, duration=tau, params=p, demo_amplitude=g - y0,
              demo_range=np.ptp(ya, axis=0), state_names=names, units=tuple(units or ()))
    rest = np.zeros(n_dims)
    forcing_rmse = np.sqrt(np.mean((feats @ weights.T - target) ** 2, axis=0))
    common = {"dmp": dmp, "t": tt, "y": ya, "forcing_target": target, "method": method,
              "forcing_rmse": forcing_rmse, "start_velocity": rest, "demo_start_velocity": yda[0].copy(),
              "limits": limit_info}
    if not evaluate:
        return FitResult(rmse=None, max_error=None, relative_rmse=None, reproduction=None, **common)
    # Exactly what consumers do: the stored primitive from its start, at rest, on the demonstration's times.
    rep = dmp.rollout(t=tt)
    err = rep.y - ya
    rmse = np.sqrt(np.mean(err**2, axis=0))
    scale = np.maximum(np.ptp(ya, axis=0), 1e-12)
    return FitResult(rmse=rmse, max_error=np.max(np.abs(err), axis=0), relative_rmse=rmse / scale,
                     reproduction=rep, **common)
