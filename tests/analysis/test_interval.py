"""Interval arithmetic and interval derivatives: every enclosure holds the real values it encloses."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aeroprim._errors import ValidationError
from aeroprim.analysis._interval import Dual, Dual2, Interval

finite = st.floats(-1e3, 1e3, allow_nan=False)
radius = st.floats(0.0, 10.0)
unit = st.floats(0.0, 1.0)


def _box(c: float, r: float) -> Interval:
    return Interval.of(np.array([c - r]), np.array([c + r]))


@given(finite, radius, finite, radius, unit, unit)
def test_arithmetic_encloses_every_result(a: float, ra: float, b: float, rb: float, u: float, v: float) -> None:
    x, y = _box(a, ra), _box(b, rb)
    xa, yb = a - ra + 2 * ra * u, b - rb + 2 * rb * v  # points of the two intervals
    for got, want in ((x + y, xa + yb), (x - y, xa - yb), (x * y, xa * yb), (x.sqr(), xa * xa),
                      (x.cos(), np.cos(xa)), (x.sin(), np.sin(xa))):
        assert got.contains(want).all()
    if b - rb > 0:
        assert (x / y).contains(xa / yb).all()
        assert y.sqrt().contains(np.sqrt(yb)).all()


def test_rounding_is_outward() -> None:
    third = Interval.of(np.array([1.0])) / 3.0
    assert third.lo[0] < 1.0 / 3.0 < third.hi[0]  # 1/3 is not a float: the bounds straddle it
    with pytest.raises(ValidationError, match="contains 0"):
        _box(0.0, 1.0).recip()


def _f(v: list) -> object:  # type: ignore[type-arg]
    x, y = v
    return (x * y + x.sqr() * 3.0).sqrt() / (y.sqr() + 1.0)


def _f_np(x: float, y: float) -> float:
    return float(np.sqrt(x * y + 3 * x * x) / (y * y + 1))


@settings(max_examples=60)
@given(st.floats(0.5, 3.0), st.floats(0.1, 2.0), st.floats(0.0, 0.2), unit, unit)
def test_dual_and_dual2_enclose_the_gradient_and_hessian_over_a_box(x: float, y: float, r: float, u: float,
                                                                     v: float) -> None:
    box = Interval.of(np.array([[x - r, y - r]]), np.array([[x + r, y + r]]))
    px, py = x - r + 2 * r * u, y - r + 2 * r * v
    g = _f(Dual.seed(box)).grad  # type: ignore[attr-defined]
    h2 = _f(Dual2.seed(box))
    eps = 1e-6
    fd = np.array([(_f_np(px + eps, py) - _f_np(px - eps, py)) / (2 * eps),
                   (_f_np(px, py + eps) - _f_np(px, py - eps)) / (2 * eps)])
    tol = 1e-6
    assert np.all(g.lo[0] - tol <= fd) and np.all(fd <= g.hi[0] + tol)
    assert np.all(h2.grad.lo[0] - tol <= fd) and np.all(fd <= h2.grad.hi[0] + tol)  # type: ignore[attr-defined]
    e2 = 1e-4
    hxx = (_f_np(px + e2, py) - 2 * _f_np(px, py) + _f_np(px - e2, py)) / e2**2
    hxy = (_f_np(px + e2, py + e2) - _f_np(px + e2, py - e2) - _f_np(px - e2, py + e2)
           + _f_np(px - e2, py - e2)) / (4 * e2**2)
    hess = h2.hess  # type: ignore[attr-defined]
    assert hess.lo[0, 0, 0] - 1e-3 <= hxx <= hess.hi[0, 0, 0] + 1e-3
    assert hess.lo[0, 0, 1] - 1e-3 <= hxy <= hess.hi[0, 0, 1] + 1e-3


def test_a_point_dual_is_the_derivative_to_rounding() -> None:
    box = Interval.of(np.array([[1.3, 0.7]]))
    g = _f(Dual.seed(box)).grad  # type: ignore[attr-defined]
    assert float(np.max(g.hi - g.lo)) < 1e-13


@given(st.floats(-700.0, 700.0), st.floats(0.0, 5.0), unit)
def test_exp_encloses_every_result(a: float, r: float, u: float) -> None:
    x = _box(a, r)
    assert x.exp().contains(np.exp(a - r + 2 * r * u)).all()
    third = Interval.of(np.array([1.0])) / 3.0
    assert third.exp().lo[0] < float(np.exp(1.0 / 3.0)) < third.exp().hi[0]


@settings(max_examples=40)
@given(st.integers(0, 10_000), st.floats(0.0, 1.0))
def test_a_product_with_a_point_matrix_encloses_every_product(seed: int, r: float) -> None:
    rng = np.random.default_rng(seed)
    mid, w = rng.normal(size=(3, 7)) * 100.0, rng.normal(size=(7, 2))
    x = Interval.of(mid - r, mid + r)
    points = mid + r * rng.uniform(-1.0, 1.0, size=(50, 3, 7))
    got = x.matmul(w)
    assert all(got.contains(p @ w).all() for p in points)
    assert got.subset(got.hull(x.matmul(w))).all() and x.subset(x.hull(_box(0.0, 1.0))).all()
