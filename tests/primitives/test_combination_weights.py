"""Offline optimization of the combination weights: recovers known alphas, stays on the simplex, refuses."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from aeroprim._errors import IncompatibleError, ShapeError, SolverError, ValidationError
from aeroprim.primitives import (
    DMP,
    DMPParams,
    Rollout,
    combine_parallel,
    optimize_alpha,
    terminal_cost,
    waypoint_cost,
)

P = DMPParams(n_basis=10)


def _dmps(n: int, seed: int = 0, duration: float = 1.0) -> list[DMP]:
    """n primitives from a shared start to different goals, with different shapes."""
    rng = np.random.default_rng(seed)
    start = np.array([0.1, -0.2])
    return [DMP(weights=rng.normal(scale=60.0, size=(2, 10)), start=start, goal=rng.uniform(-2, 2, size=2),
                duration=duration, params=P) for _ in range(n)]


def _simplex(n: int) -> st.SearchStrategy[np.ndarray]:
    return st.lists(st.floats(0.05, 1.0), min_size=n, max_size=n).map(lambda v: np.asarray(v) / np.sum(v))


@given(alpha=_simplex(3), seed=st.integers(0, 1000))
def test_combined_rollout_is_the_weighted_sum_of_three(alpha: np.ndarray, seed: int) -> None:
    """The objective's landscape: for a shared start the combined rollout is linear in alpha (eq. 25)."""
    dmps = _dmps(3, seed)
    comb = combine_parallel(dmps, alpha)
    np.testing.assert_allclose(comb.goal, sum(a * d.goal for a, d in zip(alpha, dmps, strict=True)), atol=1e-14)
    ro = comb.rollout(0.01)
    parts = [d.rollout(0.01) for d in dmps]
    for field in ("y", "yd", "ydd"):
        expected = sum(a * getattr(p, field) for a, p in zip(alpha, parts, strict=True))
        np.testing.assert_allclose(getattr(ro, field), expected, rtol=1e-9, atol=1e-9 * np.abs(expected).max())


@given(alpha_true=_simplex(3), seed=st.integers(0, 200))
def test_terminal_cost_recovers_the_alpha_that_made_the_target(alpha_true: np.ndarray, seed: int) -> None:
    dmps = _dmps(3, seed)
    # in 2D, three affinely independent end points make the weights unique
    ends = np.array([d.rollout(0.01).y[-1] for d in dmps])
    if abs(np.linalg.det(np.column_stack([ends[1] - ends[0], ends[2] - ends[0]]))) < 0.2:
        return
    target = combine_parallel(dmps, alpha_true).rollout(0.01).y[-1]
    res = optimize_alpha(dmps, terminal_cost(target))
    np.testing.assert_allclose(res.alpha, alpha_true, atol=1e-4)
    assert res.cost < 1e-8 and res.cost <= res.initial_cost
    assert np.isclose(res.alpha.sum(), 1.0, atol=1e-12) and np.all(res.alpha > 0)
    np.testing.assert_allclose(res.rollout.y[-1], target, atol=1e-4)
    assert res.history[0] == pytest.approx(res.initial_cost) and res.n_evaluations >= res.history.size


def test_waypoint_cost_finds_the_combination_through_a_point() -> None:
    dmps = _dmps(2, seed=3)
    alpha_true = np.array([0.3, 0.7])
    ro = combine_parallel(dmps, alpha_true).rollout(0.01)
    point = ro.y[40]  # at t = 0.4 s
    res = optimize_alpha(dmps, waypoint_cost(0.4, point))
    np.testing.assert_allclose(res.alpha, alpha_true, atol=1e-5)
    with pytest.raises(ValidationError, match="after the end"):
        waypoint_cost(5.0, point)(ro)


def test_optimum_on_the_boundary_stays_on_the_simplex() -> None:
    dmps = _dmps(2, seed=4)
    beyond = dmps[0].rollout(0.01).y[-1] + 2.0 * (dmps[0].goal - dmps[1].goal)
    res = optimize_alpha(dmps, terminal_cost(beyond), min_alpha=1e-3)
    np.testing.assert_allclose(res.alpha, [1 - 1e-3, 1e-3], atol=1e-9)
    assert res.cost < res.initial_cost


def test_custom_cost_of_the_whole_rollout() -> None:
    """Any cost of the rollout: here the peak speed, which the slower-shaped primitive minimizes."""
    dmps = _dmps(2, seed=5)
    speeds = [np.max(np.linalg.norm(d.rollout(0.01).yd, axis=1)) for d in dmps]

    def peak_speed(ro: Rollout) -> float:
        assert ro.yd is not None
        return float(np.max(np.linalg.norm(ro.yd, axis=1)))

    res = optimize_alpha(dmps, peak_speed, min_alpha=1e-4)
    assert res.cost <= min(speeds) + 1e-6 and res.cost <= res.initial_cost


def test_different_durations_are_combined_when_a_duration_is_given() -> None:
    a, b = _dmps(1, seed=6)[0], _dmps(1, seed=7, duration=1.5)[0]
    with pytest.raises(IncompatibleError, match="duration"):
        optimize_alpha([a, b], terminal_cost([0.0, 0.0]))
    res = optimize_alpha([a, b], terminal_cost([0.0, 0.0]), duration="max")
    assert res.dmp.duration == 1.5 and res.cost <= res.initial_cost


def test_refusals() -> None:
    dmps = _dmps(2)
    with pytest.raises(ShapeError, match="at least two"):
        optimize_alpha(dmps[:1], terminal_cost([0.0, 0.0]))
    with pytest.raises(ValidationError, match="sum to 1"):
        optimize_alpha(dmps, terminal_cost([0.0, 0.0]), alpha0=[0.5, 0.6])
    with pytest.raises(ShapeError, match="2 weights"):
        optimize_alpha(dmps, terminal_cost([0.0, 0.0]), alpha0=[0.2, 0.3, 0.5])
    with pytest.raises(ValidationError, match="min_alpha"):
        optimize_alpha(dmps, terminal_cost([0.0, 0.0]), min_alpha=0.5)
    with pytest.raises(ValidationError, match="callable"):
        optimize_alpha(dmps, 3.0)  # type: ignore[arg-type]
    with pytest.raises(SolverError, match="not finite"):
        optimize_alpha(dmps, lambda ro: float("nan"))
