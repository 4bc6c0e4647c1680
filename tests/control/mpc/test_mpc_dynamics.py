"""The symbolic prediction model against the exact unicycle arc and the systems package."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from aeroprim.control.mpc._dynamics import discrete_model, predict, unicycle_rhs
from aeroprim.systems import Unicycle2D


def exact_step(x: np.ndarray, u: np.ndarray, h: float) -> np.ndarray:
    """Closed-form solution of eq. 34 under a constant input (w != 0)."""
    v, w = u
    b = x[2]
    return np.array([x[0] + v / w * (np.sin(b + w * h) - np.sin(b)),
                     x[1] - v / w * (np.cos(b + w * h) - np.cos(b)), b + w * h])


finite = st.floats(-3.0, 3.0)


@given(x=st.tuples(finite, finite, finite), u=st.tuples(st.floats(-0.6, 0.6), st.floats(-0.8, 0.8)))
def test_symbolic_rhs_matches_the_systems_model(x: tuple, u: tuple) -> None:
    got = np.asarray(unicycle_rhs(np.array(x), np.array(u)), dtype=np.float64).ravel()
    np.testing.assert_allclose(got, Unicycle2D().f(x, u), rtol=0, atol=1e-15)


def test_euler_step_is_x_plus_dt_f() -> None:
    x, u = np.array([0.3, -0.2, 0.7]), np.array([0.5, -0.4])
    got = np.asarray(discrete_model(0.2, "euler")(x, u)).ravel()
    np.testing.assert_allclose(got, x + 0.2 * Unicycle2D().f(x, u), rtol=0, atol=1e-15)


@pytest.mark.parametrize("integrator", ["euler", "rk4"])
def test_local_error_order_against_the_exact_arc(integrator: str) -> None:
    x, u = np.array([0.1, 0.2, 0.3]), np.array([0.6, 0.7])
    errs = [np.linalg.norm(np.asarray(discrete_model(h, integrator)(x, u)).ravel() - exact_step(x, u, h))
            for h in (0.2, 0.1)]
    order = np.log2(errs[0] / errs[1])  # local error ~ h^(p+1): 2 for Euler, 5 for RK4
    assert order == pytest.approx(2.0 if integrator == "euler" else 5.0, abs=0.15)


def test_predict_rolls_out_the_model() -> None:
    us = np.tile([0.4, 0.3], (5, 1))
    xs = predict([0.0, 0.0, 0.0], us, 0.2, "rk4")
    assert xs.shape == (6, 3)
    ref = np.zeros(3)
    for _ in range(5):
        ref = exact_step(ref, us[0], 0.2)
    np.testing.assert_allclose(xs[-1], ref, atol=1e-6)
