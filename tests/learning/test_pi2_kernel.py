"""The fused PI^2 kernel that ``learn`` runs against the equation-by-equation reference functions, its oracle."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from aeroprim.learning import Eq47Cost, LinearRoller, PI2Settings, ViaPointCost, learn, noise_schedule
from aeroprim.learning._costs import as_cost, as_terms
from aeroprim.learning._kernel import UpdateKernel
from aeroprim.learning._pi2 import control_costs, cost_to_go, pi2_update, probabilities, time_weights
from aeroprim.primitives import DMP, DMPParams, fit_dmp


@st.composite
def problems(draw: st.DrawFn) -> dict[str, np.ndarray | float | bool]:
    """One update's inputs: shapes K, D, B, n drawn small, values from a seeded generator."""
    k, d, b, n = (draw(st.integers(lo, hi)) for lo, hi in ((2, 7), (1, 3), (2, 6), (2, 12)))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    psi = np.exp(-rng.uniform(0.0, 5.0, size=(n, b)))
    return {
        "theta": rng.normal(size=(d, b)) * 10.0,
        "eps": rng.normal(size=(k, d, b)),
        "g": psi / psi.sum(axis=1, keepdims=True) * rng.uniform(0.1, 1.0, size=(n, 1)),
        "psi": psi,
        "running": rng.uniform(0.0, 10.0, size=(k, n)),
        "terminal": rng.uniform(0.0, 100.0, size=k),
        "step_weights": np.full(n, 0.01),
        "r": draw(st.sampled_from([0.0, 0.5, 2.0])),
        "h": draw(st.sampled_from([1.0, 10.0])),
        "weighting": draw(st.booleans()),
    }


@given(problems())
def test_the_fused_kernel_computes_the_reference_equations(p: dict) -> None:
    kern = UpdateKernel.build(p["g"], p["psi"], p["step_weights"], p["r"], p["h"], p["weighting"])
    g_eps = kern.project(p["eps"])
    s, total = kern.cost_to_go(p["theta"], g_eps, p["running"], p["terminal"])
    control = control_costs(p["theta"], p["eps"], p["g"], p["r"], p["step_weights"])
    s_ref = cost_to_go(p["running"], p["terminal"], control)  # eq. 19
    np.testing.assert_allclose(s, s_ref, rtol=1e-12, atol=0.0)
    np.testing.assert_array_equal(total, s[:, 0])
    prob = kern.probabilities(s_ref)
    np.testing.assert_allclose(prob, probabilities(s_ref, p["h"]), rtol=1e-12, atol=1e-300)  # eq. 21
    ref_update = pi2_update(p["eps"], prob, p["g"], time_weights(p["psi"], p["weighting"]))  # eqs. 22-23
    np.testing.assert_allclose(kern.update(g_eps, prob), ref_update, rtol=1e-11, atol=1e-14 * np.abs(ref_update).max())


def _replay(dmp: DMP, cost: object, s: PI2Settings, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """``learn``'s loop written with the reference functions: weight history (U+1, D, B) and curve (U+1,)."""
    fn = as_cost(cost)  # type: ignore[arg-type]
    r = fn.control_weight if s.control_weight is None else s.control_weight
    roller = LinearRoller.build(dmp, s.dt)
    g, psi, dt = roller.features, roller.activations, roller.step_weights
    gen = np.random.default_rng(seed)
    sigma0 = np.full(dmp.n_dims, float(s.noise_std))  # type: ignore[arg-type]
    mult = noise_schedule(s)
    k, n_reuse = s.n_rollouts, s.n_reuse
    theta = np.array(dmp.weights)
    history, curve = [], []
    prev_thetas = prev_totals = None

    def costs(batch: np.ndarray) -> np.ndarray:
        traj = roller.roll(batch)
        terms = as_terms(fn(traj), batch.shape[0], roller.n_steps)
        return cost_to_go(terms.running, terms.terminal, control_costs(theta, batch - theta, g, r, dt))

    for u in range(s.n_updates):
        history.append(theta)
        carry = n_reuse if u > 0 and n_reuse > 0 else 0
        new = theta[None] + gen.standard_normal((k - carry, *theta.shape)) * (sigma0 * mult[u])[None, :, None]
        if carry:
            assert prev_thetas is not None and prev_totals is not None
            new = np.concatenate([new, prev_thetas[np.argsort(prev_totals, kind="stable")[:carry]]])
        s_all = costs(np.concatenate([theta[None], new]))
        curve.append(s_all[0, 0])
        p = probabilities(s_all[1:], s.h)
        theta = theta + pi2_update(new - theta, p, g, time_weights(psi, s.time_weighting))
        prev_thetas, prev_totals = new, s_all[1:, 0]
    history.append(theta)
    curve.append(costs(theta[None])[0, 0])
    return np.stack(history), np.array(curve)


@pytest.fixture(scope="module")
def minjerk() -> DMP:
    t = np.linspace(0.0, 1.0, 101)
    return fit_dmp(t, 10 * t**3 - 15 * t**4 + 6 * t**5, params=DMPParams(n_basis=10)).dmp


@pytest.mark.parametrize(
    ("cost", "settings"),
    [
        (ViaPointCost(point=(0.5,), time=0.3, acceleration=1e-4), PI2Settings(n_updates=8, noise_std=50.0)),
        (Eq47Cost(goal=(1.2,)), PI2Settings(n_updates=6, n_rollouts=6, n_reuse=2, noise_std=20.0,
                                              time_weighting=False, annealing="constant")),
    ],
)
def test_learn_runs_the_reference_equations(minjerk: DMP, cost: object, settings: PI2Settings) -> None:
    """Every update of ``learn`` (fused kernel, fused rollouts) equals the reference replay, to rounding."""
    res = learn(minjerk, cost, settings, rng=11)  # type: ignore[arg-type]
    weights, curve = _replay(minjerk, cost, settings, 11)
    scale = float(np.abs(weights).max())
    np.testing.assert_allclose(res.weights, weights, rtol=1e-9, atol=1e-12 * scale)
    np.testing.assert_allclose(res.curve, curve, rtol=1e-9)
    assert not np.allclose(res.weights[-1], res.weights[0])  # it learned something: the replay is not trivial
