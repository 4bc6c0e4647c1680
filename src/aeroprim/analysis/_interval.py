"""Interval arithmetic with outward rounding, and forward-mode derivatives over intervals, batched in numpy.

:class:`Interval` holds element-wise bounds ``lo <= x <= hi`` (numpy arrays of any shape). Every operation
returns an enclosure of the exact real result for all arguments in its operands: ``+``, ``-``, ``*``,
``/`` and ``sqrt`` are IEEE 754 operations, correctly rounded (at most half an ulp off), so widening each
computed bound by one ulp outwards (``np.nextafter``) makes it sound. ``cos``/``sin`` are taken by the
mean-value form about the midpoint, widened by ``1e-15`` (numpy's ``cos``/``sin`` are accurate to a few ulp,
below ``4.5e-16`` on ``[-1, 1]``).

:class:`Dual` is a value and its gradient with respect to ``n`` seeds, both intervals: evaluating a formula
on duals whose values enclose a box and whose gradients are the seeds' unit vectors encloses the formula's
gradient at every point of the box (the chain rule applied to enclosures of each factor). This is how
:mod:`aeroprim.analysis._quadrotor_enclosure` encloses a closed loop's Jacobian over a cell, with no
hand-derived Jacobian and no finite differences.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from aeroprim._errors import ValidationError

__all__ = ["Dual", "Dual2", "Interval"]

FloatArray = NDArray[np.float64]
_TRIG_SLACK = 1.0e-15


def _down(a: FloatArray) -> FloatArray:
    return np.asarray(np.nextafter(a, -np.inf))


def _up(a: FloatArray) -> FloatArray:
    return np.asarray(np.nextafter(a, np.inf))


@dataclass(frozen=True, eq=False)
class Interval:
    """Element-wise bounds ``lo <= x <= hi`` (broadcastable arrays)."""

    lo: FloatArray
    hi: FloatArray

    @staticmethod
    def of(lo: ArrayLike, hi: ArrayLike | None = None) -> Interval:
        """``[lo, hi]`` (a point when ``hi`` is omitted)."""
        a = np.asarray(lo, dtype=np.float64)
        b = a if hi is None else np.asarray(hi, dtype=np.float64)
        if np.any(b < a) or not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
            raise ValidationError("interval: expected finite lo <= hi")
        return Interval(a, b)

    @property
    def mid(self) -> FloatArray:
        """Midpoint (rounded; not itself an enclosure)."""
        return np.asarray(0.5 * (self.lo + self.hi))

    @property
    def rad(self) -> FloatArray:
        """A radius that covers the interval from :attr:`mid`: ``max(mid - lo, hi - mid)`` rounded up."""
        m = self.mid
        return np.maximum(_up(m - self.lo), _up(self.hi - m))

    def __getitem__(self, key: Any) -> Interval:
        return Interval(self.lo[key], self.hi[key])

    def __neg__(self) -> Interval:
        return Interval(-self.hi, -self.lo)

    def __add__(self, other: Interval | float) -> Interval:
        o = _as_interval(other)
        return Interval(_down(self.lo + o.lo), _up(self.hi + o.hi))

    __radd__ = __add__

    def __sub__(self, other: Interval | float) -> Interval:
        o = _as_interval(other)
        return Interval(_down(self.lo - o.hi), _up(self.hi - o.lo))

    def __rsub__(self, other: float) -> Interval:
        return _as_interval(other) - self

    def __mul__(self, other: Interval | float) -> Interval:
        o = _as_interval(other)
        p = (self.lo * o.lo, self.lo * o.hi, self.hi * o.lo, self.hi * o.hi)
        lo = np.minimum(np.minimum(p[0], p[1]), np.minimum(p[2], p[3]))
        hi = np.maximum(np.maximum(p[0], p[1]), np.maximum(p[2], p[3]))
        return Interval(_down(lo), _up(hi))

    __rmul__ = __mul__

    def sqr(self) -> Interval:
        """``x^2`` (tighter than ``x * x``: the dependency is kept)."""
        a, b = self.lo * self.lo, self.hi * self.hi
        lo = np.where((self.lo <= 0) & (self.hi >= 0), 0.0, np.minimum(a, b))
        return Interval(np.maximum(_down(lo), 0.0), _up(np.maximum(a, b)))

    def recip(self) -> Interval:
        """``1 / x``; the interval must not contain 0."""
        if np.any((self.lo <= 0) & (self.hi >= 0)):
            raise ValidationError("interval: division by an interval that contains 0")
        return Interval(_down(1.0 / self.hi), _up(1.0 / self.lo))

    def __truediv__(self, other: Interval | float) -> Interval:
        return self * _as_interval(other).recip()

    def sqrt(self) -> Interval:
        """``sqrt(x)``; the interval must be non-negative."""
        if np.any(self.lo < 0):
            raise ValidationError("interval: sqrt of an interval below 0")
        return Interval(np.maximum(_down(np.sqrt(self.lo)), 0.0), _up(np.sqrt(self.hi)))

    def cos(self) -> Interval:
        """``cos(x)`` by the mean-value form: ``cos(m) +- r`` (``|sin| <= 1``), within ``[-1, 1]``."""
        m, r = self.mid, self.rad
        c = np.cos(m)
        return Interval(np.maximum(_down(c - r) - _TRIG_SLACK, -1.0), np.minimum(_up(c + r) + _TRIG_SLACK, 1.0))

    def sin(self) -> Interval:
        """``sin(x)`` by the mean-value form: ``sin(m) +- r``, within ``[-1, 1]``."""
        m, r = self.mid, self.rad
        s = np.sin(m)
        return Interval(np.maximum(_down(s - r) - _TRIG_SLACK, -1.0), np.minimum(_up(s + r) + _TRIG_SLACK, 1.0))

    def exp(self) -> Interval:
        """``exp(x)`` (increasing; numpy's ``exp`` is within 1 ulp, widened here by 4 ulp relative)."""
        slack = 4.0 * float(np.finfo(np.float64).eps)
        return Interval(np.maximum(_down(np.exp(self.lo) * (1.0 - slack)), 0.0), _up(np.exp(self.hi) * (1.0 + slack)))

    def hull(self, other: Interval) -> Interval:
        """The smallest interval holding both."""
        return Interval(np.minimum(self.lo, other.lo), np.maximum(self.hi, other.hi))

    def intersect(self, other: Interval) -> Interval:
        """Both at once (callers make sure they overlap)."""
        return Interval(np.maximum(self.lo, other.lo), np.minimum(self.hi, other.hi))

    def subset(self, other: Interval) -> NDArray[np.bool_]:
        """Element-wise: this interval lies inside ``other``."""
        return np.asarray((other.lo <= self.lo) & (self.hi <= other.hi))

    def matmul(self, w: FloatArray) -> Interval:
        """``x @ w`` for a point matrix ``w`` (k, m), contracting the last axis of ``x`` (..., k): (..., m).

        Midpoint-radius form with the rounding of the products bounded by ``gamma_{k+2} (|mid| |w| + rad |w|)``
        (Higham's ``gamma_n = n eps / (1 - n eps)``), doubled, plus the smallest normal number per term.
        """
        w = np.asarray(w, dtype=np.float64)
        k = w.shape[0]
        eps = float(np.finfo(np.float64).eps)
        gamma = 2.0 * (k + 2) * eps / (1.0 - (k + 2) * eps)
        mid, rad = self.mid, self.rad
        aw = np.abs(w)
        centre = mid @ w
        spread = (rad @ aw) * (1.0 + gamma) + gamma * (np.abs(mid) @ aw) + k * float(np.finfo(np.float64).tiny)
        spread = _up(spread)
        return Interval(_down(centre - spread), _up(centre + spread))

    def contains(self, x: ArrayLike) -> NDArray[np.bool_]:
        """Element-wise ``lo <= x <= hi``."""
        v = np.asarray(x, dtype=np.float64)
        return np.asarray((self.lo <= v) & (v <= self.hi))


def _as_interval(x: Interval | float | FloatArray) -> Interval:
    if isinstance(x, Interval):
        return x
    a = np.asarray(x, dtype=np.float64)
    return Interval(a, a)


@dataclass(frozen=True, eq=False)
class Dual:
    """A value (shape ``(...)``) and its gradient (shape ``(..., n)``), both :class:`Interval`.

    Constants (a float, an array or an :class:`Interval` without gradient) mix with duals in every operation.
    """

    val: Interval
    grad: Interval

    @staticmethod
    def seed(box: Interval, n: int | None = None) -> list[Dual]:
        """The independent variables over ``box`` (bounds of shape (..., n)): ``n`` duals, gradients ``e_i``."""
        k = box.lo.shape[-1] if n is None else n
        eye = np.broadcast_to(np.eye(k), (*box.lo.shape[:-1], k, k))
        return [Dual(box[..., i], Interval(eye[..., i, :], eye[..., i, :])) for i in range(k)]

    def _grad_of(self, other: Dual | Interval | float) -> Interval | None:
        return other.grad if isinstance(other, Dual) else None

    def __neg__(self) -> Dual:
        return Dual(-self.val, -self.grad)

    def __add__(self, other: Dual | Interval | float) -> Dual:
        if isinstance(other, Dual):
            return Dual(self.val + other.val, self.grad + other.grad)
        return Dual(self.val + _as_interval(other), self.grad)

    __radd__ = __add__

    def __sub__(self, other: Dual | Interval | float) -> Dual:
        if isinstance(other, Dual):
            return Dual(self.val - other.val, self.grad - other.grad)
        return Dual(self.val - _as_interval(other), self.grad)

    def __rsub__(self, other: Interval | float) -> Dual:
        return Dual(_as_interval(other) - self.val, -self.grad)

    def __mul__(self, other: Dual | Interval | float) -> Dual:
        if isinstance(other, Dual):
            grad = _scale(self.grad, other.val) + _scale(other.grad, self.val)
            return Dual(self.val * other.val, grad)
        o = _as_interval(other)
        return Dual(self.val * o, _scale(self.grad, o))

    __rmul__ = __mul__

    def sqr(self) -> Dual:
        """``x^2``."""
        return Dual(self.val.sqr(), _scale(self.grad, self.val * 2.0))

    def recip(self) -> Dual:
        """``1 / x`` (``d = -x' / x^2``)."""
        inv = self.val.recip()
        return Dual(inv, _scale(self.grad, -(inv.sqr())))

    def __truediv__(self, other: Dual | Interval | float) -> Dual:
        if isinstance(other, Dual):
            return self * other.recip()
        return self * _as_interval(other).recip()

    def sqrt(self) -> Dual:
        """``sqrt(x)`` (``d = x' / (2 sqrt x)``); the value must stay above 0."""
        root = self.val.sqrt()
        return Dual(root, _scale(self.grad, (root * 2.0).recip()))

    def cos(self) -> Dual:
        """``cos(x)`` (``d = -sin(x) x'``)."""
        return Dual(self.val.cos(), _scale(self.grad, -(self.val.sin())))

    def sin(self) -> Dual:
        """``sin(x)`` (``d = cos(x) x'``)."""
        return Dual(self.val.sin(), _scale(self.grad, self.val.cos()))


def _scale(grad: Interval, factor: Interval) -> Interval:
    """``grad * factor`` with ``factor`` broadcast over the gradient's last axis."""
    return grad * Interval(factor.lo[..., None], factor.hi[..., None])


def _outer(a: Interval, b: Interval) -> Interval:
    """``a b^T`` over the last axis: (..., n), (..., n) -> (..., n, n)."""
    return Interval(a.lo[..., :, None], a.hi[..., :, None]) * Interval(b.lo[..., None, :], b.hi[..., None, :])


def _scale2(hess: Interval, factor: Interval) -> Interval:
    return hess * Interval(factor.lo[..., None, None], factor.hi[..., None, None])


@dataclass(frozen=True, eq=False)
class Dual2:
    """A value (shape ``(...)``), its gradient (``(..., n)``) and Hessian (``(..., n, n)``), all :class:`Interval`.

    The second-order analogue of :class:`Dual`: seeded over a box, a formula's Hessian is enclosed at every
    point of the box (``(ab)'' = a b'' + b a'' + a' b'^T + b' a'^T``; for ``phi(a)``:
    ``phi'(a) a'' + phi''(a) a' a'^T``).
    """

    val: Interval
    grad: Interval
    hess: Interval

    @staticmethod
    def seed(box: Interval, n: int | None = None) -> list[Dual2]:
        """The independent variables over ``box`` (bounds (..., n)): gradients ``e_i``, Hessians 0."""
        k = box.lo.shape[-1] if n is None else n
        eye = np.broadcast_to(np.eye(k), (*box.lo.shape[:-1], k, k))
        zero = np.zeros((*box.lo.shape[:-1], k, k))
        return [Dual2(box[..., i], Interval(eye[..., i, :], eye[..., i, :]), Interval(zero, zero)) for i in range(k)]

    def __neg__(self) -> Dual2:
        return Dual2(-self.val, -self.grad, -self.hess)

    def __add__(self, other: Dual2 | Interval | float) -> Dual2:
        if isinstance(other, Dual2):
            return Dual2(self.val + other.val, self.grad + other.grad, self.hess + other.hess)
        return Dual2(self.val + _as_interval(other), self.grad, self.hess)

    __radd__ = __add__

    def __sub__(self, other: Dual2 | Interval | float) -> Dual2:
        if isinstance(other, Dual2):
            return Dual2(self.val - other.val, self.grad - other.grad, self.hess - other.hess)
        return Dual2(self.val - _as_interval(other), self.grad, self.hess)

    def __rsub__(self, other: Interval | float) -> Dual2:
        return Dual2(_as_interval(other) - self.val, -self.grad, -self.hess)

    def __mul__(self, other: Dual2 | Interval | float) -> Dual2:
        if isinstance(other, Dual2):
            cross = _outer(self.grad, other.grad)
            cross_t = Interval(np.swapaxes(cross.lo, -1, -2), np.swapaxes(cross.hi, -1, -2))
            hess = _scale2(other.hess, self.val) + _scale2(self.hess, other.val) + cross + cross_t
            return Dual2(self.val * other.val, _scale(self.grad, other.val) + _scale(other.grad, self.val), hess)
        o = _as_interval(other)
        return Dual2(self.val * o, _scale(self.grad, o), _scale2(self.hess, o))

    __rmul__ = __mul__

    def _apply(self, value: Interval, d1: Interval, d2: Interval) -> Dual2:
        """``phi(self)`` given enclosures of ``phi``, ``phi'`` and ``phi''`` over the value."""
        return Dual2(value, _scale(self.grad, d1), _scale2(self.hess, d1) + _scale2(_outer(self.grad, self.grad), d2))

    def sqr(self) -> Dual2:
        """``x^2``."""
        return self._apply(self.val.sqr(), self.val * 2.0, _as_interval(np.full(self.val.lo.shape, 2.0)))

    def recip(self) -> Dual2:
        """``1 / x`` (``phi' = -1/x^2``, ``phi'' = 2/x^3``)."""
        inv = self.val.recip()
        inv2 = inv.sqr()
        return self._apply(inv, -inv2, inv2 * inv * 2.0)

    def __truediv__(self, other: Dual2 | Interval | float) -> Dual2:
        if isinstance(other, Dual2):
            return self * other.recip()
        return self * _as_interval(other).recip()

    def cos(self) -> Dual2:
        """``cos(x)`` (``phi' = -sin x``, ``phi'' = -cos x``)."""
        c = self.val.cos()
        return self._apply(c, -(self.val.sin()), -c)

    def sin(self) -> Dual2:
        """``sin(x)`` (``phi' = cos x``, ``phi'' = -sin x``)."""
        s = self.val.sin()
        return self._apply(s, self.val.cos(), -s)

    def sqrt(self) -> Dual2:
        """``sqrt(x)`` (``phi' = 1/(2 sqrt x)``, ``phi'' = -1/(4 x sqrt x)``); the value must stay above 0."""
        root = self.val.sqrt()
        d1 = (root * 2.0).recip()
        return self._apply(root, d1, -(d1 * self.val.recip() * 0.5))
