"""A tight reachable tube: the linearization along the reference plus a bound on the nonlinear remainder.

The deviation ``e = x - x*`` from the reference ``x*`` (the solution from the centre of the initial box)
obeys ``e' = A(t) e + r(t, e)`` with ``A(t) = J(x*(t), t)`` and the Taylor remainder
``|r_i| <= 1/2 sum_jk H_ijk |e_j| |e_k|`` (``H_ijk`` a bound of ``|d^2 f_i / dx_j dx_k|``). By variation of
constants

    e(t_k) = Phi(t_k, t_0) e_0 + sum_j int_{t_j}^{t_j+1} Phi(t_k, s) r(s, e(s)) ds,

so with the initial box of half-widths ``r_0`` the radius at ``t_k`` is

    R_k = |Phi(t_k, t_0)| r_0 + sum_{j<k} |Phi(t_k, t_j+1)| b_j + eps_k.

The first term is *exactly* the hull of the linearized image of the box (attained at its corners): for small
boxes the tube is as tight as the sampled hull. ``b_j = h_j E_j rho_j`` bounds the remainder's contribution on
``[t_j, t_j+1]`` with ``E_j = expm(|A|_j h_j) >= |Phi(s', s)|`` element-wise (every Peano-Baker term is bounded
by the absolute values), ``rho_j`` the remainder bound over an enclosure ``G_j >= |e(s)|`` of the interval,
found by a fixed point ``E_j (R_j + h_j rho(G)) <= G``. Each remainder term is mapped by its own transition
matrix (no wrapping effect), and ``eps_k`` is the integration error of the reference (RK4 with ``substeps``
against RK4 with twice as many, Richardson, times 2).

Soundness assumptions (stated, not hidden; the Monte-Carlo check measures them, ``rigorous=False``):
``f`` is twice continuously differentiable on the enclosures (e.g. no input saturates there), and the
bounds ``H`` and ``|A|`` taken at the enclosure's corners, centre and random points at three times per
interval, times ``safety`` (default 2), hold over the whole enclosure. Radii are at the grid times.
"""

from __future__ import annotations

import logging

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike, NDArray

from aeroprim._checks import check_array, check_increasing, check_int, check_range, check_rng
from aeroprim._errors import NotCertifiedError, ShapeError
from aeroprim.analysis._integrate import VectorField, simulate_batch
from aeroprim.analysis._rates import JacobianFn, box_corners, evaluate_jacobian
from aeroprim.analysis._tube import ReachableTube

__all__ = ["linearization_tube"]

logger = logging.getLogger(__name__)

FloatArray = NDArray[np.float64]


def _variational(
    f: VectorField, jac: JacobianFn, t: FloatArray, x0: FloatArray, substeps: int
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
    """Reference and one-interval transition matrices by RK4 on ``(x, Phi)``.

    Returns the reference (N, n), transitions ``Phi(t_k+1, t_k)`` (N-1, n, n), the sub-step states
    (N-1, substeps+1, n), the sub-step Jacobians (N-1, substeps+1, n, n) and the sub-step transitions
    ``Phi(t_k,m, t_k)`` (N-1, substeps+1, n, n).
    """
    n = x0.size
    eye = np.eye(n)

    def rhs(x: FloatArray, phi: FloatArray, s: float) -> tuple[FloatArray, FloatArray]:
        a = evaluate_jacobian(jac, x[None], s)[0]
        return np.asarray(f(x, s), dtype=np.float64), a @ phi

    xs = np.empty((t.size, n))
    xs[0] = x0
    trans = np.empty((t.size - 1, n, n))
    sub_x = np.empty((t.size - 1, substeps + 1, n))
    sub_phi = np.empty((t.size - 1, substeps + 1, n, n))
    x = x0.copy()
    for k in range(t.size - 1):
        grid = np.linspace(t[k], t[k + 1], substeps + 1)
        phi = eye.copy()
        sub_x[k, 0] = x
        sub_phi[k, 0] = eye
        for j in range(substeps):
            s0, s1 = float(grid[j]), float(grid[j + 1])
            h, sm = s1 - s0, 0.5 * (s0 + s1)
            k1 = rhs(x, phi, s0)
            k2 = rhs(x + 0.5 * h * k1[0], phi + 0.5 * h * k1[1], sm)
            k3 = rhs(x + 0.5 * h * k2[0], phi + 0.5 * h * k2[1], sm)
            k4 = rhs(x + h * k3[0], phi + h * k3[1], s1)
            x = x + (h / 6.0) * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
            phi = phi + (h / 6.0) * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
            sub_x[k, j + 1] = x
            sub_phi[k, j + 1] = phi
        xs[k + 1] = x
        trans[k] = phi
    times = np.stack([np.linspace(t[k], t[k + 1], substeps + 1) for k in range(t.size - 1)])
    sub_j = np.stack([np.stack([evaluate_jacobian(jac, sub_x[k, j][None], float(times[k, j]))[0]
                                for j in range(substeps + 1)]) for k in range(t.size - 1)])
    return xs, trans, sub_x, sub_j, sub_phi


def _hessian_bound(
    jac: JacobianFn, low: FloatArray, high: FloatArray, times: tuple[float, ...], rng: np.random.Generator,
    n_random: int,
) -> FloatArray:
    """``max |d^2 f_i / dx_j dx_k|`` (n, n, n) from central differences of ``jac`` at sampled points of the box."""
    n = low.size
    pts = [0.5 * (low + high)[None], low + (high - low) * rng.random((n_random, n))]
    if n <= 8:
        pts.append(box_corners(low, high))
    p = np.concatenate(pts, axis=0)
    step = 1e-4 * (1.0 + np.abs(p))  # (P, n)
    pert = step[:, :, None] * np.eye(n)[None]  # (P, k, n): perturb component k
    plus = (p[:, None, :] + pert).reshape(-1, n)
    minus = (p[:, None, :] - pert).reshape(-1, n)
    best = np.zeros((n, n, n))
    for s in times:
        jp = evaluate_jacobian(jac, plus, s).reshape(p.shape[0], n, n, n)  # (P, k, i, j)
        jm = evaluate_jacobian(jac, minus, s).reshape(p.shape[0], n, n, n)
        d = np.abs(jp - jm) / (2.0 * step[:, :, None, None])  # d J_ij / d x_k
        best = np.maximum(best, np.max(np.transpose(d, (0, 2, 3, 1)), axis=0))  # (i, j, k)
    return best


def linearization_tube(
    f: VectorField,
    jac: JacobianFn,
    t: ArrayLike,
    x0_low: ArrayLike,
    x0_high: ArrayLike,
    *,
    substeps: int = 4,
    safety: float = 2.0,
    n_random: int = 8,
    inflate: float = 1.1,
    max_tries: int = 30,
    rng: np.random.Generator | int | None = 0,
) -> ReachableTube:
    """Reachable tube of ``x' = f(x, t)`` from ``[x0_low, x0_high]``: linearization + remainder bound.

    Parameters
    ----------
    f : callable
        Vectorized vector field ``f(x, t)``: (..., n), float -> (..., n).
    jac : callable
        Its Jacobian ``jac(x, t)``: (..., n), float -> (..., n, n).
    t : array_like, shape (N,)
        Time grid (s).
    x0_low, x0_high : array_like, shape (n,)
        Initial box.
    substeps : int
        RK4 steps per grid interval for the reference and the transition matrices.
    safety : float
        Factor (>= 1) on the sampled bounds of ``|J|`` and of the second derivatives.
    n_random : int
        Random points per enclosure (besides its corners and centre) where the second derivatives are taken.
    inflate : float
        Enlargement of the enclosure guess when the fixed point fails.
    max_tries : int
        Enlargements per interval before giving up.
    rng : Generator, int or None

    Returns
    -------
    ReachableTube
        ``method="linearization"``, ``rigorous=False`` (see the module's assumptions); ``growth`` holds the
        transition matrices ``Phi(t_k+1, t_k)``, shape (N-1, n, n).

    Raises
    ------
    NotCertifiedError
        If no enclosure closes the fixed point on some interval (the remainder dominates: a smaller box or a
        finer grid is needed).
    """
    tt = check_increasing(t, "t", min_size=2)
    lo = check_array(x0_low, "x0_low", ndim=1)
    hi = check_array(x0_high, "x0_high", shape=lo.shape)
    if np.any(hi < lo):
        raise ShapeError("x0_high: expected x0_high >= x0_low in every component")
    substeps = check_int(substeps, "substeps", minimum=1)
    safety = check_range(safety, "safety", 1.0, None)
    inflate = check_range(inflate, "inflate", 1.0, None, inclusive=False)
    max_tries = check_int(max_tries, "max_tries", minimum=1)
    gen = check_rng(rng)
    n = lo.size
    c0, r0 = 0.5 * (lo + hi), 0.5 * (hi - lo)
    center, trans, sub_x, sub_j, sub_phi = _variational(f, jac, tt, c0, substeps)
    fine = simulate_batch(f, tt, c0, substeps=2 * substeps)
    eps = 2.0 * (16.0 / 15.0) * np.abs(center - fine)
    n_int = tt.size - 1
    radius = np.empty((tt.size, n))
    radius[0] = r0 + eps[0]
    cumulative = np.eye(n)  # Phi(t_k, t_0)
    carried = np.zeros((0, n, n))  # Phi(t_k, t_j+1) for every earlier interval j
    contributions = np.zeros((0, n))  # b_j
    enc_lo, enc_hi = np.empty((n_int, n)), np.empty((n_int, n))
    for k in range(n_int):
        h = float(tt[k + 1] - tt[k])
        times = (float(tt[k]), float(0.5 * (tt[k] + tt[k + 1])), float(tt[k + 1]))
        x_lo, x_hi = sub_x[k].min(axis=0), sub_x[k].max(axis=0)
        drift = (h / substeps) * np.max(np.abs(np.asarray(f(sub_x[k], float(tt[k])))), axis=0)
        x_lo, x_hi = x_lo - drift, x_hi + drift
        a_ref = np.max(np.abs(sub_j[k]), axis=0)
        lin_sub = np.abs(sub_phi[k]) @ radius[k]  # (substeps+1, n): |Phi(t_k,m, t_k)| R_k
        g = inflate * np.max(lin_sub, axis=0)
        closed = False
        for _ in range(max_tries):
            if not np.all(np.isfinite(g)):
                break
            hess = safety * _hessian_bound(jac, x_lo - g, x_hi + g, times, gen, n_random)
            a_abs = a_ref + np.einsum("ijk,k->ij", hess, g)  # |J| over the enclosure
            e_sub = scipy.linalg.expm(a_abs * (h / substeps))
            e_full = scipy.linalg.expm(a_abs * h)
            rho = 0.5 * np.einsum("ijk,j,k->i", hess, g, g)
            need = np.max(lin_sub @ e_sub.T, axis=0) + h * (e_full @ rho)
            if np.all(need <= g):
                closed = True
                break
            g = inflate * np.maximum(g, need)
        if not closed:
            raise NotCertifiedError(
                f"linearization_tube: the remainder bound does not close on [{tt[k]:.5g}, {tt[k + 1]:.5g}] s "
                f"(enclosure {float(np.max(g)):.3g}): use a smaller initial box or a finer grid"
            )
        enc_lo[k], enc_hi[k] = x_lo - g, x_hi + g
        b = h * (e_full @ rho)
        carried = np.concatenate([trans[k] @ carried, np.eye(n)[None]], axis=0)
        contributions = np.concatenate([contributions, b[None]], axis=0)
        cumulative = trans[k] @ cumulative
        remainder = np.einsum("jab,jb->a", np.abs(carried), contributions)
        radius[k + 1] = np.abs(cumulative) @ r0 + remainder + eps[k + 1]
    logger.info("linearization tube: final max radius %.3g", float(np.max(radius[-1])))
    return ReachableTube(
        t=tt,
        center=center,
        radius=radius,
        enclosure_low=enc_lo,
        enclosure_high=enc_hi,
        growth=trans,
        method="linearization",
        rigorous=False,
        x0_low=lo,
        x0_high=hi,
        disturbance=np.zeros(n),
    )
