"""The linear rollout operator of a DMP on a time grid, computed once and cached.

For a fixed phase the transformation system in ``s = (y, z)`` is linear and time-invariant,
``s' = A s + a_g g + b f(t)``, with ``A = [[0, 1/tau], [-alpha_z beta_z/tau, -alpha_z/tau]]``. Its equilibrium
for ``f = 0`` is ``(g, 0)``, so every trajectory is

``s(t_k) = exp(A t_k) (s_0 - (g, 0)) + (g, 0) + G_k (s * w)``

where ``G_k`` (2 x n_basis) is the response to each basis function's forcing. ``G`` is computed by the exact
step recurrence ``s_{k+1} = E s_k + q_k``, with the forcing integral of each step taken by Gauss-Legendre
quadrature (``n_quad`` nodes, error ~ (h / basis width)^(2 n_quad)), in C via ``lfilter``. The trajectory of any
weights, goal and start is then one matrix product: no loop per step, batched over rollouts.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property, lru_cache

import numpy as np
from numpy.typing import DTypeLike, NDArray

from aeroprim._lru import ByteLRU
from aeroprim.primitives._basis import Features, features
from aeroprim.primitives._linear import expm2, linear_recurrence
from aeroprim.primitives._params import DMPParams

__all__ = ["RolloutOperator", "clear_operator_cache", "operator_nbytes", "rollout_operator", "system_matrix"]

FloatArray = NDArray[np.float64]


def system_matrix(tau: float, params: DMPParams) -> FloatArray:
    """The transformation system's matrix ``A`` (shape (2, 2)) in the state ``(y, z)``.

    Parameters
    ----------
    tau : float
        Duration, s.
    params : DMPParams
    """
    az, bz = params.alpha_z, params.beta
    return np.array([[0.0, 1.0 / tau], [-az * bz / tau, -az / tau]])


@dataclass(frozen=True, eq=False)
class RolloutOperator:
    """Everything a rollout on grid ``t`` needs, independent of weights, goal and start.

    Attributes
    ----------
    t : ndarray, shape (n,)
        Times from the start, s.
    tau : float
    free : ndarray, shape (n, 2, 2)
        ``exp(A t_k)``: the free response.
    gain : ndarray, shape (n, 2, n_basis)
        Forcing response of ``(y, z)`` to a unit weight of each basis function.
    feats : Features
        Forcing features on the grid (``values`` (n, n_basis); ``rates`` for perk2022).
    stacked : ndarray, shape (4 n, n_basis + 3)
        Rows for ``y``, ``yd``, ``ydd`` and ``f`` (n each) against the columns ``[s w, y0 - g, z0, g]``: one
        matrix product of it with the stacked parameters of any number of rollouts gives all four, final.
    """

    t: FloatArray
    tau: float
    params: DMPParams
    free: FloatArray
    gain: FloatArray
    feats: Features
    stacked: FloatArray

    @cached_property
    def _stacked32(self) -> NDArray[np.float32]:
        s32 = self.stacked.astype(np.float32)
        s32.setflags(write=False)
        return s32

    def stacked_as(self, dtype: DTypeLike) -> NDArray[np.floating]:
        """``stacked`` in float64 or float32 (the float32 copy is made once per operator)."""
        return self._stacked32 if np.dtype(dtype) == np.float32 else self.stacked

    def weight_response(self, start: FloatArray, goal: FloatArray, *,
                        n_outputs: int = 3) -> tuple[FloatArray, FloatArray]:
        """The rollout as an affine map of the scaled weights, for one start and goal (at rest).

        ``out[d] = (s_d w_d) @ maps + offset[d]`` gives, per dimension ``d``, the first ``n_outputs`` of
        ``y``, ``yd``, ``ydd``, ``f`` stacked (shape (n_outputs, n) after a reshape): the rows of :attr:`stacked`,
        so every caller rolls out with the same formulas.

        Parameters
        ----------
        start, goal : ndarray, shape (D,)
        n_outputs : int
            1 to 4.

        Returns
        -------
        maps : ndarray, shape (n_basis, n_outputs n)
            Response to a unit scaled weight of each basis function.
        offset : ndarray, shape (D, n_outputs, n)
            Response with all weights zero (the spring-damper's free motion towards the goal).
        """
        n, b = self.t.size, self.params.n_basis
        rows = self.stacked[: n_outputs * n]
        g = np.asarray(goal, dtype=np.float64)
        cols = np.stack([np.asarray(start, dtype=np.float64) - g, np.zeros_like(g), g])  # [y0 - g, z0, g], (3, D)
        offset = (rows[:, b:] @ cols).T.reshape(g.size, n_outputs, n)
        return np.ascontiguousarray(rows[:, :b].T), np.ascontiguousarray(offset)

    @property
    def nbytes(self) -> int:
        """Bytes held by the operator's arrays (a float32 copy of ``stacked`` counted whether made or not)."""
        f = self.feats
        arrays = [self.t, self.free, self.gain, self.stacked, f.values, f.basis, f.phase]
        if f.rates is not None:
            arrays.append(f.rates)
        return sum(int(a.nbytes) for a in arrays) + self.stacked.nbytes // 2


def operator_nbytes(n_steps: int, params: DMPParams) -> int:
    """Peak bytes of building the operator on ``n_steps`` times (kept arrays and the quadrature's temporaries).

    Known before anything is built, so callers can refuse a grid that would not fit.
    """
    b = params.n_basis
    kept = 4 * (b + 3) * 1.5 + 4 + 2 * b + 3 * b + 2  # stacked (+ float32 copy), free, gain, features, t, phase
    build = 4 * (b + 3) + 5 * b  # hstack/vstack temporaries and the quadrature features (>= 4 nodes)
    return int(8 * n_steps * (kept + build))


@lru_cache(maxsize=64)
def _gauss_legendre(n: int) -> tuple[FloatArray, FloatArray]:
    """Gauss-Legendre nodes and weights on [0, 1] (read-only; kept: ``n`` is 4..40, and ``leggauss`` was a fifth
    of an operator's build)."""
    x, w = np.polynomial.legendre.leggauss(n)
    nodes, weights = 0.5 * (x + 1.0), 0.5 * w
    nodes.setflags(write=False)
    weights.setflags(write=False)
    return nodes, weights


def _n_quad(h_max: float, tau: float, params: DMPParams) -> int:
    # Basis functions are ~ tau / n_basis wide in time; keep h / width * (1 / n_quad) small.
    width = params.overlap * tau / max(params.n_basis - 1, 1)
    return int(np.clip(np.ceil(4 + 6 * h_max / width), 4, 40))


def _build(t: FloatArray, tau: float, params: DMPParams) -> RolloutOperator:
    a = system_matrix(tau, params)
    n = t.size
    b = params.n_basis
    free = expm2(a, t - t[0])
    feats = features(t, tau, params, rates=params.formulation == "perk2022")
    h = np.diff(t)
    if n > 1:
        uniform = bool(np.allclose(h, h[0], rtol=1e-9, atol=0.0))
        nodes, wq = _gauss_legendre(_n_quad(float(h.max()), tau, params))
        bvec = np.array([0.0, 1.0 / tau]) if params.formulation == "ijspeert2013" else np.array([1.0 / tau, 0.0])
        tq = t[:-1, None] + h[:, None] * nodes[None, :]  # (n-1, m)
        fq = features(tq.reshape(-1), tau, params).values.reshape(n - 1, nodes.size, b)
        if uniform:
            kern = expm2(a, h[0] * (1.0 - nodes)) @ bvec  # (m, 2)
            kern = kern * (h[0] * wq)[:, None]
            q = np.einsum("ji,kjb->kib", kern, fq)
            e = expm2(a, h[:1])[0]
        else:
            lag = (h[:, None] * (1.0 - nodes[None, :])).reshape(-1)
            kern = (expm2(a, lag) @ bvec).reshape(n - 1, nodes.size, 2) * (h[:, None] * wq[None, :])[:, :, None]
            q = np.einsum("kji,kjb->kib", kern, fq)
            e = expm2(a, h)
        gain = linear_recurrence(e, q)
    else:
        gain = np.zeros((1, 2, b))
    stacked = _stack(free, gain, feats, tau, params)
    for arr in (free, gain, stacked, feats.values, feats.basis, feats.phase):
        arr.setflags(write=False)
    return RolloutOperator(t=t, tau=tau, params=params, free=free, gain=gain, feats=feats, stacked=stacked)


def _stack(free: FloatArray, gain: FloatArray, feats: Features, tau: float, p: DMPParams) -> FloatArray:
    """Affine rows for y, yd, ydd and f in the columns ``[s w (n_basis), y0 - g, z0, g]``."""
    n, b = feats.values.shape
    az, bz = p.alpha_z, p.beta
    one, zero = np.ones((n, 1)), np.zeros((n, 1))
    y_rows = np.hstack([gain[:, 0, :], free[:, 0, 0:1], free[:, 0, 1:2], one])
    z_rows = np.hstack([gain[:, 1, :], free[:, 1, 0:1], free[:, 1, 1:2], zero])
    f_rows = np.hstack([feats.values, zero, zero, zero])
    g_only = np.hstack([np.zeros((n, b + 2)), one])
    accel = az * (bz * (g_only - y_rows) - z_rows)  # alpha_z (beta_z (g - y) - z)
    if p.formulation == "ijspeert2013":
        yd_rows = z_rows / tau
        ydd_rows = (accel + f_rows) / tau**2
    else:
        assert feats.rates is not None
        yd_rows = (z_rows + f_rows) / tau
        ydd_rows = (accel / tau + np.hstack([feats.rates, zero, zero, zero])) / tau
    stacked = np.ascontiguousarray(np.vstack([y_rows, yd_rows, ydd_rows, f_rows]))
    stacked[np.abs(stacked) < np.finfo(np.float64).tiny] = 0.0  # subnormals would slow every product down
    return stacked


_MAX_CACHE_BYTES = 512 * 2**20
_uniform_cache: ByteLRU[RolloutOperator] = ByteLRU(_MAX_CACHE_BYTES, 64, lambda op: op.nbytes)
_grid_cache: ByteLRU[RolloutOperator] = ByteLRU(_MAX_CACHE_BYTES // 4, 16, lambda op: op.nbytes)


def _cached_uniform(dt: float, n_steps: int, tau: float, params: DMPParams) -> RolloutOperator:
    def build() -> RolloutOperator:
        t = dt * np.arange(n_steps, dtype=np.float64)
        t.setflags(write=False)
        return _build(t, tau, params)

    return _uniform_cache.get((dt, n_steps, tau, params), build)


def _cached_grid(t_bytes: bytes, tau: float, params: DMPParams) -> RolloutOperator:
    def build() -> RolloutOperator:
        t = np.frombuffer(t_bytes, dtype=np.float64).copy()
        t.setflags(write=False)
        return _build(t, tau, params)

    return _grid_cache.get((t_bytes, tau, params), build)


def clear_operator_cache() -> None:
    """Forget every cached operator (the next rollout on each grid builds its operator again), and the fits'
    factored problems built from them."""
    from aeroprim.primitives._fit_design import clear_design_cache

    _uniform_cache.clear()
    _grid_cache.clear()
    clear_design_cache()


def rollout_operator(
    tau: float, params: DMPParams, *, dt: float | None = None, n_steps: int | None = None, t: FloatArray | None = None
) -> RolloutOperator:
    """The (cached) rollout operator on a uniform grid ``dt * arange(n_steps)`` or on given times ``t``.

    Operators are kept in a least-recently-used cache of at most 64 uniform grids and 16 explicit ones, and
    512 MiB and 128 MiB; one larger than that is built for the call and not kept.

    ``t`` must start at 0 and increase strictly (checked by the callers).

    Parameters
    ----------
    tau : float
        Duration (temporal scale), s.
    params : DMPParams
    dt : float, optional
        Step of the uniform grid, s (with ``n_steps``).
    n_steps : int, optional
    t : ndarray, shape (n,), optional
        Explicit times instead of the uniform grid.
    """
    if t is not None:
        return _cached_grid(np.ascontiguousarray(t, dtype=np.float64).tobytes(), float(tau), params)
    assert dt is not None and n_steps is not None
    return _cached_uniform(float(dt), int(n_steps), float(tau), params)
