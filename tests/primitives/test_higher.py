"""Jerk and snap in closed form against finite differences of the primitive's own exact rollout."""

from __future__ import annotations

import numpy as np
import pytest

from aeroprim.primitives import DMPParams, fit_dmp, forcing_derivatives, rollout_flat


def _demo_dmp(formulation: str, n_basis: int = 15):
    t = np.linspace(0.0, 2.0, 401)
    y = np.stack([np.sin(1.5 * t) + 0.3 * t, 1.0 - np.cos(t), 0.5 * t**2 - 0.1 * t**3, 0.4 * np.sin(2 * t)], axis=1)
    return fit_dmp(t, y, params=DMPParams(n_basis=n_basis, formulation=formulation)).dmp  # type: ignore[arg-type]


def _richardson(ydd: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """Fourth-order central differences of ydd (grid step h): its first and second derivatives at [2:-2]."""
    d1 = (-ydd[4:] + 8 * ydd[3:-1] - 8 * ydd[1:-3] + ydd[:-4]) / (12 * h)
    d2 = (-ydd[4:] + 16 * ydd[3:-1] - 30 * ydd[2:-2] + 16 * ydd[1:-3] - ydd[:-4]) / (12 * h * h)
    return d1, d2


@pytest.mark.parametrize("formulation", ["ijspeert2013", "perk2022"])
@pytest.mark.parametrize("retarget", [False, True])
def test_jerk_and_snap_match_finite_differences_of_the_exact_rollout(formulation, retarget):
    dmp = _demo_dmp(formulation)
    kw = {"goal": dmp.goal + np.array([0.5, -0.3, 0.2, 0.1]), "duration": 2.5} if retarget else {}
    h = 5e-4
    fr = rollout_flat(dmp, h, t_end=3.0, **kw)
    jerk_fd, snap_fd = _richardson(fr.ydd, h)
    # The differences' truncation error is O(h^4) (measured: it falls 16x per halving of h, so the closed form
    # is what they converge to); at this h it is ~1e-9 of the jerk's scale and ~1e-8 of the snap's.
    assert np.abs(fr.yddd[2:-2] - jerk_fd).max() < 1e-7 * np.abs(fr.yddd).max()
    assert np.abs(fr.ydddd[2:-2] - snap_fd).max() < 1e-6 * np.abs(fr.ydddd).max()
    # and the lower derivatives are the rollout's own, which is consistent with differentiating y
    vel_fd = (fr.y[2:] - fr.y[:-2]) / (2 * h)
    np.testing.assert_allclose(vel_fd, fr.yd[1:-1], atol=1e-4 * np.abs(fr.yd).max())


@pytest.mark.parametrize("formulation", ["ijspeert2013", "perk2022"])
def test_forcing_jets_are_the_rollouts_forcing_and_its_derivatives(formulation):
    dmp = _demo_dmp(formulation)
    h = 5e-4
    ro = dmp.rollout(h)
    f = forcing_derivatives(dmp, ro.t)
    np.testing.assert_allclose(f[0], ro.forcing, rtol=1e-12, atol=1e-12 * np.abs(ro.forcing).max())
    for k in (1, 2, 3):
        fd, _ = _richardson(f[k - 1], h)
        assert np.abs(f[k][2:-2] - fd).max() < 1e-6 * np.abs(f[k]).max()


def test_a_straight_line_has_the_analytic_derivatives_of_a_critically_damped_system():
    """Zero weights: ``y = g + (y0 - g)(1 + a t) e^{-a t}`` with ``a = alpha_z / (2 tau)``; jerk and snap exact."""
    from aeroprim.primitives import DMP

    p = DMPParams(n_basis=5)
    dmp = DMP(weights=np.zeros((1, 5)), start=np.array([0.0]), goal=np.array([2.0]), duration=1.0, params=p)
    fr = rollout_flat(dmp, 0.01)
    a = p.alpha_z / 2.0
    t = fr.t
    e = np.exp(-a * t)
    # y - g = -2 (1 + a t) e: derivatives -2 e (-a^2 t), then -2 a^2 e (a t - 1), -2 a^3 e (2 - a t) ...
    np.testing.assert_allclose(fr.yd[:, 0], 2 * a * a * t * e, atol=1e-10)
    np.testing.assert_allclose(fr.yddd[:, 0], -2 * a**3 * e * (2 - a * t), rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(fr.ydddd[:, 0], -2 * a**4 * e * (a * t - 3), rtol=1e-9, atol=1e-9)
