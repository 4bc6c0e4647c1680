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

With ``split`` the initial box is cut into parts, each with its own reference (batched), and the tube is the
hull of their union: the linear part is the same, the remainder bound shrinks like ``1 / split^2``.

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
from aeroprim.systems import rk4_step

__all__ = ["linearization_tube"]

logger = logging.getLogger(__name__)

FloatArray = NDArray[np.float64]


def _variational(
    f: VectorField, jac: JacobianFn, t: FloatArray, x0: FloatArray, substeps: int
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
    """References and one-interval transition matrices by RK4 on ``(x, Phi)``, batched over B boxes.

    ``x0`` (B, n). Returns the references (B, N, n), transitions ``Phi(t_k+1, t_k)`` (B, N-1, n, n), the
    sub-step states (B, N-1, S+1, n), the sub-step Jacobians (B, N-1, S+1, n, n) and the sub-step transitions
    ``Phi(t_k,m, t_k)`` (B, N-1, S+1, n, n), ``S = substeps``.
    """
    b, n = x0.shape
    eye = np.broadcast_to(np.eye(n), (b, n, n))
    n_int = t.size - 1
    xs = np.empty((b, t.size, n))
    trans = np.empty((b, n_int, n, n))
    sub_x = np.empty((b, n_int, substeps + 1, n))
    sub_j = np.empty((b, n_int, substeps + 1, n, n))
    sub_phi = np.empty((b, n_int, substeps + 1, n, n))
    x = x0.copy()
    xs[:, 0] = x

    first_stage: list[FloatArray] = []  # the Jacobian at each step's first stage (its start state and time)

    def rhs(s: float, z: FloatArray) -> FloatArray:
        # z = (x, Phi) flattened, (B, n + n*n): x' = f(x, s), Phi' = A(x, s) Phi
        xx, phi = z[:, :n], z[:, n:].reshape(b, n, n)
        a = evaluate_jacobian(jac, xx, s)
        first_stage.append(a)
        return np.concatenate([np.asarray(f(xx, s), dtype=np.float64), (a @ phi).reshape(b, n * n)], axis=1)

    for k in range(n_int):
        grid = np.linspace(t[k], t[k + 1], substeps + 1)
        z = np.concatenate([x, eye.reshape(b, n * n)], axis=1)
        sub_x[:, k, 0], sub_phi[:, k, 0] = x, eye
        for j in range(substeps):
            first_stage.clear()
            z = rk4_step(rhs, float(grid[j]), float(grid[j + 1]), z)
            sub_j[:, k, j] = first_stage[0]
            sub_x[:, k, j + 1], sub_phi[:, k, j + 1] = z[:, :n], z[:, n:].reshape(b, n, n)
        x, phi = z[:, :n], z[:, n:].reshape(b, n, n)
        sub_j[:, k, substeps] = evaluate_jacobian(jac, x, float(t[k + 1]))
        xs[:, k + 1] = x
        trans[:, k] = phi
    return xs, trans, sub_x, sub_j, sub_phi


def _hessian_bound(
    jac: JacobianFn, low: FloatArray, high: FloatArray, times: tuple[float, ...], rng: np.random.Generator,
    n_random: int,
) -> FloatArray:
    """``max |d^2 f_i / dx_j dx_k|`` (B, n, n, n) from central differences of ``jac`` at points of each box.

    ``low``, ``high`` (B, n); the points are each box's centre, corners (n <= 8) and ``n_random`` random points.
    """
    b, n = low.shape
    pts = [0.5 * (low + high)[:, None], low[:, None] + (high - low)[:, None] * rng.random((b, n_random, n))]
    if n <= 8:
        pts.append(box_corners(low, high))
    p = np.concatenate(pts, axis=1)  # (B, P, n)
    step = 1e-4 * (1.0 + np.abs(p))
    pert = step[..., :, None] * np.eye(n)  # (B, P, k, n)
    plus = (p[..., None, :] + pert).reshape(-1, n)
    minus = (p[..., None, :] - pert).reshape(-1, n)
    best = np.zeros((b, n, n, n))
    for s in times:
        jp = evaluate_jacobian(jac, plus, s).reshape(*p.shape[:2], n, n, n)  # (B, P, k, i, j)
        jm = evaluate_jacobian(jac, minus, s).reshape(*p.shape[:2], n, n, n)
        d = np.abs(jp - jm) / (2.0 * step[..., :, None, None])
        best = np.maximum(best, np.max(np.moveaxis(d, 2, -1), axis=1))  # (B, i, j, k)
    return best


def _split(low: FloatArray, high: FloatArray, parts: tuple[int, ...]) -> tuple[FloatArray, FloatArray]:
    """The initial box cut into ``prod(parts)`` equal boxes: lows and highs (B, n)."""
    edges = [np.linspace(lo, hi, m + 1) for lo, hi, m in zip(low, high, parts, strict=True)]
    idx = np.stack(np.meshgrid(*[np.arange(m) for m in parts], indexing="ij"), axis=-1).reshape(-1, low.size)
    lows = np.stack([edges[d][idx[:, d]] for d in range(low.size)], axis=1)
    highs = np.stack([edges[d][idx[:, d] + 1] for d in range(low.size)], axis=1)
    return lows, highs


def linearization_tube(
    f: VectorField,
    jac: JacobianFn,
    t: ArrayLike,
    x0_low: ArrayLike,
    x0_high: ArrayLike,
    *,
    split: int | tuple[int, ...] = 1,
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
    split : int or tuple of int
        Cut the initial box into ``split`` parts per dimension (or ``split[d]`` in dimension ``d``), build
        one tube per part around its own reference (batched) and return the hull of their union: the linear
        part is unchanged, the remainder bound shrinks like ``1 / split^2``.
    substeps : int
        RK4 steps per grid interval for the references and the transition matrices.
    safety : float
        Factor (>= 1) on the sampled bounds of the second derivatives.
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
        ``method="linearization"``, ``rigorous=False`` (see the module's assumptions); ``center`` is the
        reference from the box centre when ``split == 1``, else the centre of the union's hull; ``growth``
        holds the transition matrices ``Phi(t_k+1, t_k)`` of the first part, shape (N-1, n, n).

    Raises
    ------
    NotCertifiedError
        If no enclosure closes the fixed point on some interval (the remainder dominates: a smaller box, a
        larger ``split`` or a finer grid is needed).
    """
    tt = check_increasing(t, "t", min_size=2)
    lo = check_array(x0_low, "x0_low", ndim=1)
    hi = check_array(x0_high, "x0_high", shape=lo.shape)
    if np.any(hi < lo):
        raise ShapeError("x0_high: expected x0_high >= x0_low in every component")
    n = lo.size
    parts = (split,) * n if isinstance(split, (int, np.integer)) else tuple(split)
    if len(parts) != n:
        raise ShapeError(f"split: expected one count per dimension ({n}), got {len(parts)}")
    parts = tuple(check_int(m, "split", minimum=1) for m in parts)
    substeps = check_int(substeps, "substeps", minimum=1)
    safety = check_range(safety, "safety", 1.0, None)
    inflate = check_range(inflate, "inflate", 1.0, None, inclusive=False)
    max_tries = check_int(max_tries, "max_tries", minimum=1)
    gen = check_rng(rng)
    lows, highs = _split(lo, hi, parts)
    c0, r0 = 0.5 * (lows + highs), 0.5 * (highs - lows)  # (B, n)
    nb = c0.shape[0]
    center, trans, sub_x, sub_j, sub_phi = _variational(f, jac, tt, c0, substeps)
    fine = simulate_batch(f, tt, c0, substeps=2 * substeps)
    eps = 2.0 * (16.0 / 15.0) * np.abs(center - fine)  # (B, N, n)
    n_int = tt.size - 1
    radius = np.empty((nb, tt.size, n))
    radius[:, 0] = r0 + eps[:, 0]
    cumulative = np.broadcast_to(np.eye(n), (nb, n, n)).copy()  # Phi(t_k, t_0) per part
    carried = np.zeros((nb, 0, n, n))  # Phi(t_k, t_j+1) for every earlier interval j
    contributions = np.zeros((nb, 0, n))  # b_j
    enc_lo, enc_hi = np.empty((n_int, n)), np.empty((n_int, n))
    for k in range(n_int):
        h = float(tt[k + 1] - tt[k])
        times = (float(tt[k]), float(0.5 * (tt[k] + tt[k + 1])), float(tt[k + 1]))
        x_lo, x_hi = sub_x[:, k].min(axis=1), sub_x[:, k].max(axis=1)  # (B, n)
        speed = np.abs(np.asarray(f(sub_x[:, k].reshape(-1, n), float(tt[k])))).reshape(nb, -1, n)
        drift = (h / substeps) * np.max(speed, axis=1)
        x_lo, x_hi = x_lo - drift, x_hi + drift
        a_ref = np.max(np.abs(sub_j[:, k]), axis=1)  # (B, n, n)
        lin_sub = np.einsum("bmij,bj->bmi", np.abs(sub_phi[:, k]), radius[:, k])  # (B, S+1, n)
        g = inflate * np.max(lin_sub, axis=1)
        done = np.zeros(nb, dtype=bool)
        rho_keep, e_keep = np.zeros((nb, n)), np.zeros((nb, n, n))
        g_keep = np.zeros((nb, n))
        for _ in range(max_tries):
            todo = ~done & np.all(np.abs(g) < 1e100, axis=1)  # (NaN and inf are not < 1e100)
            if not np.any(todo):
                break
            hess = safety * _hessian_bound(jac, (x_lo - g)[todo], (x_hi + g)[todo], times, gen, n_random)
            gt = g[todo]
            a_abs = a_ref[todo] + np.einsum("bijk,bk->bij", hess, gt)  # |J| over the enclosure
            with np.errstate(over="ignore", invalid="ignore"):  # a blow-up shows as a non-finite need
                e_sub = scipy.linalg.expm(a_abs * (h / substeps))
                e_full = scipy.linalg.expm(a_abs * h)
                rho = 0.5 * np.einsum("bijk,bj,bk->bi", hess, gt, gt)
                need = np.max(np.einsum("bmj,bij->bmi", lin_sub[todo], e_sub), axis=1) + h * np.einsum(
                    "bij,bj->bi", e_full, rho)
            ok = np.all(need <= gt, axis=1)  # False for NaN
            ids = np.flatnonzero(todo)
            rho_keep[ids[ok]], e_keep[ids[ok]], g_keep[ids[ok]] = rho[ok], e_full[ok], gt[ok]
            done[ids[ok]] = True
            with np.errstate(over="ignore", invalid="ignore"):
                g[ids[~ok]] = inflate * np.maximum(gt[~ok], need[~ok])
        if not np.all(done):
            widest = float(np.max(np.where(np.isnan(g), np.inf, g)))
            raise NotCertifiedError(
                f"linearization_tube: the remainder bound does not close on [{tt[k]:.5g}, {tt[k + 1]:.5g}] s "
                f"(enclosure {widest:.3g}): use a smaller initial box, a larger split or a finer grid"
            )
        enc_lo[k] = np.min(x_lo - g_keep, axis=0)
        enc_hi[k] = np.max(x_hi + g_keep, axis=0)
        b = h * np.einsum("bij,bj->bi", e_keep, rho_keep)
        carried = np.concatenate([trans[:, k, None] @ carried, np.broadcast_to(np.eye(n), (nb, 1, n, n))], axis=1)
        contributions = np.concatenate([contributions, b[:, None]], axis=1)
        cumulative = trans[:, k] @ cumulative
        remainder = np.einsum("bjac,bjc->ba", np.abs(carried), contributions)
        radius[:, k + 1] = np.einsum("bij,bj->bi", np.abs(cumulative), r0) + remainder + eps[:, k + 1]
    low_all, high_all = np.min(center - radius, axis=0), np.max(center + radius, axis=0)
    logger.info("linearization tube (%d parts): final max radius %.3g", nb, float(np.max(high_all - low_all) / 2))
    return ReachableTube(
        t=tt,
        center=center[0] if nb == 1 else 0.5 * (low_all + high_all),
        radius=radius[0] if nb == 1 else 0.5 * (high_all - low_all),
        enclosure_low=enc_lo,
        enclosure_high=enc_hi,
        growth=trans[0],
        method="linearization",
        rigorous=False,
        x0_low=lo,
        x0_high=hi,
        disturbance=np.zeros(n),
    )
