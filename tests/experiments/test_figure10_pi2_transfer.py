"""Figures 10-12 reduced: PI^2 on the UAV primitives through the closed loop, and learning carried over into the
alpha = 0.5 combination; the learned maneuvers are flyable."""

from __future__ import annotations

import json

import numpy as np
import pytest

from aeroprim.experiments._figure10_pi2_transfer import figure10_pi2_transfer, uav_closed_loop
from aeroprim.experiments._flight_check import flight_check
from aeroprim.io import synthetic_unicycle_demo
from aeroprim.learning import Eq47Cost, LinearRoller, ScaledEq47Cost
from aeroprim.primitives import combine_parallel, primitive_feasibility


@pytest.fixture(scope="module")
def reduced():  # type: ignore[no-untyped-def]
    return figure10_pi2_transfer(6, source="mpc", seed=0)


def test_synthetic_demo_is_a_feasible_unicycle_path() -> None:
    t, s = synthetic_unicycle_demo((1.5, 1.0, 0.0))
    np.testing.assert_allclose(s[0], [0, 0, 0], atol=1e-12)
    np.testing.assert_allclose(s[-1], [1.5, 1.0, 0.0], atol=1e-12)
    xd, yd = np.gradient(s[:, 0], t), np.gradient(s[:, 1], t)
    lateral = -np.sin(s[:, 2]) * xd + np.cos(s[:, 2]) * yd  # eq. 34 has no sideways velocity
    assert np.abs(lateral[2:-2]).max() < 2e-3 * np.hypot(xd, yd).max()


def test_imitations_are_feasible_and_the_kept_maneuvers_are_flyable_improvements(reduced) -> None:  # type: ignore[no-untyped-def]
    for p, goal in zip(reduced.primitives, [(1.5, 1.5, 0.0), (1.0, 1.0, 0.0)], strict=True):
        res = p.learning
        assert res.curve.shape == (7,)
        np.testing.assert_allclose(res.dmp.goal, goal, atol=1e-9)  # fitted for the MPC's target
        assert primitive_feasibility(res.initial_dmp, "uav2d").feasible  # imitated within the limits
        assert primitive_feasibility(p.learned, "uav2d").feasible
        assert p.chosen_update is not None and res.curve[p.chosen_update] <= res.curve[0]
        np.testing.assert_array_equal(p.learned.weights, res.weights[p.chosen_update])
        assert p.y_initial.shape == p.y_learned.shape == (p.t.size, 3)
        assert p.fit_rmse is not None and max(p.fit_rmse[:2]) < 0.06  # m, from rest, within the limits


def test_the_learning_curve_is_the_flown_cost(reduced) -> None:  # type: ignore[no-untyped-def]
    """Closed loop by default: the learner's cost of the imitation is the flight check's flown cost (same cost,
    same closed loop), not the cost of the DMP rollout."""
    for p in reduced.primitives:
        fc = flight_check(p.learning.initial_dmp, p.cost, dt=reduced.settings.dt)
        assert fc.flown_cost == pytest.approx(p.learning.initial_cost, rel=1e-9)
        assert abs(fc.flown_cost - fc.dmp_cost) > 1.0  # the UAV does not fly the primitive exactly
        assert isinstance(p.cost, ScaledEq47Cost) and p.cost.system == "uav2d"
        assert p.flown_initial is not None and p.flown_learned is not None
        speed = np.hypot(*np.diff(p.flown_learned[:, :2], axis=0).T) / reduced.settings.dt
        assert speed.max() <= 0.6 + 1e-9  # eq. 34's speed limit
    assert reduced.summary()["closed_loop"] is True


def test_learning_carries_over_into_the_combination(reduced) -> None:  # type: ignore[no-untyped-def]
    r = reduced
    np.testing.assert_allclose(r.from_learned.dmp.goal, [1.25, 1.25, 0.0], atol=1e-2)
    # eq. 25: the combined weights are the alpha-weighted (scaled) kept learned weights
    want = combine_parallel([p.learned for p in r.primitives], r.alpha, duration="max")
    np.testing.assert_allclose(r.from_learned.initial_dmp.weights, want.weights, rtol=1e-12)
    assert r.chosen_from_learned is not None and r.chosen_from_unlearned is not None
    assert primitive_feasibility(r.chosen_from_learned[0], "uav2d").feasible
    json.dumps(r.summary(), allow_nan=False)


def test_a_flown_primitive_ends_at_its_heading_with_heading_regulation() -> None:
    """Without heading regulation the IO linearization leaves the heading to the path, and a vehicle that stops
    turns by its residual lateral error; the closed loop of Figures 10-12 turns to the primitive's heading."""
    from aeroprim.control import UnicycleIOLinearization
    from aeroprim.learning import ClosedLoopRollouts
    from aeroprim.systems import Unicycle2D

    r = figure10_pi2_transfer(1, source="mpc", seed=0)
    dmp = r.primitives[0].learning.initial_dmp
    ref = LinearRoller.build(dmp, 0.02).roll(np.asarray(dmp.weights)[None])
    plain = ClosedLoopRollouts(Unicycle2D(), UnicycleIOLinearization(), names=("x", "y", "beta"))(ref)
    regulated = uav_closed_loop()(ref)
    assert abs(regulated.y[0, -1, 2] - dmp.goal[2]) < 0.02
    assert abs(regulated.yd[0, -1, 2]) < 0.01  # not turning at the end
    assert abs(plain.yd[0, -1, 2]) > 10 * abs(regulated.yd[0, -1, 2])


def test_the_papers_dmp_keeps_raw_eq47_balanced() -> None:
    """With the paper's raw eq. 47 (``cost=Eq47Cost()``) and its Appendix A DMP the weights are O(1-10), so R = 1 on
    the weights stays within an order of magnitude of Q = 1000 on the velocities; with the Ijspeert form the weight
    penalty is thousands of times larger (what ScaledEq47Cost, the default, removes)."""
    for formulation, balanced in (("perk2022", True), ("ijspeert2013", False)):
        result = figure10_pi2_transfer(1, source="synthetic", formulation=formulation, cost=Eq47Cost(),
                                       closed_loop=False, fit_limits=False)
        p = result.primitives[0]
        dmp = p.learning.initial_dmp
        ref = LinearRoller.build(dmp, result.settings.dt).roll(np.asarray(dmp.weights)[None])
        trajectory = Eq47Cost(r=0.0)(ref).total()[0]
        control = p.learning.initial_cost - trajectory
        assert control > 0
        ratio = control / trajectory
        assert (ratio < 10.0 if balanced else ratio > 1000.0), (formulation, control, trajectory)
