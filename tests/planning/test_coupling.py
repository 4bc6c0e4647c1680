"""DMP obstacle coupling terms (Park 2008, Hoffmann 2009): analytic properties and their effect on a rollout."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from aeroprim.planning._coupling import PotentialCoupling, SteeringCoupling, rollout_coupled
from aeroprim.primitives import DMP, DMPParams

vec = st.tuples(st.floats(-3, 3), st.floats(-3, 3))


def _straight() -> DMP:
    p = DMPParams(n_basis=10)
    return DMP(weights=np.zeros((2, 10)), start=np.zeros(2), goal=np.array([2.0, 0.0]), duration=2.0, params=p)


@given(vec, vec)
def test_steering_does_no_work(y: tuple[float, float], v: tuple[float, float]) -> None:
    c = SteeringCoupling(np.array([[0.5, 0.2], [-1.0, 1.0]]))(np.array([y]), np.array([v]))
    assert abs(float(c[0] @ np.array(v))) <= 1e-9 * (1 + float(np.abs(c).max()) * float(np.abs(v).max()))


@given(vec, vec)
def test_potential_vanishes_moving_away_and_matches_its_gradient(y: tuple[float, float],
                                                                 v: tuple[float, float]) -> None:
    o = np.array([[0.3, -0.4]])
    term = PotentialCoupling(o, lam=1.0, beta=2.0)
    yy, vv = np.array([y]), np.array([v])
    x = yy[0] - o[0]
    if np.linalg.norm(x) < 0.2 or np.linalg.norm(vv) < 1e-3:
        return
    c = term(yy, vv)[0]
    if float(x @ vv[0]) >= 0:
        np.testing.assert_array_equal(c, 0.0)
        return

    def u(p: np.ndarray) -> float:
        d = p - o[0]
        cos = float(d @ vv[0]) / (np.linalg.norm(vv[0]) * np.linalg.norm(d))
        return (-cos) ** 2 * float(np.linalg.norm(vv[0])) / float(np.linalg.norm(d)) if cos < 0 else 0.0

    eps = 1e-6
    grad = np.array([(u(yy[0] + eps * e) - u(yy[0] - eps * e)) / (2 * eps) for e in np.eye(2)])
    np.testing.assert_allclose(c, -grad, rtol=1e-4, atol=1e-6)


def test_zero_gain_equals_the_exact_rollout() -> None:
    dmp = _straight().with_(weights=np.random.default_rng(0).normal(0, 50, (2, 10)))
    exact = dmp.rollout(0.01)
    flat = rollout_coupled(dmp, SteeringCoupling(np.array([[1.0, 0.0]]), gamma=0.0), dt=0.01, substeps=10)
    np.testing.assert_allclose(flat.y[0], exact.y, atol=1e-6)
    np.testing.assert_allclose(flat.yd[0], exact.yd, atol=1e-5)


@pytest.mark.parametrize("term", [SteeringCoupling(np.array([[1.0, 0.02]])),
                                  PotentialCoupling(np.array([[1.0, 0.02]]), lam=5.0)])
def test_an_obstacle_on_the_line_is_passed_at_a_distance(term: object) -> None:
    dmp = _straight()
    straight = dmp.rollout(0.01)
    coupled = rollout_coupled(dmp, term, dt=0.01)  # type: ignore[arg-type]
    d_straight = float(np.min(np.linalg.norm(straight.y - [1.0, 0.02], axis=1)))
    d_coupled = float(np.min(np.linalg.norm(coupled.y[0] - [1.0, 0.02], axis=1)))
    assert d_straight < 0.03 < 0.1 < d_coupled
    assert float(np.linalg.norm(coupled.y[0, -1] - [2.0, 0.0])) < 0.05  # it still converges to the goal


def test_batched_starts_equal_single_rollouts() -> None:
    dmp = _straight()
    term = SteeringCoupling(np.array([[1.0, 0.3]]), gamma=300.0, beta=20 / math.pi)
    starts = np.array([[0.0, 0.0], [0.0, -0.2], [0.1, 0.1]])
    both = rollout_coupled(dmp, term, starts=starts)
    for i, s0 in enumerate(starts):
        one = rollout_coupled(dmp, term, starts=s0)
        np.testing.assert_allclose(both.y[i], one.y[0], atol=1e-12)
