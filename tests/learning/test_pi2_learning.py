"""PI^2 end to end: the via-point task, robustness to degenerate costs, determinism, reuse, executors."""

from __future__ import annotations

import json
import logging
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

from aeroprim._errors import ShapeError, ValidationError
from aeroprim.learning import (
    CostTerms,
    Eq47Cost,
    LinearRoller,
    PI2Settings,
    Trajectories,
    ViaPointCost,
    learn,
)
from aeroprim.primitives import DMP, DMPParams, fit_dmp, rollout_batch


@pytest.fixture(scope="module")
def minjerk() -> DMP:
    """A 1-D minimum-jerk movement from 0 to 1 in 1 s, 10 basis functions."""
    t = np.linspace(0.0, 1.0, 101)
    y = 10 * t**3 - 15 * t**4 + 6 * t**5
    return fit_dmp(t, y, params=DMPParams(n_basis=10)).dmp


VIA = ViaPointCost(point=(0.5,), time=0.3, acceleration=1e-4)  # the demonstration passes 0.163 at 0.3 s


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_via_point_error_falls_by_orders_of_magnitude(minjerk: DMP, seed: int) -> None:
    res = learn(minjerk, VIA, PI2Settings(n_updates=100, noise_std=100.0), rng=seed)
    roller = LinearRoller.build(minjerk, 0.01)
    before = VIA.errors(roller.roll(minjerk.weights[None]))[0]
    after = VIA.errors(roller.roll(res.dmp.weights[None]))[0]
    assert before > 0.3
    assert after < before / 100
    assert res.final_cost < res.initial_cost / 1e3


def test_same_seed_gives_identical_weights(minjerk: DMP) -> None:
    s = PI2Settings(n_updates=20, noise_std=50.0)
    a, b = learn(minjerk, VIA, s, rng=7), learn(minjerk, VIA, s, rng=7)
    np.testing.assert_array_equal(a.weights, b.weights)
    np.testing.assert_array_equal(a.curve, b.curve)
    c = learn(minjerk, VIA, s, rng=8)
    assert not np.array_equal(a.dmp.weights, c.dmp.weights)


def test_zero_noise_leaves_the_weights_unchanged(minjerk: DMP) -> None:
    res = learn(minjerk, VIA, PI2Settings(n_updates=5, noise_std=0.0), rng=0)
    np.testing.assert_array_equal(res.dmp.weights, minjerk.weights)
    # every entry is the cost of the same weights; on some CPUs (seen on an AMD EPYC) one entry differs in the last
    # bit because BLAS picks its kernel by shape and CPU: equal to rounding
    np.testing.assert_allclose(res.curve, res.curve[0], rtol=4 * np.finfo(float).eps, atol=0)


def test_equal_costs_do_not_move_the_mean_beyond_the_noise(minjerk: DMP) -> None:
    """All costs equal: uniform probabilities, the update is the mean projected noise, never NaN."""
    res = learn(minjerk, lambda traj: np.zeros(traj.n_rollouts), PI2Settings(n_updates=10, noise_std=1.0), rng=0)
    assert np.all(np.isfinite(res.weights)) and np.all(res.curve == 0.0)
    assert np.abs(res.dmp.weights - minjerk.weights).max() < 10.0


def test_huge_costs_stay_finite(minjerk: DMP) -> None:
    def huge(traj: Trajectories) -> CostTerms:
        err = VIA.errors(traj)
        running = np.full(traj.y.shape[:2], 1e300 / traj.y.shape[1]) * (1.0 + err[:, None])
        return CostTerms(running=running, terminal=np.full(traj.n_rollouts, 1e300))

    res = learn(minjerk, huge, PI2Settings(n_updates=30, noise_std=100.0), rng=0)
    assert np.all(np.isfinite(res.weights)) and np.all(np.isfinite(res.curve))
    assert np.all(np.isfinite(res.rollout_costs))
    roller = LinearRoller.build(minjerk, 0.01)
    assert VIA.errors(roller.roll(res.dmp.weights[None]))[0] < 0.5 * VIA.errors(roller.roll(minjerk.weights[None]))[0]


def test_diverging_rollouts_get_no_weight(minjerk: DMP, caplog: pytest.LogCaptureFixture) -> None:
    """Rollouts that overshoot become NaN/inf (a diverged simulation): probability 0, learning goes on."""
    def fragile(traj: Trajectories) -> CostTerms:
        terms = VIA(traj)
        bad = traj.y.max(axis=(1, 2)) > 1.05
        running = np.where(bad[:, None], np.nan, terms.running)
        return CostTerms(running=running, terminal=np.where(bad, np.inf, terms.terminal))

    with caplog.at_level(logging.WARNING, logger="aeroprim.learning._learn"):
        res = learn(minjerk, fragile, PI2Settings(n_updates=40, noise_std=300.0), rng=1)
    assert res.n_failed.sum() > 0 and "non-finite" in caplog.text
    assert np.all(np.isfinite(res.weights)) and np.all(np.isfinite(res.curve))
    assert res.final_cost < res.initial_cost


def test_all_rollouts_diverging_skips_the_update(minjerk: DMP, caplog: pytest.LogCaptureFixture) -> None:
    with caplog.at_level(logging.WARNING, logger="aeroprim.learning._learn"):
        res = learn(minjerk, lambda traj: np.full(traj.n_rollouts, np.nan), PI2Settings(n_updates=3), rng=0)
    assert res.skipped.all() and "skipped" in caplog.text
    np.testing.assert_array_equal(res.dmp.weights, minjerk.weights)
    assert json.dumps(res.history(), allow_nan=False)


def test_reuse_carries_the_best_rollouts(minjerk: DMP) -> None:
    """With the identity closed loop the rollouts' costs are deterministic: the reused are re-evaluated."""
    s = PI2Settings(n_updates=4, n_rollouts=6, n_reuse=2, noise_std=50.0, control_weight=0.0)
    res = learn(minjerk, VIA, s, rng=0)
    assert not res.reused[0].any()
    assert np.all(res.reused[1:, -2:]) and not res.reused[1:, :-2].any()
    for u in range(1, 4):
        np.testing.assert_allclose(res.rollout_costs[u, -2:], np.sort(res.rollout_costs[u - 1])[:2], rtol=1e-12)


def test_executor_and_closed_loop_give_the_same_result(minjerk: DMP) -> None:
    s = PI2Settings(n_updates=8, noise_std=50.0)

    def lag(traj: Trajectories) -> Trajectories:  # the vehicle follows the reference with a delay of 5 steps
        y = np.concatenate([np.repeat(traj.y[:, :1], 5, axis=1), traj.y[:, :-5]], axis=1)
        return Trajectories(t=traj.t, y=y, yd=None, ydd=None, goal=traj.goal)

    plain = learn(minjerk, VIA.errors, s, rng=3, closed_loop=lag)
    with ThreadPoolExecutor(max_workers=2) as ex:
        pooled = learn(minjerk, VIA.errors, s, rng=3, closed_loop=lag, executor=ex, chunks=3)
    np.testing.assert_array_equal(plain.weights, pooled.weights)
    direct = learn(minjerk, VIA.errors, s, rng=3)
    assert not np.array_equal(plain.weights, direct.weights)  # the closed loop changed what was learned


def test_closed_loop_on_another_grid_is_refused(minjerk: DMP) -> None:
    with pytest.raises(ShapeError, match="closed_loop"):
        learn(minjerk, VIA, PI2Settings(n_updates=1), rng=0,
              closed_loop=lambda traj: Trajectories(t=traj.t[:5], y=traj.y[:, :5], yd=None, ydd=None, goal=traj.goal))


def test_eq47_learning_lowers_the_cost_of_a_2d_primitive() -> None:
    t = np.linspace(0.0, 4.0, 201)
    y = np.c_[1.5 * (1 - np.cos(np.pi * t / 4)) / 2, 1.5 * np.sin(np.pi * t / 8) ** 2 + 0.3 * np.sin(np.pi * t / 4)]
    dmp = fit_dmp(t, y, params=DMPParams(n_basis=10)).dmp
    res = learn(dmp, Eq47Cost(), PI2Settings(n_updates=30, dt=0.02), rng=0)
    assert res.final_cost < 0.9 * res.initial_cost
    hist = res.history()
    assert hist["seed"] == 0 and len(hist["costs"]) == 30 and len(hist["noise"]) == 30
    assert hist["settings"]["n_rollouts"] == 10 and hist["cost"] == "Eq47Cost"
    json.dumps(hist, allow_nan=False)


@pytest.mark.parametrize("formulation", ["ijspeert2013", "perk2022"])
def test_roller_matches_rollout_batch(formulation: str) -> None:
    t = np.linspace(0.0, 2.0, 201)
    y = np.c_[np.sin(t), t**2]
    dmp = fit_dmp(t, y, params=DMPParams(n_basis=8, formulation=formulation)).dmp  # type: ignore[arg-type]
    w = dmp.weights[None] + np.random.default_rng(0).normal(size=(3, 2, 8)) * 5
    a, b = LinearRoller.build(dmp, 0.01).roll(w), rollout_batch(dmp, weights=w, dt=0.01)
    assert b.yd is not None and b.ydd is not None
    np.testing.assert_allclose(a.y, b.y, atol=1e-12)
    np.testing.assert_allclose(a.yd, b.yd, atol=1e-12)
    np.testing.assert_allclose(a.ydd, b.ydd, atol=1e-10 * np.abs(b.ydd).max())


def test_bad_arguments_are_named(minjerk: DMP) -> None:
    with pytest.raises(ValidationError, match="n_reuse"):
        PI2Settings(n_rollouts=5, n_reuse=5)
    with pytest.raises(ShapeError, match="noise_std"):
        learn(minjerk, VIA, PI2Settings(n_updates=1, noise_std=(1.0, 2.0)), rng=0)
    with pytest.raises(ValidationError, match="settings"):
        learn(minjerk, VIA, settings={"n_updates": 3}, rng=0)  # type: ignore[arg-type]
    with pytest.raises(ShapeError, match="running"):
        learn(minjerk, lambda traj: np.zeros((2, 2)), PI2Settings(n_updates=1), rng=0)


def test_projected_roll_matches_roll_and_projection(minjerk: DMP) -> None:
    roller = LinearRoller.build(minjerk.with_(goal=np.array([2.0])), 0.01)  # spatial scale 2
    w = minjerk.weights[None] + np.random.default_rng(1).normal(size=(4, 1, 10)) * 30
    traj, gw = roller.roll_projected(w)
    plain = roller.roll(w)
    assert plain.yd is not None and traj.yd is not None
    np.testing.assert_allclose(traj.y, plain.y, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(traj.yd, plain.yd, rtol=1e-12, atol=1e-10)
    want = np.einsum("kdb,nb->kdn", w, roller.features)
    np.testing.assert_allclose(gw, want, rtol=1e-12, atol=1e-13 * np.abs(want).max())  # sums that cancel: atol
