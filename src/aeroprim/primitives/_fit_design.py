"""The trajectory fit's least-squares problem, factored once per time grid and cached.

The rows of the trajectory fit (:func:`aeroprim.primitives.fit_dmp`, ``method="trajectory"``) depend only on the
demonstration's times, the duration, the DMP's shape and the velocity and terminal weights, not on the
demonstrated positions. :func:`trajectory_design` builds them once per such key, with the Cholesky factor of the
regularized normal matrix ``D^T D + lambda I`` (``B x B``) and the solution operator
``P = (D^T D + lambda I)^-1 D^T`` (``B x m``, from that factor), and keeps them in a least-recently-used cache
bounded by bytes; a fit then costs one ``B x m`` by ``m x n_dims`` product. Fitting many demonstrations recorded on
the same clock (a library build, a benchmark, a retry) reuses them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.linalg import cho_factor, cho_solve

from aeroprim._errors import ValidationError
from aeroprim._lru import ByteLRU
from aeroprim.primitives._basis import features
from aeroprim.primitives._operator import RolloutOperator, rollout_operator
from aeroprim.primitives._params import DMPParams

__all__ = ["TrajectoryDesign", "clear_design_cache", "fit_features", "trajectory_design"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class TrajectoryDesign:
    """Rows of the trajectory fit and the factor of its regularized normal matrix.

    Attributes
    ----------
    operator : RolloutOperator
        The rollout operator on the demonstration's times.
    design : ndarray, shape (m, n_basis)
        Rows of the least-squares problem: ``n`` positions, then ``n`` velocities (times ``velocity_weight``) when
        it is positive, then two terminal rows (arrive, at rest) when ``terminal_weight`` is positive.
    fixed : ndarray, shape (m, 3)
        The same rows' response to ``[y0 - g, z0, g]`` (the weight-free part, subtracted from the target).
    factor : tuple
        ``scipy.linalg.cho_factor`` of ``design^T design + lambda I``.
    solution : ndarray, shape (n_basis, m)
        ``(design^T design + lambda I)^-1 design^T``, by two triangular solves with ``factor`` (C-contiguous).
    n_samples : int
    """

    operator: RolloutOperator
    design: FloatArray
    fixed: FloatArray
    factor: tuple[FloatArray, bool]
    solution: FloatArray
    n_samples: int

    @property
    def nbytes(self) -> int:
        """Bytes held besides the (separately cached) operator."""
        return int(self.design.nbytes + self.fixed.nbytes + self.factor[0].nbytes + self.solution.nbytes)

    def solve(self, target: FloatArray) -> FloatArray:
        """``argmin ||design w - target||^2 + lambda ||w||^2`` per column: shape (n_dims, n_basis)."""
        return np.asarray((self.solution @ target).T)


_cache: ByteLRU[TrajectoryDesign] = ByteLRU(64 * 2**20, 32, lambda d: d.nbytes)
_features: ByteLRU[FloatArray] = ByteLRU(32 * 2**20, 32, lambda a: a.nbytes)


def clear_design_cache() -> None:
    """Forget every cached design and feature matrix (the next fit on each grid builds them again)."""
    _cache.clear()
    _features.clear()


def fit_features(tt: FloatArray, tau: float, params: DMPParams) -> FloatArray:
    """The (cached, read-only) forcing features on times ``tt`` (n,): shape (n, n_basis), as ``features().values``."""
    def build() -> FloatArray:
        values = np.ascontiguousarray(features(tt, tau, params).values)
        values.setflags(write=False)
        return values

    return _features.get((np.ascontiguousarray(tt, dtype=np.float64).tobytes(), float(tau), params), build)


def _build(tt: FloatArray, tau: float, p: DMPParams, velocity_weight: float,
           terminal_weight: float) -> TrajectoryDesign:
    op = rollout_operator(tau, p, t=tt)
    n, b = tt.size, p.n_basis
    design = op.stacked[:n, :b]
    fixed = op.stacked[:n, b:]
    if velocity_weight > 0:
        design = np.vstack([design, velocity_weight * op.stacked[n:2 * n, :b]])
        fixed = np.vstack([fixed, velocity_weight * op.stacked[n:2 * n, b:]])
    if terminal_weight > 0:
        # Arrive: y(tau) = g and yd(tau) = 0 (times tau, in m), weighted like sqrt(n) samples.
        k = np.sqrt(n) * terminal_weight
        design = np.vstack([design, k * op.stacked[n - 1, :b], k * tau * op.stacked[2 * n - 1, :b]])
        fixed = np.vstack([fixed, k * op.stacked[n - 1, b:], k * tau * op.stacked[2 * n - 1, b:]])
    design = np.ascontiguousarray(design)
    gram = design.T @ design
    lam = p.ridge * max(float(np.trace(gram)) / b, 1e-300)
    gram[np.diag_indices(b)] += lam
    try:
        factor = cho_factor(gram, lower=False, check_finite=False)
    except np.linalg.LinAlgError:
        raise ValidationError(f"y: the trajectory regression is singular for n_basis = {b}; use fewer basis "
                              "functions or a positive ridge") from None
    solution = np.ascontiguousarray(cho_solve(factor, design.T, check_finite=False))
    for a in (design, fixed, factor[0], solution):
        a.setflags(write=False)
    return TrajectoryDesign(operator=op, design=design, fixed=np.ascontiguousarray(fixed), factor=factor,
                            solution=solution, n_samples=n)


def trajectory_design(tt: FloatArray, tau: float, params: DMPParams, velocity_weight: float,
                      terminal_weight: float) -> TrajectoryDesign:
    """The (cached) trajectory-fit problem on times ``tt`` (shape (n,), from 0); see the module docstring."""
    key = (np.ascontiguousarray(tt, dtype=np.float64).tobytes(), float(tau), params, float(velocity_weight),
           float(terminal_weight))
    return _cache.get(key, lambda: _build(tt, tau, params, velocity_weight, terminal_weight))
