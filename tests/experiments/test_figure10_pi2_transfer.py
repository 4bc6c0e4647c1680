"""Figures 10-12 reduced: PI^2 on the UAV primitives, and learning carried over into the alpha = 0.5 combination."""

from __future__ import annotations

import json

import numpy as np
import pytest

from aeroprim.experiments._figure10_pi2_transfer import figure10_pi2_transfer
from aeroprim.io import synthetic_unicycle_demo
from aeroprim.primitives import combine_parallel


@pytest.fixture(scope="module")
def reduced():  # type: ignore[no-untyped-def]
    return figure10_pi2_transfer(15, source="synthetic", seed=0)


def test_synthetic_demo_is_a_feasible_unicycle_path() -> None:
    t, s = synthetic_unicycle_demo((1.5, 1.0, 0.0))
    np.testing.assert_allclose(s[0], [0, 0, 0], atol=1e-12)
    np.testing.assert_allclose(s[-1], [1.5, 1.0, 0.0], atol=1e-12)
    xd, yd = np.gradient(s[:, 0], t), np.gradient(s[:, 1], t)
    lateral = -np.sin(s[:, 2]) * xd + np.cos(s[:, 2]) * yd  # eq. 34 has no sideways velocity
    assert np.abs(lateral[2:-2]).max() < 2e-3 * np.hypot(xd, yd).max()


def test_each_primitive_learns(reduced) -> None:  # type: ignore[no-untyped-def]
    for p, goal in zip(reduced.primitives, [(1.5, 1.5, 0.0), (1.0, 1.0, 0.0)], strict=True):
        assert p.learning.curve.shape == (16,)
        assert p.learning.final_cost < 0.8 * p.learning.initial_cost
        np.testing.assert_allclose(p.learning.dmp.goal, goal, atol=1e-9)
        assert p.y_initial.shape == p.y_learned.shape == (p.t.size, 3)


def test_learning_carries_over_into_the_combination(reduced) -> None:  # type: ignore[no-untyped-def]
    r = reduced
    np.testing.assert_allclose(r.from_learned.dmp.goal, [1.25, 1.25, 0.0], atol=1e-9)
    # eq. 25: the combined weights are the alpha-weighted (scaled) learned weights
    want = combine_parallel([p.learning.dmp for p in r.primitives], r.alpha, duration="max")
    np.testing.assert_allclose(r.from_learned.initial_dmp.weights, want.weights, rtol=1e-12)
    assert r.cost_from_learned < 0.7 * r.cost_from_unlearned
    assert r.updates_from_learned is not None and r.updates_from_unlearned is not None
    assert r.updates_from_learned < r.updates_from_unlearned
    assert r.from_learned.final_cost <= r.from_unlearned.final_cost
    json.dumps(r.summary(), allow_nan=False)


def test_mpc_demonstrations_run_reduced() -> None:
    r = figure10_pi2_transfer(3, source="mpc", seed=1)
    assert r.source == "mpc"
    np.testing.assert_allclose(r.primitives[0].demo_states[-1, :2], [1.5, 1.5], atol=2e-2)
    assert r.cost_from_learned < r.cost_from_unlearned


def test_closed_loop_learning_costs_what_the_uav_flies(reduced) -> None:  # type: ignore[no-untyped-def]
    """With ``closed_loop=True`` eq. 47 is evaluated on the flown states: same weights, the cost differs by exactly
    the trajectory terms of the flown path minus those of the DMP rollout."""
    from aeroprim.experiments._figure10_pi2_transfer import uav_closed_loop
    from aeroprim.learning import Eq47Cost, LinearRoller

    # The Ijspeert form (this test's scenario since it was written): 6 updates already cut its flown cost.
    r = figure10_pi2_transfer(6, source="synthetic", seed=0, closed_loop=True, formulation="ijspeert2013")
    open_loop = figure10_pi2_transfer(6, source="synthetic", seed=0, formulation="ijspeert2013")
    assert r.summary()["closed_loop"] is True and "closed_loop" not in reduced.summary()
    assert reduced.primitives[0].flown_initial is None
    terms = Eq47Cost(r=0.0)
    for p, q in zip(r.primitives, open_loop.primitives, strict=True):
        roller = LinearRoller.build(p.learning.initial_dmp, r.settings.dt)
        ref = roller.roll(p.learning.initial_dmp.weights[None])
        flown = uav_closed_loop()(ref)
        gap = terms(flown).total()[0] - terms(ref).total()[0]
        assert abs(gap) > 100.0  # the UAV does not fly the primitive exactly (limits, lag)
        assert p.learning.initial_cost - q.learning.initial_cost == pytest.approx(gap, rel=1e-6)
        assert p.flown_initial is not None and p.flown_learned is not None
        np.testing.assert_allclose(p.flown_initial, flown.y[0], atol=0)
        speed = np.hypot(*np.diff(p.flown_learned[:, :2], axis=0).T) / r.settings.dt
        assert speed.max() <= 0.6 + 1e-9  # eq. 34's speed limit, which the DMP rollout ignores
        assert p.learning.final_cost < 0.8 * p.learning.initial_cost
    assert r.cost_from_learned < r.cost_from_unlearned  # learning carries over (6 updates only here)


def test_the_papers_dmp_keeps_eq47_balanced(reduced) -> None:  # type: ignore[no-untyped-def]
    """With the paper's Appendix A DMP (the default here) the weights are O(1-10), so eq. 47's R = 1 on the
    weights stays within an order of magnitude of Q = 1000 on the velocities; with the Ijspeert form the weight
    penalty is thousands of times larger."""
    from aeroprim.learning import Eq47Cost, LinearRoller

    unbalanced = figure10_pi2_transfer(1, source="synthetic", formulation="ijspeert2013")
    for result, balanced in ((reduced, True), (unbalanced, False)):
        p = result.primitives[0]
        dmp = p.learning.initial_dmp
        ref = LinearRoller.build(dmp, result.settings.dt).roll(np.asarray(dmp.weights)[None])
        trajectory = Eq47Cost(r=0.0)(ref).total()[0]
        control = p.learning.initial_cost - trajectory
        assert control > 0
        ratio = control / trajectory
        assert (ratio < 10.0 if balanced else ratio > 1000.0), (dmp.params.formulation, control, trajectory)
