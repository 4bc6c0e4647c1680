"""Imitation: the reported error is the stored primitive's, and the trajectory-space fit beats the classic one."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aeroprim import ValidationError
from aeroprim.primitives import DMPParams, fit_dmp, integrate_reference, load_dmp, save_dmp

FORMS = ["ijspeert2013", "perk2022"]


def at_rest_demo(n: int = 400, duration: float = 2.0) -> tuple[np.ndarray, np.ndarray]:
    """A smooth 2-D demonstration that starts and ends at rest."""
    t = np.linspace(0.0, duration, n)
    s = t / duration
    bump = s**3 * (10 - 15 * s + 6 * s**2)
    return t, np.stack([1.5 * bump + 0.3 * np.sin(np.pi * s) ** 2, -0.7 * bump], axis=1)


def moving_demo(n: int = 341, duration: float = 6.8) -> tuple[np.ndarray, np.ndarray]:
    """A unicycle-like demonstration that starts at full speed (0.6 m/s, 0.785 rad/s) and stops at its goal."""
    t = np.linspace(0.0, duration, n)
    k = 1.2
    v = 0.6 * np.exp(-k * t / duration * 3) * (1 - t / duration) ** 2
    w = 0.785 * np.exp(-3.0 * t) - 0.2 * np.sin(np.pi * t / duration)
    beta = np.concatenate([[0.0], np.cumsum(0.5 * (w[1:] + w[:-1]) * np.diff(t))])
    vx, vy = v * np.cos(beta), v * np.sin(beta)
    x = np.concatenate([[0.0], np.cumsum(0.5 * (vx[1:] + vx[:-1]) * np.diff(t))])
    y = np.concatenate([[0.0], np.cumsum(0.5 * (vy[1:] + vy[:-1]) * np.diff(t))])
    return t, np.stack([x, y, beta], axis=1)


def _independent_error(fit, t, y):  # type: ignore[no-untyped-def]
    """Integrate the stored primitive's ODE with solve_ivp from its start at rest and score it."""
    yr, _ = integrate_reference(fit.dmp, t - t[0])
    err = yr - y
    return np.sqrt(np.mean(err**2, axis=0)), np.max(np.abs(err), axis=0)


@pytest.mark.parametrize("form", FORMS)
@pytest.mark.parametrize("method", ["trajectory", "forcing"])
@pytest.mark.parametrize("demo", [at_rest_demo, moving_demo])
def test_reported_error_is_the_stored_primitive_rolled_out_from_rest(form: str, method: str, demo) -> None:  # type: ignore[no-untyped-def]
    t, y = demo()
    fit = fit_dmp(t, y, params=DMPParams(n_basis=15, formulation=form), method=method)  # type: ignore[arg-type]
    assert fit.rmse is not None and fit.max_error is not None
    rmse, max_error = _independent_error(fit, t, y)
    np.testing.assert_allclose(fit.rmse, rmse, rtol=1e-5, atol=1e-9)
    np.testing.assert_allclose(fit.max_error, max_error, rtol=1e-5, atol=1e-9)
    np.testing.assert_array_equal(fit.start_velocity, 0.0)
    # The primitive stored and loaded again is the one scored.
    assert fit.reproduction is not None
    np.testing.assert_array_equal(fit.dmp.rollout(t=fit.t).y, fit.reproduction.y)


def test_the_saved_primitive_flies_the_reported_error(tmp_path) -> None:  # type: ignore[no-untyped-def]
    t, y = moving_demo()
    fit = fit_dmp(t, y, params=DMPParams(n_basis=30))
    save_dmp(tmp_path / "p.npz", fit.dmp)
    again = load_dmp(tmp_path / "p.npz").rollout(t=t)
    np.testing.assert_allclose(np.sqrt(np.mean((again.y - y) ** 2, axis=0)), fit.rmse, rtol=1e-12)


@pytest.mark.parametrize("form", FORMS)
def test_trajectory_fit_beats_the_forcing_fit_5x_on_a_demonstration_at_full_speed(form: str) -> None:
    t, y = moving_demo()
    p = DMPParams(n_basis=30, formulation=form)  # type: ignore[arg-type]
    new = fit_dmp(t, y, params=p)
    old = fit_dmp(t, y, params=p, method="forcing")
    assert new.rmse is not None and old.rmse is not None
    assert np.all(new.rmse[:1] * 5 <= old.rmse[:1]), (new.rmse, old.rmse)
    assert np.linalg.norm(new.rmse) * 5 <= np.linalg.norm(old.rmse)


@settings(max_examples=20, deadline=None)
@given(n_basis=st.integers(5, 40), form=st.sampled_from(FORMS), amp=st.floats(0.1, 5.0), n=st.integers(80, 500))
def test_on_demonstrations_at_rest_the_trajectory_fit_is_no_worse(n_basis: int, form: str, amp: float,
                                                                   n: int) -> None:
    t, y = at_rest_demo(n)
    y = amp * y
    p = DMPParams(n_basis=n_basis, formulation=form)  # type: ignore[arg-type]
    new, old = fit_dmp(t, y, params=p), fit_dmp(t, y, params=p, method="forcing")
    assert new.rmse is not None and old.rmse is not None
    # Least squares over the same samples: the total squared error can only go down (up to the tiny ridge).
    assert np.sum(new.rmse**2) <= np.sum(old.rmse**2) * (1 + 1e-6) + 1e-18


def test_a_given_goal_is_the_goal_fitted_for() -> None:
    t, y = moving_demo()
    target = y[-1] + np.array([0.01, -0.01, 0.0])
    fit = fit_dmp(t, y, params=DMPParams(n_basis=30), goal=target)
    np.testing.assert_array_equal(fit.dmp.goal, target)
    assert fit.rmse is not None and fit.rmse[0] < 0.01
    np.testing.assert_allclose(fit.dmp.spatial_scale(), 1.0)


def test_velocity_weight_trades_position_error_for_velocity_error() -> None:
    t, y = moving_demo()
    yd = np.gradient(y, t, axis=0)
    p = DMPParams(n_basis=20)
    plain = fit_dmp(t, y, params=p)
    weighted = fit_dmp(t, y, params=p, velocity_weight=1.0)
    assert plain.reproduction is not None and weighted.reproduction is not None
    assert plain.reproduction.yd is not None and weighted.reproduction.yd is not None

    def verr(f):  # type: ignore[no-untyped-def]
        return float(np.sum((f.reproduction.yd - yd) ** 2))

    assert verr(weighted) < verr(plain)
    assert plain.rmse is not None and weighted.rmse is not None
    assert np.sum(plain.rmse**2) <= np.sum(weighted.rmse**2)


def test_bad_fit_options_are_refused() -> None:
    t, y = at_rest_demo()
    with pytest.raises(ValidationError, match="method"):
        fit_dmp(t, y, params=DMPParams(n_basis=10), method="magic")  # type: ignore[arg-type]
    with pytest.raises(ValidationError, match="velocity_weight"):
        fit_dmp(t, y, params=DMPParams(n_basis=10), velocity_weight=-1.0)


def test_a_terminal_weight_makes_the_primitive_arrive_at_a_given_goal() -> None:
    t, y = moving_demo()
    target = y[-1] + np.array([0.008, -0.005, 0.0])
    p = DMPParams(n_basis=10, formulation="perk2022")
    loose = fit_dmp(t, y, params=p, goal=target)
    firm = fit_dmp(t, y, params=p, goal=target, terminal_weight=1.0)
    assert loose.reproduction is not None and firm.reproduction is not None
    miss = [float(np.linalg.norm(f.reproduction.y[-1] - target)) for f in (loose, firm)]
    assert miss[1] < 0.2 * miss[0] and miss[1] < 2e-3


@settings(max_examples=20, deadline=None)
@given(n=st.integers(20, 300), n_basis=st.integers(3, 25), vw=st.sampled_from([0.0, 0.3]),
       tw=st.sampled_from([0.0, 1.0]), seed=st.integers(0, 10_000),
       form=st.sampled_from(["ijspeert2013", "perk2022"]))
def test_the_cached_factored_fit_is_the_regularized_least_squares_solution(n: int, n_basis: int, vw: float,
                                                                           tw: float, seed: int, form: str) -> None:
    """The trajectory fit solves with a cached Cholesky factor: its weights are those of the normal equations built
    from the rollout operator directly, on a first fit (cache cold) and on a second demonstration (cache warm)."""
    from aeroprim.primitives import clear_operator_cache, rollout_operator

    p = DMPParams(n_basis=min(n_basis, n), formulation=form)  # type: ignore[arg-type]
    t = np.linspace(0.0, 2.0, n)
    rng = np.random.default_rng(seed)
    clear_operator_cache()
    for _ in range(2):
        y = np.cumsum(rng.normal(size=(n, 2)), axis=0) * 0.01
        fit = fit_dmp(t, y, params=p, velocity_weight=vw, terminal_weight=tw, evaluate=False)
        op, b = rollout_operator(2.0, p, t=t), p.n_basis
        fixed = np.stack([y[0] - y[-1], np.zeros(2), y[-1]])
        rows, target = [op.stacked[:n, :b]], [y - op.stacked[:n, b:] @ fixed]
        yd = np.gradient(y, t[1] - t[0], axis=0, edge_order=2)
        if vw > 0:
            rows.append(vw * op.stacked[n:2 * n, :b])
            target.append(vw * (yd - op.stacked[n:2 * n, b:] @ fixed))
        if tw > 0:
            k = np.sqrt(n) * tw
            end = np.vstack([op.stacked[n - 1], 2.0 * op.stacked[2 * n - 1]])
            rows.append(k * end[:, :b])
            target.append(k * (np.stack([y[-1], np.zeros(2)]) - end[:, b:] @ fixed))
        a, rhs = np.vstack(rows), np.vstack(target)
        gram = a.T @ a
        gram[np.diag_indices(b)] += p.ridge * np.trace(gram) / b
        want = np.linalg.solve(gram, a.T @ rhs).T
        scale = max(1.0, float(np.abs(want).max()))
        np.testing.assert_allclose(fit.dmp.weights, want, rtol=0, atol=1e-7 * scale)


@settings(max_examples=40, deadline=None)
@given(n=st.integers(3, 400), dims=st.integers(1, 4), step=st.floats(1e-4, 0.5), seed=st.integers(0, 10_000))
def test_the_uniform_grid_derivative_is_numpys_gradient_bit_for_bit(n: int, dims: int, step: float,
                                                                    seed: int) -> None:
    """The fit's finite differences on a uniform grid are written out; they equal ``np.gradient`` exactly."""
    from aeroprim.primitives._fit import _derivative

    y = np.random.default_rng(seed).normal(size=(n, dims))
    t = np.arange(n) * step
    np.testing.assert_array_equal(_derivative(y, t, step), np.gradient(y, step, axis=0, edge_order=2))
