"""The arithmetic of one PI^2 update against its definition (eqs. 19-23) and its invariants."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from aeroprim.learning._pi2 import control_costs, cost_to_go, pi2_update, probabilities, time_weights

costs = arrays(np.float64, st.tuples(st.integers(2, 8), st.integers(1, 6)),
               elements=st.floats(-1e300, 1e300, allow_nan=False, allow_infinity=False))


@given(costs, st.floats(0.1, 50.0))
def test_probabilities_sum_to_one_at_every_step(s: np.ndarray, h: float) -> None:
    p = probabilities(s, h)
    assert np.all(np.isfinite(p))
    assert np.all(p >= 0)
    np.testing.assert_allclose(p.sum(axis=0), 1.0, rtol=0, atol=1e-12)


@given(costs)
def test_lowest_cost_has_highest_probability(s: np.ndarray) -> None:
    p = probabilities(s)
    best = np.argmin(s, axis=0)
    assert np.all(p[best, np.arange(s.shape[1])] == p.max(axis=0))


def test_equal_costs_give_uniform_probabilities() -> None:
    p = probabilities(np.full((5, 3), 7.0))
    np.testing.assert_array_equal(p, np.full((5, 3), 0.2))


def test_probabilities_match_the_reference_formula() -> None:
    s = np.array([[1.0, 4.0], [2.0, 2.0], [3.0, 0.0]])
    h = 10.0
    e = np.exp(-h * (s - s.min(0)) / (s.max(0) - s.min(0)))
    np.testing.assert_allclose(probabilities(s, h), e / e.sum(0), rtol=1e-14)


def test_non_finite_costs_get_probability_zero() -> None:
    s = np.array([[1.0, np.inf], [np.nan, 2.0], [3.0, 5.0]])
    p = probabilities(s)
    assert p[1, 0] == 0.0 and p[0, 1] == 0.0
    np.testing.assert_allclose(p.sum(axis=0), 1.0)
    assert np.all(probabilities(np.full((3, 2), np.inf)) == 0.0)


def test_cost_to_go_sums_the_future() -> None:
    running = np.array([[1.0, 2.0, 3.0]])
    control = np.array([[10.0, 20.0, 30.0]])
    s = cost_to_go(running, np.array([100.0]), control)
    # S_i = terminal + sum_{j>=i} q_j + sum_{j>i} control_j  (eq. 19)
    np.testing.assert_array_equal(s, [[100 + 6 + 50, 100 + 5 + 30, 100 + 3]])


def _naive_update(eps: np.ndarray, p: np.ndarray, g: np.ndarray, psi: np.ndarray) -> np.ndarray:
    """Eqs. 20, 22, 23 written out with explicit projection matrices."""
    k, d, b = eps.shape
    n = g.shape[0]
    out = np.zeros((d, b))
    for dim in range(d):
        per_step = np.zeros((n, b))
        for i in range(n):
            m = np.outer(g[i], g[i]) / (g[i] @ g[i])
            per_step[i] = sum(p[kk, i] * m @ eps[kk, dim] for kk in range(k))
        w = (n - np.arange(n))[:, None] * psi
        out[dim] = (w * per_step).sum(0) / w.sum(0)
    return out


def test_update_matches_the_written_out_equations() -> None:
    rng = np.random.default_rng(3)
    k, d, b, n = 4, 2, 5, 12
    eps = rng.normal(size=(k, d, b))
    p = probabilities(rng.normal(size=(k, n)))
    g = rng.uniform(0.1, 1.0, size=(n, b))
    psi = rng.uniform(0.0, 1.0, size=(n, b))
    got = pi2_update(eps, p, g, time_weights(psi))
    # g^T g carries a 1e-10 relative floor (as the reference code), hence rtol 1e-7
    np.testing.assert_allclose(got, _naive_update(eps, p, g, psi), rtol=1e-7, atol=1e-12)


def test_update_of_zero_noise_is_zero() -> None:
    g = np.ones((6, 3))
    assert np.all(pi2_update(np.zeros((4, 2, 3)), np.full((4, 6), 0.25), g, time_weights(g)) == 0.0)


def test_time_weights_are_normalized_and_favour_early_steps() -> None:
    w = time_weights(np.ones((5, 2)))
    np.testing.assert_allclose(w.sum(0), 1.0)
    np.testing.assert_allclose(w[:, 0], np.array([5, 4, 3, 2, 1]) / 15)


def test_control_cost_is_quadratic_in_projected_parameters() -> None:
    rng = np.random.default_rng(0)
    theta = rng.normal(size=(2, 3))
    eps = rng.normal(size=(1, 2, 3))
    g = rng.uniform(0.1, 1.0, size=(4, 3))
    dt = np.full(4, 0.1)
    got = control_costs(theta, eps, g, 2.0, dt)
    want = np.zeros(4)
    for i in range(4):
        m = np.outer(g[i], g[i]) / (g[i] @ g[i])
        v = theta + (m @ eps[0].T).T
        want[i] = 0.5 * 2.0 * np.sum(v * v) * 0.1
    np.testing.assert_allclose(got[0], want, rtol=1e-9)
    assert np.all(control_costs(theta, eps, g, 0.0, dt) == 0.0)


@pytest.mark.parametrize("scale", [1.0, 1e-200, 1e200])
def test_probabilities_do_not_depend_on_cost_scale(scale: float) -> None:
    s = np.array([[1.0, 3.0], [2.0, 1.0], [0.5, 2.0]])
    np.testing.assert_allclose(probabilities(s * scale), probabilities(s), rtol=1e-12)
