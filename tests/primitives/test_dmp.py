"""The DMP core: imitation, exact rollout, convergence, scaling, linearity and bad input."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from aeroprim import ShapeError, ValidationError
from aeroprim.primitives import DMP, DMPParams, fit_dmp, integrate_reference, rollout_batch, system_matrix

FORMS = ["ijspeert2013", "perk2022"]


def smooth_demo(n: int = 1000, duration: float = 2.0) -> tuple[np.ndarray, np.ndarray]:
    """A smooth 3-D demonstration that starts and ends at rest."""
    t = np.linspace(0.0, duration, n)
    s = t / duration
    bump = s**3 * (10 - 15 * s + 6 * s**2)  # minimum-jerk 0 -> 1, at rest at both ends
    y = np.stack([1.5 * bump + 0.3 * np.sin(np.pi * s) ** 2, -0.7 * bump, 0.4 * np.sin(2 * np.pi * s) ** 2 + bump],
                 axis=1)
    return t, y


@pytest.mark.parametrize("form", FORMS)
def test_imitation_error_of_a_smooth_3d_demo_is_below_1e_3_of_its_amplitude(form: str) -> None:
    t, y = smooth_demo()
    fit = fit_dmp(t, y, params=DMPParams(n_basis=50, formulation=form))
    assert fit.rmse is not None and fit.relative_rmse is not None
    amplitude = np.ptp(y, axis=0)
    assert np.all(fit.rmse < 1e-3 * amplitude), fit.relative_rmse
    assert fit.n_samples == 1000
    assert fit.dmp.duration == pytest.approx(2.0)


@pytest.mark.parametrize("form", FORMS)
def test_rollout_reaches_its_goal_and_any_new_goal(form: str) -> None:
    t, y = smooth_demo()
    dmp = fit_dmp(t, y, params=DMPParams(n_basis=30, formulation=form)).dmp
    out = dmp.rollout(dt=0.01, t_end=3 * dmp.duration)
    np.testing.assert_allclose(out.y[-1], dmp.goal, atol=1e-4)
    np.testing.assert_allclose(out.yd[-1], 0.0, atol=1e-3)
    new_goal = dmp.goal + np.array([0.5, -0.2, 1.0])
    out = dmp.rollout(dt=0.01, t_end=3 * dmp.duration, goal=new_goal)
    np.testing.assert_allclose(out.y[-1], new_goal, atol=1e-4)


@pytest.mark.parametrize("form", FORMS)
@pytest.mark.parametrize("uniform", [True, False])
def test_exact_rollout_agrees_with_high_accuracy_integration(form: str, uniform: bool) -> None:
    t, y = smooth_demo(400, 1.5)
    dmp = fit_dmp(t, y, params=DMPParams(n_basis=25, formulation=form)).dmp
    if uniform:
        grid = np.linspace(0.0, 2.0, 201)
    else:
        grid = np.sort(np.concatenate([[0.0, 2.0], np.random.default_rng(3).uniform(0, 2, 150)]))
    kwargs = {"goal": dmp.goal + 0.3, "start": dmp.start - 0.1, "start_velocity": np.array([0.2, 0.0, -0.1])}
    exact = dmp.rollout(t=grid, **kwargs)
    ref_y, ref_yd = integrate_reference(dmp, grid, rtol=1e-10, atol=1e-12, **kwargs)
    assert np.max(np.abs(exact.y - ref_y)) < 1e-6
    assert np.max(np.abs(exact.yd - ref_yd)) < 1e-6


def test_temporal_scaling_runs_the_same_path_slower() -> None:
    t, y = smooth_demo(500, 1.0)
    dmp = fit_dmp(t, y, params=DMPParams(n_basis=30)).dmp
    fast = dmp.rollout(t=np.linspace(0, 1, 101))
    slow = dmp.rollout(t=np.linspace(0, 2, 101), duration=2.0)
    np.testing.assert_allclose(slow.y, fast.y, atol=1e-10)
    np.testing.assert_allclose(slow.yd, fast.yd / 2.0, atol=1e-9)


def test_two_starts_converge_at_the_rate_of_the_transformation_system() -> None:
    """Differences between two rollouts with the same goal obey exp(A t) exactly (the forcing cancels)."""
    t, y = smooth_demo(500, 1.0)
    params = DMPParams(n_basis=20, spatial_scaling=False)  # s = 1 for both starts: same forcing
    dmp = fit_dmp(t, y, params=params).dmp
    grid = np.linspace(0.0, 1.0, 101)
    a = dmp.rollout(t=grid, start=dmp.start)
    b = dmp.rollout(t=grid, start=dmp.start + np.array([0.1, -0.2, 0.05]))
    diff = b.y - a.y
    # For the critically damped system (double eigenvalue -alpha_z / (2 tau)) with zero initial velocity
    # difference: dy(t) = dy0 (1 + lam t) exp(-lam t).
    lam = 25.0 / 2.0
    expected = np.outer((1 + lam * grid) * np.exp(-lam * grid), [0.1, -0.2, 0.05])
    np.testing.assert_allclose(diff, expected, atol=1e-12)
    eig = np.linalg.eigvals(system_matrix(1.0, params))
    np.testing.assert_allclose(eig.real, -lam, rtol=1e-6)


def test_start_equal_to_goal_then_a_new_goal_stays_bounded() -> None:
    t = np.linspace(0.0, 1.0, 300)
    y = np.stack([np.sin(2 * np.pi * t) * 0.5, 0.2 * np.sin(np.pi * t) ** 2], axis=1)  # loops back to its start
    fit = fit_dmp(t, y, params=DMPParams(n_basis=30))
    assert np.all(fit.dmp.spatial_scale() == 1.0)
    out = fit.dmp.rollout(dt=0.01, goal=np.array([1.0, 1.0]), t_end=3.0)
    assert np.all(np.isfinite(out.y))
    # The shape is reproduced as demonstrated (no division by the ~zero amplitude), plus the goal change.
    assert np.max(np.abs(out.y)) < 2.0
    np.testing.assert_allclose(out.y[-1], [1.0, 1.0], atol=1e-3)


def test_an_out_and_back_maneuver_sent_far_away_is_not_multiplied() -> None:
    """A hop that lands 0.46 m from its start after a 2.1 m excursion (like the PX4 log) sent 3 m away."""
    t = np.linspace(0.0, 9.0, 900)
    s = t / 9.0
    y = (-2.1 * np.sin(np.pi * s) ** 2 + 0.46 * s**3 * (10 - 15 * s + 6 * s**2))[:, None]
    dmp = fit_dmp(t, y, params=DMPParams(n_basis=30)).dmp
    assert dmp.spatial_scale(goal=[-3.0])[0] == 1.0  # amplitude 0.46 < half the range 2.1 + 0.46
    out = dmp.rollout(dt=0.01, goal=[-3.0], t_end=20.0)
    np.testing.assert_allclose(out.y[-1], [-3.0], atol=1e-3)
    assert out.y.min() > -3.0 - 2.6 and out.y.max() < 0.5  # no 13 m excursion
    # A point-to-point maneuver (amplitude = range) is still scaled to its new goal.
    p2p = fit_dmp(t, 0.46 * (s**3 * (10 - 15 * s + 6 * s**2))[:, None], params=DMPParams(n_basis=30)).dmp
    assert p2p.spatial_scale(goal=[-3.0])[0] == pytest.approx(-3.0 / 0.46)


@given(
    alpha=st.lists(st.floats(0.05, 1.0), min_size=2, max_size=4),
    seed=st.integers(0, 2**16),
)
def test_rollout_is_linear_in_weights_and_goal(alpha: list[float], seed: int) -> None:
    """The alpha-weighted sum of rollouts equals the rollout of the alpha-weighted parameters (same start)."""
    rng = np.random.default_rng(seed)
    a = np.asarray(alpha) / np.sum(alpha)
    params = DMPParams(n_basis=10, spatial_scaling=False)  # s = 1: weights enter linearly
    base = DMP(weights=np.zeros((2, 10)), start=np.zeros(2), goal=np.ones(2), duration=1.0, params=params)
    weights = rng.normal(0, 50, size=(a.size, 2, 10))
    goals = rng.normal(0, 1, size=(a.size, 2))
    batch = rollout_batch(base, weights=weights, goals=goals, dt=0.02)
    mixed = rollout_batch(base, weights=np.tensordot(a, weights, 1), goals=a @ goals, dt=0.02)
    np.testing.assert_allclose(np.tensordot(a, batch.y, 1), mixed.y[0], atol=1e-10)
    np.testing.assert_allclose(np.tensordot(a, batch.yd, 1), mixed.yd[0], atol=1e-9)


def test_batch_equals_single_rollouts() -> None:
    t, y = smooth_demo(300, 1.0)
    dmp = fit_dmp(t, y, params=DMPParams(n_basis=15)).dmp
    rng = np.random.default_rng(0)
    w = dmp.weights[None] + rng.normal(0, 10, size=(5, 3, 15))
    goals = dmp.goal + rng.normal(0, 0.5, size=(5, 3))
    starts = dmp.start + rng.normal(0, 0.1, size=(5, 3))
    batch = rollout_batch(dmp, weights=w, goals=goals, starts=starts, dt=0.01)
    assert batch.y.shape == (5, 101, 3)
    for k in range(5):
        one = dmp.with_(weights=w[k]).rollout(dt=0.01, goal=goals[k], start=starts[k])
        np.testing.assert_allclose(batch.y[k], one.y, atol=1e-12)
        np.testing.assert_allclose(batch.ydd[k], one.ydd, atol=1e-9)
    pos = rollout_batch(dmp, weights=w, goals=goals, starts=starts, dt=0.01, derivatives=False)
    # the positions-only operator is a different GEMM shape: equal to rounding (BLAS picks its kernel by shape and CPU)
    np.testing.assert_allclose(pos.y, batch.y, rtol=0, atol=4 * np.finfo(float).eps * np.abs(batch.y).max())
    assert pos.yd is None


def test_internals_for_figure_7() -> None:
    t, y = smooth_demo(300, 1.0)
    out = fit_dmp(t, y, params=DMPParams(n_basis=12)).dmp.rollout(dt=0.01)
    np.testing.assert_allclose(out.basis.sum(axis=1), 1.0)
    assert out.phase[0] == 1.0 and np.all(np.diff(out.phase) < 0)
    assert out.forcing is not None and out.forcing.shape == out.y.shape


def test_accelerations_are_the_derivative_of_velocities() -> None:
    t, y = smooth_demo(400, 1.0)
    for form in FORMS:
        out = fit_dmp(t, y, params=DMPParams(n_basis=20, formulation=form)).dmp.rollout(dt=1e-3)
        num = np.gradient(out.yd, out.t, axis=0)
        np.testing.assert_allclose(out.ydd[5:-5], num[5:-5], atol=2e-3 * np.abs(out.ydd).max())


@pytest.mark.parametrize(
    ("kwargs", "error", "message"),
    [
        ({"t": [0.0, np.nan, 2.0], "y": np.zeros((3, 1))}, ValidationError, "t: expected finite"),
        ({"t": [0.0, 1.0, 1.0], "y": np.zeros((3, 1))}, ValidationError, "t: expected strictly increasing"),
        ({"t": np.linspace(0, 1, 5), "y": np.zeros((4, 1))}, ShapeError, "y: expected 5 rows"),
        ({"t": np.linspace(0, 1, 5), "y": np.full((5, 1), np.inf)}, ValidationError, "y: expected finite"),
        ({"t": np.linspace(0, 1, 5), "y": np.zeros((5, 2, 2))}, ShapeError, "y: expected 1 or 2 dimension"),
        ({"t": np.linspace(0, 1, 5), "y": np.zeros((5, 1))}, ValidationError, "at least n_basis = 50 samples"),
        ({"t": [0.0], "y": np.zeros((1, 1))}, ShapeError, "t: expected at least 2"),
    ],
)
def test_bad_demonstrations_are_refused_naming_the_argument(kwargs: dict, error: type, message: str) -> None:
    with pytest.raises(error, match=message):
        fit_dmp(**kwargs)


def test_bad_rollout_arguments() -> None:
    dmp = DMP(weights=np.zeros((2, 5)), start=np.zeros(2), goal=np.ones(2), duration=1.0,
              params=DMPParams(n_basis=5))
    with pytest.raises(ValidationError, match="dt: expected a number > 0"):
        dmp.rollout(dt=0.0)
    with pytest.raises(ValidationError, match="duration: expected a number > 0"):
        dmp.rollout(duration=0.0)
    with pytest.raises(ShapeError, match=r"goals: expected shape \(2\)"):
        dmp.rollout(goal=np.ones(3))
    with pytest.raises(ValidationError, match=r"t: expected times from the start"):
        dmp.rollout(t=[0.5, 1.0])
    with pytest.raises(ValidationError, match=r"would need 4.8 GB; at most 1.6 GB per call"):
        rollout_batch(dmp, goals=np.ones((100, 2)), dt=1e-6)
    with pytest.raises(ShapeError, match="n_rollouts disagree"):
        rollout_batch(dmp, goals=np.ones((3, 2)), starts=np.zeros((4, 2)))
    with pytest.raises(ValidationError, match="duration: expected a number > 0"):
        DMP(weights=np.zeros((2, 5)), start=np.zeros(2), goal=np.ones(2), duration=0.0, params=DMPParams(n_basis=5))
    with pytest.raises(ShapeError, match="weights: expected 5 columns"):
        DMP(weights=np.zeros((2, 4)), start=np.zeros(2), goal=np.ones(2), duration=1.0, params=DMPParams(n_basis=5))
    with pytest.raises(ValidationError, match="n_basis: expected an integer >= 1"):
        DMPParams(n_basis=0)
    with pytest.raises(ValidationError, match="formulation: expected one of"):
        DMPParams(formulation="schaal")  # type: ignore[arg-type]
