"""QuadrotorCost: jerk effort, thrust/tilt penalties and the goal; learn() with it improves a quadrotor primitive."""

from __future__ import annotations

import numpy as np
import pytest

from aeroprim.learning import PI2Settings, QuadrotorCost, learn
from aeroprim.sim import maneuver_feasibility, minsnap_primitives
from aeroprim.systems import Trajectories


@pytest.fixture(scope="module")
def dmp() -> object:
    return minsnap_primitives(np.array([0.0, 0.0, 1.0, 0.0]), np.array([[1.2, 0.8, 1.8, 0.3]]), n_basis=30,
                              duration=3.0)[0].dmp


def _traj(y: np.ndarray, dt: float) -> Trajectories:
    yd = np.gradient(y, dt, axis=1)
    return Trajectories(t=np.arange(y.shape[1]) * dt, y=y, yd=yd, ydd=np.gradient(yd, dt, axis=1))


def test_limits_are_penalized_only_beyond_the_vehicles(dmp: object) -> None:
    cost = QuadrotorCost.for_primitive(dmp)
    no_limits = QuadrotorCost.for_primitive(dmp, limit_weight=0.0)
    t = np.arange(301) * 0.01
    g = np.asarray(dmp.goal)  # type: ignore[attr-defined]
    gentle = np.asarray(dmp.start) + (g - np.asarray(dmp.start)) * (1 - np.cos(np.pi * t / 3.0))[:, None] / 2  # type: ignore[attr-defined]
    violent = gentle.copy()
    violent[:, 0] += 0.3 * np.sin(2 * np.pi * 3.0 * t)  # 3 Hz, 0.3 m: ~107 m/s^2, far beyond 45 deg of tilt
    batch = _traj(np.stack([gentle, violent]), 0.01)
    c, c0 = cost(batch), no_limits(batch)
    np.testing.assert_allclose(c.running[0], c0.running[0])  # within the limits: no penalty
    penalty = c.running[1] - c0.running[1]
    assert np.all(penalty >= 0) and penalty.sum() > 1e3  # beyond the limits: penalized
    assert c.terminal[0] < 0.01  # ends at the goal, at rest (finite-difference velocity)


def test_learning_with_it_lowers_the_cost_and_stays_feasible(dmp: object) -> None:
    settings = PI2Settings(noise_relative_to="velocity", noise_fraction=0.05)  # as `aeroprim learn`
    res = learn(dmp, QuadrotorCost.for_primitive(dmp), settings, rng=0)  # type: ignore[arg-type]
    assert res.final_cost < 0.95 * res.initial_cost
    assert maneuver_feasibility(res.dmp).feasible


def _noisy_weights(dmp: object, k: int = 3) -> np.ndarray:
    w = np.asarray(dmp.weights)  # type: ignore[attr-defined]
    rng = np.random.default_rng(5)
    return w[None] + 0.05 * np.abs(w).max(axis=1)[None, :, None] * rng.standard_normal((k, *w.shape))


def test_the_rollouts_carry_jerk_and_snap_in_closed_form(dmp: object) -> None:
    from aeroprim.learning import LinearRoller
    from aeroprim.primitives import rollout_flat

    w = _noisy_weights(dmp)
    traj = LinearRoller.build(dmp, 0.01, higher=True).roll(w)  # type: ignore[arg-type]
    assert traj.yddd is not None and traj.ydddd is not None
    assert LinearRoller.build(dmp, 0.01).roll(w).yddd is None  # type: ignore[arg-type]  # only when asked
    for k in range(w.shape[0]):
        exact = rollout_flat(dmp.with_(weights=w[k]), 0.01)  # type: ignore[attr-defined]
        for got, ref in ((traj.yddd[k], exact.yddd), (traj.ydddd[k], exact.ydddd), (traj.ydd[k], exact.ydd)):
            np.testing.assert_allclose(got, ref, rtol=0, atol=1e-9 * np.abs(ref).max())


@pytest.mark.parametrize("order", [3, 4])
def test_closed_form_jerk_and_snap_agree_with_central_differences_to_their_truncation_error(dmp: object,
                                                                                            order: int) -> None:
    from aeroprim.learning import LinearRoller

    w = _noisy_weights(dmp, 2)
    worst = []
    for dt in (0.01, 0.005):
        traj = LinearRoller.build(dmp, dt, higher=True).roll(w)  # type: ignore[arg-type]
        low = np.asarray(traj.ydd if order == 3 else traj.yddd)
        exact = np.asarray(traj.yddd if order == 3 else traj.ydddd)
        central = (low[:, 2:] - low[:, :-2]) / (2 * dt)
        err = np.abs(central - exact[:, 1:-1])
        # truncation error of the central difference: dt^2 / 6 max |d/dt exact''|, the third derivative of
        # ``exact`` bounded by differences of the exact values (a factor 2 for that estimate's own error)
        third = np.diff(exact, n=2, axis=1) / dt**2
        third = np.diff(third, axis=1) / dt
        bound = 2.0 * dt**2 / 6.0 * np.abs(third).max() + 1e-9 * np.abs(exact).max()
        assert err.max() <= bound, (dt, err.max(), bound)
        worst.append(err.max())
    assert 3.0 < worst[0] / worst[1] < 5.0  # second order: halving the step quarters the error


def test_learn_hands_the_cost_the_closed_form_jerk(dmp: object) -> None:
    seen = []

    class Spy:
        higher_derivatives = True
        control_weight = 0.0

        def __call__(self, traj: Trajectories) -> np.ndarray:
            seen.append(traj.yddd is not None and traj.ydddd is not None)
            return np.zeros(traj.y.shape[:2])

    learn(dmp, Spy(), PI2Settings(n_updates=1, n_rollouts=3, n_reuse=0), rng=0)  # type: ignore[arg-type]
    assert seen and all(seen)
    cost = QuadrotorCost.for_primitive(dmp)
    from aeroprim.learning import LinearRoller

    w = _noisy_weights(dmp)
    closed = LinearRoller.build(dmp, 0.01, higher=True).roll(w)  # type: ignore[arg-type]
    differenced = LinearRoller.build(dmp, 0.01).roll(w)  # type: ignore[arg-type]
    a, b = cost(closed).total(), cost(differenced).total()
    assert not np.array_equal(a, b)  # the closed form is what is used
    np.testing.assert_allclose(a, b, rtol=2e-2)  # and the differences were close to it (ends one-sided)


def test_without_a_flown_weight_nothing_is_flown_and_the_cost_is_unchanged(dmp: object, monkeypatch) -> None:
    import aeroprim.sim

    def refuse(*a: object, **k: object) -> None:
        raise AssertionError("flown with flown_weight=0")

    monkeypatch.setattr(aeroprim.sim, "flown_errors", refuse)
    from aeroprim.learning import LinearRoller

    traj = LinearRoller.build(dmp, 0.01, higher=True).roll(_noisy_weights(dmp))  # type: ignore[arg-type]
    default, zero = QuadrotorCost.for_primitive(dmp), QuadrotorCost.for_primitive(dmp, flown_weight=0.0)
    assert default.flown_weight == 0.0
    for x, y in ((default(traj).running, zero(traj).running), (default(traj).terminal, zero(traj).terminal)):
        np.testing.assert_array_equal(x, y)
    s = PI2Settings(n_updates=2, n_rollouts=4, n_reuse=1, noise_relative_to="velocity")
    np.testing.assert_array_equal(learn(dmp, default, s, rng=1).weights, learn(dmp, zero, s, rng=1).weights)  # type: ignore[arg-type]


def test_the_flown_term_is_the_squared_tracking_error_of_the_rollouts_in_rotorpy(dmp: object) -> None:
    from aeroprim.learning import LinearRoller
    from aeroprim.sim import PrimitiveTrajectory, flown_errors, fly

    traj = LinearRoller.build(dmp, 0.01, higher=True).roll(np.asarray(dmp.weights)[None])  # type: ignore[attr-defined]
    err = flown_errors(traj)
    # the rollout flown from its grid is the primitive flown by its adapter over [0, tau]
    tau = float(dmp.duration)  # type: ignore[attr-defined]
    ref = fly(PrimitiveTrajectory(dmp, 0.01), t_final=tau + 0.01, maneuver_end=tau)  # type: ignore[arg-type]
    m = min(ref.t.size, err.shape[1])
    np.testing.assert_allclose(err[0, :m], ref.error[:m], atol=1e-6)
    assert 0.0 < err.max() < 0.1
    with_term = QuadrotorCost.for_primitive(dmp, flown_weight=3.0)
    without = QuadrotorCost.for_primitive(dmp)
    full, base = with_term(traj).running, without(traj).running
    np.testing.assert_allclose(full - base, 3.0 * (err / 0.01) ** 2 * 0.01 / tau, rtol=1e-9,
                               atol=1e-13 * np.abs(full).max())


@pytest.mark.slow
def test_learning_with_the_flown_term_does_not_fly_worse() -> None:
    from aeroprim.sim import PrimitiveTrajectory, fly

    # an aggressive 1.5 s maneuver (flown at ~8 cm RMSE), at 50 Hz: 16 flights of the learning itself
    dmp = minsnap_primitives(np.array([0.0, 0.0, 1.0, 0.0]), np.array([[0.8, 0.4, 1.4, 0.2]]), n_basis=15,
                             duration=1.5)[0].dmp
    settings = PI2Settings(n_updates=3, n_rollouts=5, n_reuse=1, noise_relative_to="velocity", noise_fraction=0.01,
                           dt=0.02)
    res = learn(dmp, QuadrotorCost.for_primitive(dmp, flown_weight=30.0), settings, rng=0)
    before = fly(PrimitiveTrajectory(dmp, 0.02), dt=0.02).rmse
    after = fly(PrimitiveTrajectory(res.dmp, 0.02), dt=0.02).rmse
    assert res.final_cost < res.initial_cost
    assert after <= before, (before, after)  # measured 7.866 -> 7.817 cm
