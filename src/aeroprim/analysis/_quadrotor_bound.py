"""A sound bound of the quadrotor closed loop's contraction rate over a tube, per time interval.

For a time interval ``I_k`` and the tube ``x*(t) + D`` (``D`` the deviation box, half-widths ``r``), every
Jacobian of the loop there is ``J(c + d, ref)`` with the nominal's errors, attitude and rates ``c`` in a thin
box ``C_k`` (their hull over ``I_k``), the reference in its hull ``R_k`` and ``|d| <= r``. By the mean value
theorem, with ``H_j = dJ/dx_j`` enclosed over the whole box ``X_k = C_k + D`` (mid ``Hm_j``, radius ``Hr_j``)
and ``J(C_k, R_k)`` enclosed (mid ``Jm``, radius ``Jr``)::

    J in Jm + sum_j Hm_j d_j + [-E, E],     E = Jr + sum_j Hr_j r_j

and since the measure is convex in the matrix and 1-Lipschitz in the induced norm,

    mu_M(J) <= max over the 2^n corners d of mu_M(Jm + sum_j Hm_j d_j) + || |Theta| E |Theta^-1| ||_2 + eps_k

(``eps_k = 64 n eps cond(M) max ||A||``, the rounding of the corners' measures). The enclosures are interval
arithmetic on the loop's formulas (:mod:`aeroprim.analysis._quadrotor_enclosure`), so given ``C_k`` and
``R_k`` the bound is sound. ``R_k`` is enclosed from the primitive's closed form
(:mod:`aeroprim.analysis._flat_enclosure`); ``C_k`` is the enclosed range of the tube's centre, the RK4
nominal's cubic Hermite interpolant over each step (:mod:`aeroprim.analysis._nominal_enclosure`, a known
curve whose distance to the true nominal is bounded there): both are bounds.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import product

import numpy as np
from numpy.typing import NDArray

from aeroprim.analysis._interval import Interval
from aeroprim.analysis._quadrotor_enclosure import SE3Gains, enclose_hessian, enclose_loop

__all__ = ["IntervalBoxes", "TubeBound", "bound_tube", "corner_jacobians", "hull_boxes", "linear_parts",
           "reach_corners", "refine"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class IntervalBoxes:
    """Per time interval (K of them): the nominal's and the reference's hulls.

    Attributes
    ----------
    centre : Interval
        (K, n): position and velocity errors of the nominal (m, m/s), its MRP and body rates (and rotor speeds).
    mid : ndarray, shape (K, n)
        The same at the middle of each interval.
    a_ref, v_ref : Interval
        (K, 3): the reference's acceleration and velocity.
    yaw, yaw_dot : Interval
        (K,): the reference's yaw and yaw rate.
    """

    centre: Interval
    mid: FloatArray
    a_ref: Interval
    v_ref: Interval
    yaw: Interval
    yaw_dot: Interval

    def take(self, idx: NDArray[np.intp]) -> IntervalBoxes:
        """The boxes of the intervals ``idx``."""
        return IntervalBoxes(centre=self.centre[idx], mid=self.mid[idx], a_ref=self.a_ref[idx],
                             v_ref=self.v_ref[idx], yaw=self.yaw[idx], yaw_dot=self.yaw_dot[idx])

    def widened(self, half: FloatArray) -> Interval:
        """The boxes ``C_k + D``, (K, n)."""
        return Interval(self.centre.lo - half, self.centre.hi + half)

    def reach(self, half: FloatArray) -> FloatArray:
        """Half-widths about :attr:`mid` that cover ``C_k + D``, (K, n)."""
        return np.asarray(np.maximum(self.centre.hi - self.mid, self.mid - self.centre.lo) + half)


def _union(iv: Interval, per: int) -> Interval:
    """Hull of each group of ``per`` consecutive intervals: (K*per, ...) -> (K, ...)."""
    k = iv.lo.shape[0] // per
    shape = (k, per, *iv.lo.shape[1:])
    return Interval(iv.lo[: k * per].reshape(shape).min(axis=1), iv.hi[: k * per].reshape(shape).max(axis=1))


def hull_boxes(centre: Interval, errors: FloatArray, reference: dict[str, Interval], per: int) -> IntervalBoxes:
    """The boxes of K coarse intervals from the enclosures over K*per fine ones: the tube's centre ``centre``
    (K*per, n) and the reference (``a_ref``, ``v_ref`` (K*per, 3), ``yaw``, ``yaw_dot`` (K*per,)); ``mid``: the
    centre's samples ``errors`` (K*per+1, n) in the middle of each interval for an even ``per``, else at its
    left end."""
    mid = errors[per // 2::per][: (errors.shape[0] - 1) // per]
    return IntervalBoxes(centre=_union(centre, per), mid=mid, a_ref=_union(reference["a_ref"], per),
                         v_ref=_union(reference["v_ref"], per), yaw=_union(reference["yaw"], per),
                         yaw_dot=_union(reference["yaw_dot"], per))


@dataclass(frozen=True, eq=False)
class TubeBound:
    """The bound per interval.

    Attributes
    ----------
    bound : ndarray, shape (K,)
        Upper bound of ``mu_M(J)`` over each (interval x tube), 1/s.
    corner_max : ndarray, shape (K,)
        The largest measure at the corners of the linear part.
    remainder : ndarray, shape (K,)
        ``|| |Theta| E |Theta^-1| ||_2``.
    rounding : float
        ``eps_k`` (the same for all intervals), 1/s.
    worst_corner : ndarray, shape (K, n)
        Signs of the corner that attains ``corner_max`` (0 in the directions bounded by the triangle inequality).
    thrust_low, thrust_high : ndarray, shape (K,)
        Enclosure of the rotor thrusts asked over each (interval x tube), N.
    """

    bound: FloatArray
    corner_max: FloatArray
    remainder: FloatArray
    rounding: float
    worst_corner: FloatArray
    thrust_low: FloatArray
    thrust_high: FloatArray


@dataclass(frozen=True, eq=False)
class _Linear:
    jm: FloatArray  # (K, n, n)
    hm: FloatArray  # (K, n, n, n): [..., i, j, k] = d J_ij / d x_k
    err: FloatArray  # (K, n, n): E
    reach: FloatArray  # (K, n): half-widths about the interval's middle covering C_k + D
    thrust: Interval  # (K, n_rotors)


def _linear_parts(gains: SE3Gains, boxes: IntervalBoxes, half: FloatArray) -> _Linear:
    c = Interval(boxes.mid, boxes.mid)
    args = (boxes.a_ref, boxes.v_ref, boxes.yaw, boxes.yaw_dot)
    x = boxes.widened(half)
    lag = gains.rotors is not None
    j0 = enclose_loop(gains, c[:, 0:3], c[:, 3:6], c[:, 6:9], c[:, 9:12], *args, c[:, 12:] if lag else None).jacobian
    whole = enclose_loop(gains, x[:, 0:3], x[:, 3:6], x[:, 6:9], x[:, 9:12], *args, x[:, 12:] if lag else None)
    hess = enclose_hessian(gains, x[:, 0:3], x[:, 3:6], x[:, 6:9], x[:, 9:12], *args, x[:, 12:] if lag else None)
    reach = boxes.reach(half)
    err = j0.rad + np.einsum("...ijk,...k->...ij", hess.rad, reach)
    return _Linear(jm=j0.mid, hm=hess.mid, err=err, reach=reach, thrust=whole.rotor_thrusts)


def corner_jacobians(lin: _Linear, half: FloatArray, signs: FloatArray) -> FloatArray:
    """``Jm + sum_j Hm_j s_j r_j`` for signs (V, n): (K, V, n, n)."""
    return np.asarray(lin.jm[:, None] + np.einsum("kabj,vj->kvab", lin.hm, signs * half))


def reach_corners(lin: _Linear, signs: FloatArray) -> FloatArray:
    """``Jm + sum_j Hm_j s_j reach_j`` with one sign vector per interval (K, n): (K, n, n)."""
    return np.asarray(lin.jm + np.einsum("kabj,kj->kab", lin.hm, signs * lin.reach))


def refine(lin: _Linear, bound: TubeBound, sub_lin: _Linear, sub: TubeBound, which: NDArray[np.intp],
           per: int) -> tuple[TubeBound, FloatArray]:
    """Replace the bounds of the intervals ``which`` by the worst of their ``per`` sub-intervals' when lower.

    Returns the merged bound and each interval's worst corner matrix (K, n, n), the one its ``corner_max``
    was measured at (for the metric's re-verification).
    """
    mats = reach_corners(lin, bound.worst_corner)
    n = lin.jm.shape[-1]
    sub_mats = reach_corners(sub_lin, sub.worst_corner).reshape(which.size, per, n, n)
    b, c, r, w = bound.bound.copy(), bound.corner_max.copy(), bound.remainder.copy(), bound.worst_corner.copy()
    sb = sub.bound.reshape(which.size, per)
    pick = np.argmax(sb, axis=1)
    rows = np.arange(which.size)
    better = sb[rows, pick] < b[which]
    k, j = which[better], pick[better]
    flat = rows[better] * per + j
    b[k], c[k], r[k], w[k] = sb[rows, pick][better], sub.corner_max[flat], sub.remainder[flat], sub.worst_corner[flat]
    mats[k] = sub_mats[rows[better], j]
    merged = TubeBound(bound=b, corner_max=c, remainder=r, rounding=max(bound.rounding, sub.rounding),
                       worst_corner=w, thrust_low=bound.thrust_low, thrust_high=bound.thrust_high)
    return merged, mats


def linear_parts(gains: SE3Gains, boxes: IntervalBoxes, half: FloatArray) -> _Linear:
    """Enclosures of the loop over every interval's tube: the linear part and the remainder ``E``."""
    return _linear_parts(gains, boxes, half)


def bound_tube(lin: _Linear, half: FloatArray, theta: FloatArray, *, enumerate_dims: int = 8) -> TubeBound:
    """The sound bound of ``mu_M`` over each interval's tube, ``M = Theta^T Theta``.

    The linear part's measure is maximized over the corners of the ``enumerate_dims`` directions whose
    slopes ``||sym(Theta Hm_j Theta^-1)|| reach_j`` are largest (``2^enumerate_dims`` corners, exact there by
    convexity); the other directions are bounded by the triangle inequality, ``sum_j ||...|| reach_j``.
    """
    inv = np.linalg.inv(theta)
    n = theta.shape[0]
    base = theta @ lin.jm @ inv  # (K, n, n)
    slopes = np.einsum("ab,kbcj,cd->kjad", theta, lin.hm, inv) * lin.reach[:, :, None, None]  # (K, n, n, n)
    base = 0.5 * (base + np.swapaxes(base, -1, -2))
    slopes = 0.5 * (slopes + np.swapaxes(slopes, -1, -2))
    size = np.linalg.norm(slopes, ord=2, axis=(-2, -1))  # (K, n)
    m = int(min(max(enumerate_dims, 0), n))
    order = np.argsort(-size, axis=1)
    picked, rest = order[:, :m], order[:, m:]
    signs = np.asarray(list(product((1.0, -1.0), repeat=m))) if m else np.zeros((1, 0))
    k = lin.jm.shape[0]
    corner_max = np.empty(k)
    worst = np.zeros((k, n))
    chunk = max(1, 65536 // signs.shape[0])
    for lo in range(0, k, chunk):
        sl = slice(lo, min(k, lo + chunk))
        sel = np.take_along_axis(slopes[sl], picked[sl][:, :, None, None], axis=1)  # (c, m, n, n)
        mats = base[sl][:, None] + np.einsum("vj,cjab->cvab", signs, sel)
        mu = np.linalg.eigvalsh(mats)[..., -1]  # (c, V)
        w = np.argmax(mu, axis=1)
        corner_max[sl] = mu[np.arange(mu.shape[0]), w]
        rows = np.arange(sl.start, sl.stop)
        worst[rows[:, None], picked[sl]] = signs[w]
    triangle = np.take_along_axis(size, rest, axis=1).sum(axis=1)
    a_norm = float(np.max(np.linalg.norm(lin.jm, axis=(-2, -1))
                          + np.einsum("kj,kj->k", np.linalg.norm(lin.hm, axis=(1, 2)), lin.reach)))
    spread = np.abs(theta)[None] @ lin.err @ np.abs(inv)[None]
    remainder = np.linalg.norm(spread, ord=2, axis=(-2, -1)) + triangle
    cond = float(np.linalg.cond(theta.T @ theta))
    rounding = 64.0 * n * float(np.finfo(np.float64).eps) * cond * a_norm
    bound = corner_max + remainder + rounding
    return TubeBound(bound=bound, corner_max=corner_max, remainder=remainder, rounding=rounding,
                     worst_corner=worst, thrust_low=lin.thrust.lo.min(axis=-1),
                     thrust_high=lin.thrust.hi.max(axis=-1))
