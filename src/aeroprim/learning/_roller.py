"""Fused batched rollouts for learning: positions, velocities and accelerations of K weight sets in one product.

The DMP's rollout operator (:func:`aeroprim.primitives.rollout_operator`, the package's one rollout engine) gives
``y``, ``yd`` and ``ydd`` of either formulation as affine maps of the scaled weights
(:meth:`~aeroprim.primitives.RolloutOperator.weight_response`). This module only lays them out for PI^2: one
matrix product and one addition per batch, with the projections on the basis vectors in the same product.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from aeroprim._checks import check_positive
from aeroprim._errors import ShapeError
from aeroprim.primitives import DMP, forcing_derivatives, gaussian_activations, rollout_operator
from aeroprim.systems import Trajectories

__all__ = ["LinearRoller"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class LinearRoller:
    """Rolls out one primitive (its start, goal and duration) for many weight sets.

    Attributes
    ----------
    dmp : DMP
    t : ndarray, shape (n,)
    maps : ndarray, shape (n_basis, 3 n)
        ``[y, yd, ydd]`` per unit scaled weight.
    offset : ndarray, shape (D, 3, n)
        ``[y; yd; ydd]`` with all weights zero (the spring-damper's free response towards the goal).
    scale : ndarray, shape (D,)
        Spatial scale applied to the weights.
    features : ndarray, shape (n, n_basis)
        ``g_t`` of eq. 20 (normalized basis times the gate).
    activations : ndarray, shape (n, n_basis)
        Raw Gaussian activations ``psi_j(t_i)`` (eq. 23's time weights).
    step_weights : ndarray, shape (n,)
        Trapezoid quadrature weights of the grid.
    goal : ndarray, shape (D,)
    extended : ndarray, shape (D, n_basis, 4 n)
        Per dimension ``[scale_d * maps, features^T]``: trajectories and projections ``g^T w`` in one product.
    higher_maps : ndarray, shape (n_basis, 2 n), or None
        ``[jerk, snap]`` per unit scaled weight, in closed form (built when asked, ``build(higher=True)``).
    higher_offset : ndarray, shape (D, 2, n), or None
        ``[jerk; snap]`` with all weights zero.
    """

    dmp: DMP
    t: FloatArray
    maps: FloatArray
    offset: FloatArray
    scale: FloatArray
    features: FloatArray
    activations: FloatArray
    step_weights: FloatArray
    goal: FloatArray
    extended: FloatArray
    higher_maps: FloatArray | None = None
    higher_offset: FloatArray | None = None

    @classmethod
    def build(cls, dmp: DMP, dt: float, *, higher: bool = False) -> LinearRoller:
        """Precompute the maps on the grid ``dt * arange(round(duration / dt) + 1)``.

        With ``higher``, also jerk and snap in closed form (the transformation system differentiated, with the
        forcing term's exact derivatives: :func:`~aeroprim.primitives.forcing_derivatives`), so that the
        rollouts carry ``yddd`` and ``ydddd``; they cost one more product per batch.
        """
        dt = check_positive(dt, "dt")
        tau = dmp.duration
        n = round(tau / dt) + 1
        op = rollout_operator(tau, dmp.params, dt=dt, n_steps=n)
        maps, offset = op.weight_response(np.asarray(dmp.start), np.asarray(dmp.goal))  # (B, 3 n), (D, 3, n)
        psi = gaussian_activations(op.feats.phase, dmp.params)
        quad = np.zeros(n)
        if n > 1:
            quad[:-1] += 0.5 * dt
            quad[1:] += 0.5 * dt
        else:
            quad[:] = 1.0
        scale = dmp.spatial_scale()
        feats = np.asarray(op.feats.values)
        extended = np.ascontiguousarray(np.concatenate(
            [scale[:, None, None] * maps[None], np.broadcast_to(feats.T[None], (scale.size, *feats.T.shape))], axis=2))
        hm, ho = _higher_maps(dmp, np.asarray(op.t), maps, offset) if higher else (None, None)
        return cls(dmp=dmp, t=np.asarray(op.t), maps=maps, offset=offset, scale=scale, features=feats,
                   activations=psi, step_weights=quad, goal=np.array(dmp.goal), extended=extended,
                   higher_maps=hm, higher_offset=ho)

    def _higher(self, weights: FloatArray) -> tuple[FloatArray | None, FloatArray | None]:
        """Jerk and snap (K, n, D) of the weight sets (K, D, B); None without the maps."""
        if self.higher_maps is None or self.higher_offset is None:
            return None, None
        k, d, b = weights.shape
        n = self.t.size
        ws = (weights * self.scale[None, :, None]).reshape(k * d, b)
        out = (ws @ self.higher_maps).reshape(k, d, 2, n)
        out += self.higher_offset[None]
        out = out.transpose(2, 0, 3, 1)
        return out[0], out[1]

    @property
    def n_steps(self) -> int:
        """Number of grid times n."""
        return int(self.t.size)

    def roll(self, weights: FloatArray) -> Trajectories:
        """Trajectories of the weight sets ``weights``.

        Parameters
        ----------
        weights : ndarray, shape (K, D, n_basis)

        Returns
        -------
        Trajectories
            ``y``, ``yd``, ``ydd`` of shape (K, n, D).
        """
        k, d, b = weights.shape
        if (d, b) != self.dmp.weights.shape:
            raise ShapeError(f"weights: expected shape (K, {d}, {b}) with (D, B) = {self.dmp.weights.shape}, "
                             f"got {weights.shape}")
        ws = (weights * self.scale[None, :, None]).reshape(k * d, b)
        n = self.t.size
        out = (ws @ self.maps).reshape(k, d, 3, n)
        out += self.offset[None]
        out = out.transpose(2, 0, 3, 1)  # (3, K, n, D), a view
        jerk, snap = self._higher(weights)
        return Trajectories(t=self.t, y=out[0], yd=out[1], ydd=out[2], goal=self.goal,
                            step_weights=self.step_weights, names=self.dmp.state_names, units=self.dmp.units,
                            yddd=jerk, ydddd=snap)

    def roll_projected(self, weights: FloatArray) -> tuple[Trajectories, FloatArray]:
        """Like :meth:`roll`, and also the projections ``g_i^T w_kd`` of the weights on the basis vectors.

        Parameters
        ----------
        weights : ndarray, shape (K, D, n_basis)

        Returns
        -------
        traj : Trajectories
        projections : ndarray, shape (K, D, n)
        """
        n = self.t.size
        k, d, _ = weights.shape
        # One weight set goes through the same (gemm) product as a batch: numpy multiplies a single row by
        # gemv, which rounds differently, and the noiseless learning curve would then depend on the batch size.
        rows = weights if k > 1 else np.concatenate([weights, weights])
        out = np.matmul(rows.transpose(1, 0, 2), self.extended)[:, :k]  # (D, K, 4 n)
        traj = out[:, :, :3 * n].reshape(d, k, 3, n)
        traj += self.offset[:, None]
        y = traj.transpose(2, 1, 3, 0)  # (3, K, n, D), a view
        jerk, snap = self._higher(weights)
        return (Trajectories(t=self.t, y=y[0], yd=y[1], ydd=y[2], goal=self.goal, step_weights=self.step_weights,
                             names=self.dmp.state_names, units=self.dmp.units, yddd=jerk, ydddd=snap),
                out[:, :, 3 * n:].transpose(1, 0, 2))


def _higher_maps(dmp: DMP, t: FloatArray, maps: FloatArray, offset: FloatArray) -> tuple[FloatArray, FloatArray]:
    """``([jerk, snap] per unit scaled weight (B, 2 n), [jerk; snap] at zero weights (D, 2, n))``.

    The transformation system differentiated once and twice (the formulas of
    :func:`~aeroprim.primitives.rollout_flat`), linear in the scaled weights like ``yd`` and ``ydd`` are; the
    forcing term's derivatives per basis function are those of a unit primitive with one dimension per basis
    function (identity weights, spatial scale 1).
    """
    p = dmp.params
    b, n = p.n_basis, t.size
    unit = DMP(weights=np.eye(b), start=np.zeros(b), goal=np.ones(b), duration=dmp.duration, params=p)
    jets = [f.T for f in forcing_derivatives(unit, t)]  # the forcing term and 3 derivatives per basis, (B, n)
    az, bz, tau = p.alpha_z, p.beta, dmp.duration
    m_yd, m_ydd = maps[:, n:2 * n], maps[:, 2 * n:3 * n]
    o_yd, o_ydd = offset[:, 1], offset[:, 2]
    if p.formulation == "ijspeert2013":
        m_j = (-az * bz * m_yd - az * tau * m_ydd + jets[1]) / tau**2
        m_s = (-az * bz * m_ydd - az * tau * m_j + jets[2]) / tau**2
    else:
        m_j = (-az * bz * m_yd - az * tau * m_ydd + az * jets[1] + tau * jets[2]) / tau**2
        m_s = (-az * bz * m_ydd - az * tau * m_j + az * jets[2] + tau * jets[3]) / tau**2
    o_j = (-az * bz * o_yd - az * tau * o_ydd) / tau**2  # the forcing term is zero at zero weights
    o_s = (-az * bz * o_ydd - az * tau * o_j) / tau**2
    return np.ascontiguousarray(np.concatenate([m_j, m_s], axis=1)), np.ascontiguousarray(np.stack([o_j, o_s], 1))
