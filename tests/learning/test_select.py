"""``best_feasible``: the cheapest noiseless parameter set of a PI^2 run that the vehicle can fly; the velocity
noise of ``aeroprim learn`` moves the velocities by what it says."""

from __future__ import annotations

import numpy as np
import pytest

from aeroprim.learning import Eq47Cost, LinearRoller, PI2Settings, best_feasible, learn
from aeroprim.primitives import DMPParams, fit_dmp, primitive_feasibility


def _reach(duration: float, n_basis: int = 10):  # type: ignore[no-untyped-def]
    t = np.linspace(0.0, duration, 201)
    s = t / duration
    ramp = 10 * s**3 - 15 * s**4 + 6 * s**5
    y = np.stack([ramp, 0.5 * ramp, np.full_like(t, np.arctan2(0.5, 1.0))], axis=1)
    return fit_dmp(t, y, params=DMPParams(n_basis=n_basis), state_names=("x", "y", "beta")).dmp


def test_the_choice_is_the_cheapest_feasible_iterate() -> None:
    # 1.12 m in 4 s along the heading: peak 0.52 m/s, just inside 0.6; eq. 47 without the limits in the cost
    # and with loud exploration, so that some iterates leave the limits.
    dmp = _reach(4.0)
    res = learn(dmp, Eq47Cost(r=0.0), PI2Settings(n_updates=30, noise_std=300.0, annealing="constant"), rng=2)
    sel = best_feasible(res, "uav2d")
    verdicts = np.array([primitive_feasibility(dmp.with_(weights=w), "uav2d").feasible for w in res.weights])
    np.testing.assert_array_equal(sel.feasible, verdicts)  # the batched check agrees with the single one
    assert 0 < verdicts.sum() < verdicts.size  # the run has both kinds
    assert sel.update is not None and sel.dmp is not None and verdicts[sel.update]
    assert sel.cost == res.curve[sel.update] == res.curve[verdicts].min()
    np.testing.assert_array_equal(sel.dmp.weights, res.weights[sel.update])
    assert sel.is_final == (sel.update == res.n_updates)


def test_no_feasible_iterate_gives_none() -> None:
    dmp = _reach(1.0)  # peak 2.1 m/s: far over the limit, and the run cannot fix it in 3 updates
    res = learn(dmp, Eq47Cost(r=0.0), PI2Settings(n_updates=3, noise_std=1.0), rng=0)
    sel = best_feasible(res, "uav2d")
    assert sel.dmp is None and sel.update is None and np.isnan(sel.cost) and not sel.feasible.any()


@pytest.mark.parametrize(("formulation", "n_basis"), [("ijspeert2013", 10), ("ijspeert2013", 30), ("perk2022", 30)])
def test_velocity_noise_moves_the_velocities_by_the_stated_fraction(formulation: str, n_basis: int) -> None:
    t = np.linspace(0.0, 5.0, 251)
    s = t / 5.0
    y = np.stack([1.5 * (10 * s**3 - 15 * s**4 + 6 * s**5), 0.4 * np.sin(np.pi * s)], axis=1)
    dmp = fit_dmp(t, y, params=DMPParams(n_basis=n_basis, formulation=formulation)).dmp  # type: ignore[arg-type]
    settings = PI2Settings(n_updates=1, noise_relative_to="velocity", noise_fraction=0.05)
    sigma = learn(dmp, Eq47Cost(), settings, rng=0).noise[0]
    roller = LinearRoller.build(dmp, settings.dt)
    eps = np.random.default_rng(1).standard_normal((4000, *dmp.weights.shape)) * sigma[None, :, None]
    base = roller.roll(np.asarray(dmp.weights)[None]).yd
    moved = roller.roll(dmp.weights[None] + eps).yd
    assert base is not None and moved is not None
    rms = np.sqrt(np.mean((moved - base) ** 2, axis=(0, 1)))  # over samples and time, per dimension
    speed_scale = np.array([1.5, 0.4]) / 5.0  # each dimension's range over the duration
    np.testing.assert_allclose(rms, 0.05 * speed_scale, rtol=0.05)
