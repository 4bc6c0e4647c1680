"""The batched closed loop of learning: equal to K separate ``track`` runs, learnable through, robust, parallel."""

from __future__ import annotations

import math
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

from aeroprim._errors import ShapeError, ValidationError
from aeroprim.control import (
    Controller,
    DMPController,
    HelicopterFeedbackLinearization,
    Reference,
    UnicycleFeedforward,
    UnicycleIOLinearization,
    track,
)
from aeroprim.io import synthetic_unicycle_demo
from aeroprim.learning import (
    ClosedLoopRollouts,
    ClosedLoopTrajectories,
    Eq47Cost,
    LinearRoller,
    PI2Settings,
    Trajectories,
    ViaPointCost,
    learn,
)
from aeroprim.learning._pi2 import cost_to_go, probabilities
from aeroprim.primitives import DMP, DMPParams, fit_dmp
from aeroprim.systems import Helicopter3DOF, Policy, System, Unicycle2D
from aeroprim.systems._base import FloatArray


@pytest.fixture(scope="module")
def uav_xy() -> DMP:
    """The (x, y) primitive to (1.5, 1.5) of Figures 10-12 (synthetic demonstration, 10 basis functions)."""
    t, s = synthetic_unicycle_demo((1.5, 1.5, 0.0))
    return fit_dmp(t, s[:, :2], params=DMPParams(n_basis=10), state_names=("x", "y")).dmp


@pytest.fixture(scope="module")
def uav_xyb() -> DMP:
    t, s = synthetic_unicycle_demo((1.5, 1.5, 0.0))
    return fit_dmp(t, s, params=DMPParams(n_basis=10), state_names=("x", "y", "beta")).dmp


@pytest.fixture(scope="module")
def pitch() -> DMP:
    """A helicopter pitch primitive: -10 deg to +5 deg in 2 s (minimum jerk)."""
    t = np.linspace(0.0, 2.0, 201)
    m = (t / 2.0) ** 3 * (10 - 15 * t / 2.0 + 6 * (t / 2.0) ** 2)
    return fit_dmp(t, math.radians(-10.0) + math.radians(15.0) * m, params=DMPParams(n_basis=8),
                   state_names=("alpha",)).dmp


def _batch(dmp: DMP, k: int, scale: float, dt: float, seed: int = 0) -> Trajectories:
    rng = np.random.default_rng(seed)
    peak = np.abs(dmp.weights).max(axis=1)[None, :, None]
    w = dmp.weights[None] + rng.standard_normal((k, *dmp.weights.shape)) * scale * peak
    return LinearRoller.build(dmp, dt).roll(w)


def _names(traj: Trajectories) -> tuple[str, ...]:
    d = traj.y.shape[2]
    return ("x", "y", "beta")[:d] if d > 1 else ("alpha",)


CASES = [
    ("uav_xyb", Unicycle2D(), UnicycleIOLinearization(), None),
    ("uav_xy", Unicycle2D(), UnicycleIOLinearization(), 0.01),  # two integration steps per grid step
    ("uav_xy", Unicycle2D(), UnicycleFeedforward(), None),
    ("pitch", Helicopter3DOF(), DMPController(stiffness=39.0, damping=12.5), None),
    ("pitch", Helicopter3DOF(), HelicopterFeedbackLinearization(), None),
]


@pytest.mark.parametrize(("fixture", "system", "controller", "dt"), CASES)
def test_batch_equals_separate_track_runs(request: pytest.FixtureRequest, fixture: str, system: System,
                                          controller: Controller, dt: float | None) -> None:
    dmp = request.getfixturevalue(fixture)
    traj = _batch(dmp, 4, 0.3, 0.02)
    names = _names(traj)
    out = ClosedLoopRollouts(system, controller, names=names, dt=dt)(traj)
    assert isinstance(out, ClosedLoopTrajectories) and out.y.shape == traj.y.shape
    assert not out.diverged.any()
    sub = 1 if dt is None else 2
    for k in range(4):
        ref = Reference(t=traj.t, y=traj.y[k], yd=traj.yd[k], ydd=traj.ydd[k], names=names)  # type: ignore[index]
        one = track(system, controller, ref, out.x[k, 0], dt=0.02 / sub)
        np.testing.assert_allclose(out.x[k], one.x[::sub], rtol=0, atol=1e-10)
        np.testing.assert_allclose(out.u[k, :-1], one.u[:-1:sub], rtol=0, atol=1e-10)
        assert out.saturated_steps[k] == one.n_saturated
        np.testing.assert_array_equal(out.saturation_counts[k], one.saturation_counts)
        np.testing.assert_allclose(out.y[k], one.x[::sub, [system.state_names.index(n) for n in names]], atol=1e-10)


class _OnePerRollout(UnicycleIOLinearization):
    """A controller built for one reference at a time: the closed loop falls back to one policy per rollout."""

    batched_references = False

    def policy(self, system: System, reference: Reference) -> Policy:
        assert reference.batch_shape == ()
        return super().policy(system, reference)


def test_controllers_that_cannot_batch_get_one_policy_per_rollout(uav_xy: DMP) -> None:
    traj = _batch(uav_xy, 3, 0.3, 0.02, seed=4)
    out = ClosedLoopRollouts(Unicycle2D(), _OnePerRollout())(traj)
    batched = ClosedLoopRollouts(Unicycle2D(), UnicycleIOLinearization())(traj)
    np.testing.assert_array_equal(out.x, batched.x)
    np.testing.assert_array_equal(out.u, batched.u)
    for k in range(3):
        ref = Reference(t=traj.t, y=traj.y[k], yd=traj.yd[k], ydd=traj.ydd[k], names=("x", "y"))  # type: ignore[index]
        one = track(Unicycle2D(), _OnePerRollout(), ref, out.x[k, 0], dt=0.02)
        np.testing.assert_allclose(out.x[k], one.x, rtol=0, atol=1e-10)


def test_solve_ivp_matches_track(uav_xy: DMP) -> None:
    traj = _batch(uav_xy, 2, 0.3, 0.05)
    out = ClosedLoopRollouts(Unicycle2D(), UnicycleIOLinearization(), method="solve_ivp")(traj)
    for k in range(2):
        ref = Reference(t=traj.t, y=traj.y[k], yd=traj.yd[k], ydd=traj.ydd[k], names=("x", "y"))  # type: ignore[index]
        one = track(Unicycle2D(), UnicycleIOLinearization(), ref, out.x[k, 0], dt=0.05, method="solve_ivp")
        np.testing.assert_allclose(out.x[k], one.x, atol=1e-7)


def test_flown_derivatives_integrate_to_the_flown_path(uav_xyb: DMP) -> None:
    """``yd`` is the vehicle's velocity: its trapezoid integral reproduces the flown positions (O(dt^2))."""
    traj = _batch(uav_xyb, 3, 0.2, 0.01)
    out = ClosedLoopRollouts(Unicycle2D(), UnicycleIOLinearization())(traj)
    assert out.yd is not None and out.ydd is not None
    h = traj.t[1] - traj.t[0]
    pos = out.y[:, :1] + np.concatenate([np.zeros((3, 1, 3)), np.cumsum(0.5 * h * (out.yd[:, 1:] + out.yd[:, :-1]),
                                                                          axis=1)], axis=1)
    np.testing.assert_allclose(pos[..., :2], out.y[..., :2], atol=2e-3)
    vel = out.yd[:, :1, :2] + np.concatenate(
        [np.zeros((3, 1, 2)), np.cumsum(0.5 * h * (out.ydd[:, 1:, :2] + out.ydd[:, :-1, :2]), axis=1)], axis=1)
    np.testing.assert_allclose(vel, out.yd[..., :2], atol=2e-2)
    speed = np.hypot(out.yd[..., 0], out.yd[..., 1])
    assert speed.max() <= Unicycle2D().params.v_max + 1e-12  # the cost sees the speed limit
    assert out.saturated_steps.min() > 0  # this primitive asks for more than 0.6 m/s


VIA = ViaPointCost(point=(1.0, 0.3), time=3.0, acceleration=1e-2)


def test_learning_through_the_loop_fixes_the_flown_trajectory(uav_xy: DMP) -> None:
    """PI^2 through the closed loop makes the vehicle pass the via point; learning the DMP alone does not."""
    loop = ClosedLoopRollouts(Unicycle2D(), UnicycleIOLinearization())
    roller = LinearRoller.build(uav_xy, 0.02)
    settings = PI2Settings(n_updates=30, dt=0.02)
    through = learn(uav_xy, VIA, settings, rng=0, closed_loop=loop)
    again = learn(uav_xy, VIA, settings, rng=0, closed_loop=loop)
    np.testing.assert_array_equal(through.weights, again.weights)
    np.testing.assert_array_equal(through.curve, again.curve)
    alone = learn(uav_xy, VIA, settings, rng=0)

    def flown_error(w: FloatArray) -> float:
        return float(VIA.errors(loop(roller.roll(w[None])))[0])

    before = flown_error(uav_xy.weights)
    assert before > 0.3
    assert flown_error(through.dmp.weights) < before / 10
    assert flown_error(alone.dmp.weights) > 0.5 * before  # the DMP passes the point, the vehicle lags behind
    assert VIA.errors(roller.roll(alone.dmp.weights[None]))[0] < 0.05
    assert through.final_cost < through.initial_cost / 100


def test_eq47_cost_of_the_flown_trajectory_falls(uav_xyb: DMP) -> None:
    loop = ClosedLoopRollouts(Unicycle2D(), UnicycleIOLinearization())
    cost = Eq47Cost(r=0.0)  # the trajectory terms only: the flown speed and where the vehicle ends
    res = learn(uav_xyb, cost, PI2Settings(n_updates=20, dt=0.02), rng=1, closed_loop=loop)
    assert res.final_cost < 0.5 * res.initial_cost
    roller = LinearRoller.build(uav_xyb, 0.02)
    flown = cost(loop(roller.roll(res.dmp.weights[None]))).total()[0]
    assert flown == pytest.approx(res.final_cost, rel=1e-12)


class _Cubic(System):
    """``q'' = u + 10 q^3`` with ``|u| <= 2``: finite escape time once ``10 |q|^3`` beats the input bound."""

    name = "cubic"
    state_names = ("q", "q_dot")
    state_units = ("m", "m/s")
    input_names = ("u",)
    input_units = ("m/s^2",)

    @property
    def input_lower(self) -> FloatArray:
        return np.array([-2.0])

    @property
    def input_upper(self) -> FloatArray:
        return np.array([2.0])

    def _f(self, x: FloatArray, u: FloatArray) -> FloatArray:
        return np.stack([x[..., 1], u[..., 0] + 10.0 * x[..., 0] ** 3], axis=-1)

    def _dfdx(self, x: FloatArray, u: FloatArray) -> FloatArray:
        out = np.zeros((*x.shape[:-1], 2, 2))
        out[..., 0, 1], out[..., 1, 0] = 1.0, 30.0 * x[..., 0] ** 2
        return out

    def _dfdu(self, x: FloatArray, u: FloatArray) -> FloatArray:
        out = np.zeros((*x.shape[:-1], 2, 1))
        out[..., 1, 0] = 1.0
        return out


def test_diverging_rollouts_get_probability_zero() -> None:
    t = np.linspace(0.0, 2.0, 101)
    dmp = fit_dmp(t, 0.4 * (t / 2) ** 3 * (10 - 15 * t / 2 + 6 * (t / 2) ** 2), params=DMPParams(n_basis=6),
                  state_names=("q",)).dmp
    loop = ClosedLoopRollouts(_Cubic(), DMPController.from_dmp(dmp))
    traj = _batch(dmp, 12, 0.3, 0.01, seed=2)
    out = loop(traj)
    assert 0 < out.diverged.sum() < 12
    assert np.all(np.isfinite(out.y[~out.diverged]))
    terms = Eq47Cost(r=0.0)(out)
    p = probabilities(cost_to_go(terms.running, terms.terminal))
    assert np.all(p[out.diverged] == 0.0) and np.all(np.isfinite(p))
    np.testing.assert_allclose(p.sum(axis=0), 1.0)
    res = learn(dmp, Eq47Cost(r=0.0), PI2Settings(n_updates=10, dt=0.01, noise_std=0.3 * np.abs(dmp.weights).max()),
                rng=0, closed_loop=loop)
    assert res.n_failed.sum() > 0 and not res.skipped.all()
    assert np.all(np.isfinite(res.weights)) and np.all(np.isfinite(res.curve))


def test_executor_gives_identical_results(uav_xyb: DMP) -> None:
    loop = ClosedLoopRollouts(Unicycle2D(), UnicycleIOLinearization())
    s = PI2Settings(n_updates=6, dt=0.02)
    plain = learn(uav_xyb, Eq47Cost(), s, rng=5, closed_loop=loop)
    with ThreadPoolExecutor(max_workers=2) as ex:
        pooled = learn(uav_xyb, Eq47Cost(), s, rng=5, closed_loop=loop, executor=ex, chunks=3)
    np.testing.assert_array_equal(plain.weights, pooled.weights)
    np.testing.assert_array_equal(plain.curve, pooled.curve)
    np.testing.assert_array_equal(plain.rollout_costs, pooled.rollout_costs)


def test_bad_arguments_are_named(uav_xy: DMP) -> None:
    traj = _batch(uav_xy, 2, 0.1, 0.02)
    with pytest.raises(ValidationError, match="names"):
        ClosedLoopRollouts(Unicycle2D(), UnicycleIOLinearization(), names=("x", "z"))
    with pytest.raises(ValidationError, match="dt"):
        ClosedLoopRollouts(Unicycle2D(), UnicycleIOLinearization(), dt=0.015)(traj)
    with pytest.raises(ShapeError, match="x0"):
        ClosedLoopRollouts(Unicycle2D(), UnicycleIOLinearization(), x0=np.zeros(4))
    with pytest.raises(ValidationError, match="system"):  # the controller's own check: it flies a Unicycle2D
        ClosedLoopRollouts(Helicopter3DOF(), UnicycleIOLinearization(), names=("alpha", "gamma"))(traj)
    with pytest.raises(ValidationError, match="controller"):
        ClosedLoopRollouts(Unicycle2D(), "iol")  # type: ignore[arg-type]
