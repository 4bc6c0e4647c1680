"""The quadrotor closed loop's computed nominal as a known curve, and its defect bounded over every step.

The certificate's tube is centred on ``p(t)``, the piecewise cubic Hermite interpolant of the RK4 nominal
``x_i`` with the field's values ``F(x_i, t_i)`` as slopes (a C^1 curve given by its coefficients, so its
hulls are exact polynomial ranges, enclosed). ``p`` is not a solution of the loop; its defect
``d(t) = p'(t) - F(p(t), t)`` is bounded here on every step ``[t_i, t_i + h]`` by Taylor's theorem::

    |d_j(t_i + s)| <= |d_j(t_i)| + s |d_j'(t_i)| + s^2 / 2 max |d_j''|       (s <= h / q, on q pieces)

with ``d``, ``d'`` at the pieces' starts and ``d''`` over each piece enclosed by second-order interval
derivatives in the single variable ``s`` (:class:`~aeroprim.analysis._interval.Dual2`): the state enters as
``p`` minus the reference (errors), the reference as its Taylor forms about the table
(:class:`~aeroprim.analysis._flat_enclosure.FlatEnclosure`, remainder the snap's enclosure), and the loop's
formulas are those of :mod:`aeroprim.analysis._quadrotor_enclosure`. Rows 0-2 (``p' = v``) are polynomials:
their defect is enclosed exactly.

With the loop contracting at rate ``lambda`` in the metric ``M`` over the tube ``p(t) + D``, a trajectory
``x`` in it obeys ``D+ |x - p|_M <= -lambda |x - p|_M + |d|_M``, so from ``|x(0) - p(0)|_M <= rho - delta``,
``delta = max_t |d(t)|_M / lambda``, it stays within ``rho`` of ``p`` (inside ``D``), and any two such
trajectories (the true nominal from ``x(0) = p(0)`` among them, which stays within ``delta`` of ``p``)
approach each other like ``exp(-lambda t)``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from aeroprim.analysis._flat_enclosure import FlatEnclosure
from aeroprim.analysis._interval import Dual2, Interval
from aeroprim.analysis._quadrotor_enclosure import SE3Gains
from aeroprim.analysis._quadrotor_enclosure import _terms as loop_terms

__all__ = ["NominalCurve", "defect_bounds", "nominal_curve"]

FloatArray = NDArray[np.float64]
Taylor = list[Interval]  # coefficients of s^0, s^1, ...: the last may be an interval (a Lagrange remainder)


def _pt(a: FloatArray) -> Interval:
    v = np.asarray(a, dtype=np.float64)
    return Interval(v, v)


@dataclass(frozen=True, eq=False)
class NominalCurve:
    """The Hermite interpolant of a sampled nominal, ``p(t_i + s) = sum_k coef[i, k] s^k`` on each step.

    Attributes
    ----------
    coef : ndarray, shape (N, 4, n)
    h : float
        Step, s.
    """

    coef: FloatArray
    h: float

    def taylor(self) -> list[Taylor]:
        """Per state (n): the polynomial's coefficients as point intervals, each (N,)."""
        return [[_pt(self.coef[:, k, j]) for k in range(4)] for j in range(self.coef.shape[2])]


def nominal_curve(x: FloatArray, slope: FloatArray, h: float) -> NominalCurve:
    """The cubic Hermite interpolant through ``x`` (N+1, n) with slopes ``slope`` (N+1, n), step ``h``."""
    x0, x1, s0, s1 = x[:-1], x[1:], slope[:-1], slope[1:]
    a2 = (3.0 * (x1 - x0) / h - 2.0 * s0 - s1) / h
    a3 = (2.0 * (x0 - x1) / h + s0 + s1) / (h * h)
    return NominalCurve(coef=np.stack([x0, s0, a2, a3], axis=1), h=float(h))


def _derivative(t: Taylor) -> Taylor:
    return [c * float(k) for k, c in enumerate(t) if k > 0] or [_pt(np.zeros_like(t[0].lo))]


def _evaluate(t: Taylor, s: Interval) -> Interval:
    """``sum_k t_k s^k`` for ``s >= 0`` (shape (N,) or broadcast)."""
    out, power = t[0], None
    for c in t[1:]:
        power = s if power is None else power * s
        out = out + c * power
    return out


def _minus(a: Taylor, b: Taylor) -> Taylor:
    n = max(len(a), len(b))
    zero = _pt(np.zeros_like(a[0].lo))
    return [(a[k] if k < len(a) else zero) - (b[k] if k < len(b) else zero) for k in range(n)]


def _reference(enc: FlatEnclosure, m: int, dim: int) -> Taylor:
    """``y^(m)`` of dimension ``dim`` about each step's start: ``c_(m+k) / k!`` for ``k <= 3 - m``, and the
    snap's enclosure over the step ``/ (4 - m)!`` as the Lagrange remainder's coefficient."""
    fact = [1.0, 1.0, 2.0, 6.0, 24.0]
    out = [_pt(enc.start_values[m + k][:, dim]) / fact[k] for k in range(4 - m)]
    return [*out, enc.over[4][:, dim] / fact[4 - m]]


class _Components:
    """A 3-vector of numbers indexed as ``v[..., i]`` (what the loop's formulas do with the reference)."""

    def __init__(self, items: list[Any]) -> None:
        self.items = items

    def __getitem__(self, key: Any) -> Any:
        return self.items[key[-1] if isinstance(key, tuple) else key]


def _dual(t: Taylor, s: Interval) -> Dual2:
    d1 = _derivative(t)
    d2 = _derivative(d1)
    v, g, h = _evaluate(t, s), _evaluate(d1, s), _evaluate(d2, s)
    return Dual2(v, Interval(g.lo[..., None], g.hi[..., None]), Interval(h.lo[..., None, None], h.hi[..., None, None]))


def _field(gains: SE3Gains, states: list[Taylor], ref: dict[str, Any], s: Interval) -> list[Dual2]:
    x = [_dual(t, s) for t in states]
    rows, _ = loop_terms(gains, x, _Components([_dual(t, s) for t in ref["a"]]),
                         _Components([_dual(t, s) for t in ref["v"]]), _dual(ref["yaw"], s),
                         _dual(ref["yaw_dot"], s))
    return rows


def defect_bounds(gains: SE3Gains, curve: NominalCurve, enc: FlatEnclosure, pos_idx: Any, yaw_idx: int | None,
                  yaw: float, *, pieces: int = 2) -> tuple[Interval, FloatArray]:
    """The tube's centre in error coordinates and the defect, over every step of ``curve``.

    Parameters
    ----------
    gains : SE3Gains
    curve : NominalCurve
        N steps of length ``h``.
    enc : FlatEnclosure
        The reference over the same N steps.
    pos_idx, yaw_idx
        The primitive's position dimensions and its yaw's (None: the heading ``yaw`` is constant).
    pieces : int
        Pieces per step for the defect's Taylor bound.

    Returns
    -------
    centre : Interval
        (N, n): position and velocity errors of ``p`` (m, m/s), its MRP and rates (and rotor speeds), over
        each step.
    defect : ndarray, shape (N, n)
        ``max |d_j|`` over each step (1/s units of each state).
    """
    n = curve.coef.shape[0]
    p = curve.taylor()
    pos = [_reference(enc, 0, int(i)) for i in np.atleast_1d(pos_idx)]
    vel = [_reference(enc, 1, int(i)) for i in np.atleast_1d(pos_idx)]
    acc = [_reference(enc, 2, int(i)) for i in np.atleast_1d(pos_idx)]
    if yaw_idx is None:
        ref_yaw, ref_rate = [_pt(np.full(n, float(yaw)))], [_pt(np.zeros(n))]
    else:
        ref_yaw, ref_rate = _reference(enc, 0, yaw_idx), _reference(enc, 1, yaw_idx)
    states = [_minus(p[j], pos[j]) for j in range(3)] + [_minus(p[3 + j], vel[j]) for j in range(3)] + p[6:]
    ref = {"a": acc, "v": vel, "yaw": ref_yaw, "yaw_dot": ref_rate}
    whole = Interval(np.zeros(n), np.full(n, np.nextafter(curve.h, np.inf)))
    centre = [_evaluate(t, whole) for t in states]
    centre_iv = Interval(np.stack([c.lo for c in centre], -1), np.stack([c.hi for c in centre], -1))
    dim = len(p)
    bound = np.zeros((n, dim))
    piece = curve.h / pieces
    dp = [_derivative(t) for t in p]
    for q in range(pieces):
        start = Interval(np.full(n, q * piece), np.full(n, q * piece))
        start = Interval(np.nextafter(start.lo, -np.inf).clip(0.0), np.nextafter(start.hi, np.inf))
        span = Interval(start.lo, np.full(n, np.nextafter((q + 1) * piece, np.inf)))
        at = _field(gains, states, ref, start)
        over = _field(gains, states, ref, span)
        for j in range(3, dim):
            d0 = _evaluate(dp[j], start) - at[j].val
            d1 = _evaluate(_derivative(dp[j]), start) - Interval(at[j].grad.lo[..., 0], at[j].grad.hi[..., 0])
            d2 = _evaluate(_derivative(_derivative(dp[j])), span) - Interval(over[j].hess.lo[..., 0, 0],
                                                                            over[j].hess.hi[..., 0, 0])
            mag = (_abs(d0) + _abs(d1) * piece + _abs(d2) * (0.5 * piece * piece)) * (1.0 + 1e-12)
            bound[:, j] = np.maximum(bound[:, j], mag)
    for j in range(3):  # p' - v: a polynomial (its range over the step, enclosed)
        d = _minus(dp[j], p[3 + j])
        bound[:, j] = _abs(_evaluate(d, whole)) * (1.0 + 1e-12)
    return centre_iv, bound


def _abs(iv: Interval) -> FloatArray:
    return np.asarray(np.maximum(np.abs(iv.lo), np.abs(iv.hi)))
