"""The trajectory-space fit under the vehicle's limits: a convex program in the weights (cvxpy + Clarabel).

The exact rollout from rest is affine in the weights (:mod:`aeroprim.primitives._operator`), so on the grid the
feasibility check uses (``dt`` apart over the duration) the velocities are ``Yd = Yd_0 + G_v W^T``. For the 2D UAV
(``uav2d``, eq. 34) the limits of :func:`aeroprim.systems.check_feasibility` then become

- speed ``||(x'_k, y'_k)|| <= v_max``: one second-order cone per step;
- turn rate ``|beta'_k| <= w_max``: linear;
- lateral velocity ``|-x'_k sin(beta_k) + y'_k cos(beta_k)| <= tol``: bilinear in the weights, so it is linearized
  at the heading of the previous solution (``beta_k`` fixed, the constraint linear) and the program is solved
  again until the true check passes (sequential convex programming; usually one or two rounds).

Each bound is tightened by ``margin`` (relative, :data:`LIMIT_MARGIN`) so that a check on another grid still
passes and learning has room to explore. The objective is
the trajectory fit's regularized least squares, written through the Cholesky factor of its Gram matrix (a
``B x B`` block per dimension, whatever the number of samples).

Why it is needed: an MPC demonstration starts at full speed and saturates its inputs; the best unconstrained fit
from rest lags at the start and overshoots by about a third to catch up (0.79 m/s against 0.6).
"""

from __future__ import annotations

import logging
from typing import Any

import numpy as np
from numpy.typing import NDArray

from aeroprim._cvx import solve_clarabel
from aeroprim._errors import ValidationError
from aeroprim.primitives._operator import RolloutOperator
from aeroprim.systems import Unicycle2D, get_system

__all__ = ["LIMIT_FIT_SYSTEMS", "LIMIT_MARGIN", "constrained_weights"]

logger = logging.getLogger(__name__)

FloatArray = NDArray[np.float64]

#: Systems whose limits the constrained fit knows.
LIMIT_FIT_SYSTEMS: tuple[str, ...] = ("uav2d",)

#: Relative tightening of every limit in the fit: headroom for PI^2 to explore without leaving the limits at once.
#: With the former limits penalty of ``aeroprim learn`` (weight 1e5, starting at the limit) 0.01 was too little
#: (nearly every exploring update broke a limit) and 0.05 was used. The penalty now starts 1 % inside the limits
#: (``aeroprim.learning.ScaledEq47Cost.limit_margin``), so the fit keeps 2 %: on the default preset's flight to
#: (1.5, 1.5, 0) with 10 bases the imitation misses by 1.27 / 2.51 cm RMSE in x / y (2.33 / 4.81 cm with 0.05, 0.87
#: / 1.25 cm with none; the best fit without limits, 0.39 / 0.15 cm, flies 0.65 m/s and 0.97 rad/s), and PI^2
#: through the closed loop kept 71 of its 101 iterates within the limits, its final one included.
LIMIT_MARGIN = 0.02


def _index(names: tuple[str, ...], name: str, default: int, n_dims: int) -> int | None:
    if name in names:
        return names.index(name)
    return default if default < n_dims and not any(names) else None


def constrained_weights(
    unconstrained: FloatArray,
    design: FloatArray,
    target: FloatArray,
    ridge: float,
    check: RolloutOperator,
    fixed: FloatArray,
    system: str,
    state_names: tuple[str, ...],
    *,
    margin: float = LIMIT_MARGIN,
    lateral_tolerance: float | None = None,
    max_rounds: int = 6,
) -> tuple[FloatArray, dict[str, Any]]:
    """Weights minimizing the trajectory fit's least squares subject to ``system``'s limits on ``check``'s grid.

    Parameters
    ----------
    unconstrained : ndarray, shape (n_dims, n_basis)
        The unconstrained least-squares weights (returned as they are when they keep the limits).
    design : ndarray, shape (m, n_basis)
        Rows of the least-squares problem (positions, optional velocities and terminal rows).
    target : ndarray, shape (m, n_dims)
    ridge : float
        Tikhonov weight relative to the mean squared column of ``design`` (as the unconstrained fit).
    check : RolloutOperator
        Operator on the grid the limits are enforced on.
    fixed : ndarray, shape (3, n_dims)
        ``[y0 - g, z0, g]``: the weight-free columns of the rollout.
    system : {"uav2d"}
    state_names : tuple of str
    margin : float
        Relative tightening of every bound, in [0, 0.5) (:data:`LIMIT_MARGIN` by default).
    lateral_tolerance : float, optional
        uav2d: allowed lateral velocity, m/s (default ``0.1 v_max``, as the check).
    max_rounds : int
        Largest number of linearizations of the lateral constraint.

    Returns
    -------
    weights : ndarray, shape (n_dims, n_basis)
    info : dict
        ``rounds`` (programs solved; 0 when the unconstrained fit is within the limits), ``status`` (the solver's
        last status) and ``feasible`` (the untightened limits hold on the grid). The rounds stop when every step
        keeps at least half the ``margin``, or after ``max_rounds``.

    Raises
    ------
    ValidationError
        ``system`` has no constrained fit, or the state names lack x and y.
    """
    import cvxpy as cp

    if system not in LIMIT_FIT_SYSTEMS:
        raise ValidationError(f"system: the limit-constrained fit knows {list(LIMIT_FIT_SYSTEMS)}, got {system!r}")
    if not 0.0 <= margin < 0.5:
        raise ValidationError(f"margin: expected a relative tightening in [0, 0.5), got {margin}")
    sys_ = get_system(system)
    assert isinstance(sys_, Unicycle2D)
    n_dims = target.shape[1]
    ix, iy, ib = (_index(state_names, n, i, n_dims) for n, i in (("x", 0), ("y", 1), ("beta", 2)))
    if ix is None or iy is None:
        raise ValidationError(f"state_names: a uav2d primitive needs x and y, got {list(state_names)}")
    p = sys_.params
    v_max = max(abs(p.v_min), abs(p.v_max))
    tol = 0.1 * v_max if lateral_tolerance is None else float(lateral_tolerance)
    shrink = 1.0 - margin

    b = design.shape[1]
    gram = design.T @ design
    lam = ridge * max(float(np.trace(gram)) / b, 1e-300)
    gram[np.diag_indices(b)] += lam
    chol = np.linalg.cholesky(gram)  # gram = L L^T
    rhs = np.linalg.solve(chol, design.T @ target)  # (B, D): ||L^T w - rhs||^2 = fit + const

    n = check.t.size
    g_y, g_v = check.stacked[:n, :b], check.stacked[n:2 * n, :b]
    y_fixed, v_fixed = check.stacked[:n, b:] @ fixed, check.stacked[n:2 * n, b:] @ fixed  # (n, D)
    # Whitened variables u = L^T w: the objective is ||u - rhs||^2 (identity Hessian), the velocities
    # v_fixed + (g_v L^-T) u; the weights' own scale (often 1e5) never reaches the solver.
    white_v = np.linalg.solve(chol, g_v.T).T  # (n, B)

    def worst(weights: FloatArray) -> dict[str, FloatArray]:
        """|value| / limit of each limited quantity on the whole grid."""
        vel = v_fixed + g_v @ weights.T
        out = {"speed": np.hypot(vel[:, ix], vel[:, iy]) / v_max}
        if ib is not None:
            beta = y_fixed[:, ib] + g_y @ weights[ib]
            out["turn_rate"] = np.abs(vel[:, ib]) / p.w_max
            out["lateral_velocity"] = np.abs(-vel[:, ix] * np.sin(beta) + vel[:, iy] * np.cos(beta)) / tol
        return out

    weights = unconstrained
    ratios = worst(weights)
    if max(float(r.max()) for r in ratios.values()) <= shrink + 0.5 * margin:  # with at least half the headroom
        return weights, {"rounds": 0, "status": "unconstrained fit within the limits", "feasible": True}
    # Cutting planes: the limits at every `stride`-th step of the grid, then at any step that still breaks one
    # (velocities are smooth on the scale of a basis function, so few are added).
    stride = max(1, n // 100)
    active = {kind: set(range(0, n, stride)) for kind in ratios}
    status, rounds, feasible = "not solved", 0, False
    while rounds < max_rounds:
        rounds += 1
        u = cp.Variable((b, n_dims))
        cons = []
        idx = sorted(active["speed"])
        v_s = v_fixed[idx] + white_v[idx] @ u
        cons.append(cp.norm(cp.hstack([v_s[:, [ix]], v_s[:, [iy]]]), 2, axis=1) <= shrink * v_max)
        if ib is not None:
            idx = sorted(active["turn_rate"])
            cons.append(cp.abs(v_fixed[idx, ib] + white_v[idx] @ u[:, ib]) <= shrink * p.w_max)
            idx = sorted(active["lateral_velocity"])
            beta = y_fixed[idx, ib] + g_y[idx] @ weights[ib]  # linearized at the last solution's heading
            v_l = v_fixed[idx] + white_v[idx] @ u
            lateral = -cp.multiply(np.sin(beta), v_l[:, ix]) + cp.multiply(np.cos(beta), v_l[:, iy])
            cons.append(cp.abs(lateral) <= shrink * tol)
        problem = cp.Problem(cp.Minimize(cp.sum_squares(u - rhs)), cons)
        try:
            solve_clarabel(problem)
        except cp.error.SolverError as exc:  # numerical trouble: keep the last weights, say so
            status = f"solver error: {exc}"
            break
        status = str(problem.status)
        if u.value is None or status not in ("optimal", "optimal_inaccurate"):
            break
        weights = np.linalg.solve(chol.T, np.asarray(u.value, dtype=np.float64)).T.copy()
        ratios = worst(weights)
        peak = max(float(r.max()) for r in ratios.values())
        feasible = peak <= 1.0 + 1e-9
        if peak <= shrink + 0.5 * margin:  # at least half the headroom everywhere
            break
        for kind, r in ratios.items():
            active[kind].update(np.flatnonzero(r > shrink + 0.5 * margin).tolist())
    logger.info("limit-constrained fit (%s): %d round(s), status %s, feasible %s", system, rounds, status, feasible)
    return weights, {"rounds": rounds, "status": status, "feasible": feasible}
