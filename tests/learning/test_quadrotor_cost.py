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
