"""The DMP transformation system's certificate (identity fails, Jordan certifies 12.5 in the limit) and B.4."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from aeroprim import IncompatibleError, NotCertifiedError
from aeroprim.analysis import (
    certify_dmp,
    certify_linear,
    combine_certificates,
    dmp_jacobian,
    jordan_metric,
    matrix_measure,
)
from aeroprim.analysis._verify import MAX_CONDITION, verify_metric
from aeroprim.primitives import DMPParams, combine_parallel, fit_dmp


def _demo_dmp(goal_shift: float = 0.0):
    t = np.linspace(0.0, 1.0, 201)
    y = np.stack([np.sin(np.pi * t) + goal_shift * t, t**2 * (1 + goal_shift)], axis=1)
    return fit_dmp(t, y, params=DMPParams(n_basis=20)).dmp


def test_jacobian_is_critically_damped_and_defective() -> None:
    a = dmp_jacobian(25.0)
    assert np.allclose(a, [[0.0, 1.0], [-156.25, -25.0]])
    assert np.allclose(np.linalg.eigvals(a), -12.5, atol=1e-6)
    assert np.linalg.matrix_rank(a + 12.5 * np.eye(2)) == 1  # one Jordan block


def test_identity_metric_fails() -> None:
    assert matrix_measure(dmp_jacobian(25.0), 2) > 0
    cert = certify_dmp(alpha_z=25.0, metric="identity")
    assert not cert.contracting and "identity metric fails" in cert.notes
    with pytest.raises(NotCertifiedError):
        certify_dmp(alpha_z=25.0, metric="identity", require=True)


def _chain_condition(alpha_z: float, scale: float) -> float:
    """cond(M) = cond(V)^2 for V = [[1, 0], [-alpha_z/2, c]], c = alpha_z/s, from ||V||_F and det V."""
    c = alpha_z / scale
    f = 1.0 + alpha_z**2 / 4.0 + c**2
    root = np.sqrt(f * f - 4.0 * c * c)
    return float((f + root) / (f - root))


@pytest.mark.parametrize("scale", [10.0, 100.0, 1e3, 1e4])
def test_jordan_rate_closed_form(scale: float) -> None:
    """rate(s) = (alpha_z/(2 tau)) (1 - 1/s) for the closed-form Jordan chain; cond(M) from V's singular values.

    A metric past cond(M) = 1e8 (s = 1e4) is still reported, but not as rigorous."""
    cert = certify_dmp(alpha_z=25.0, scale=scale)
    assert cert.contracting and cert.method == "dmp-jordan" and cert.subject == "transformation_system"
    assert cert.rate == pytest.approx(12.5 * (1.0 - 1.0 / scale), rel=1e-9)
    assert cert.condition_number == pytest.approx(_chain_condition(25.0, scale), rel=1e-6)
    assert cert.rigorous == (cert.condition_number <= MAX_CONDITION)
    assert cert.rigorous == (scale < 1e4)
    if not cert.rigorous:
        assert "not rigorous: cond(M)" in cert.notes


@pytest.mark.parametrize("alpha_z", [10.0, 25.0, 50.0])
def test_every_tau_gives_a_verified_well_conditioned_certificate(alpha_z: float) -> None:
    """Over tau in [0.1, 10] (991 values) no certificate is marked rigorous with cond(M) > 1e8, and each
    re-verified rate (generalized symmetric eigenproblem in M) is within 1e-6 of the reported one. On main at
    d217f3f the Schur route returned cond(M) ~ 1e18 "rigorous" certificates for 298 of these taus."""
    for tau in np.linspace(0.1, 10.0, 991):
        cert = certify_dmp(alpha_z=alpha_z, tau=float(tau))
        assert cert.rigorous, (tau, cert.notes)
        assert cert.condition_number <= MAX_CONDITION
        assert abs(cert.verified_rate - cert.rate) <= 1e-6 * cert.rate
        independent = verify_metric(dmp_jacobian(alpha_z, tau=float(tau)), cert.metric[:2, :2], cert.rate)
        assert independent.passed and independent.rate == pytest.approx(cert.rate, rel=1e-6)
        assert 0.99 * alpha_z / (2 * tau) * (1 - 1e-9) <= cert.rate < alpha_z / (2 * tau)


@given(
    alpha_z=st.sampled_from([10.0, 25.0, 50.0]),
    tau=st.floats(0.1, 10.0),
    damping=st.floats(0.5, 2.0),
)
def test_generic_jordan_metric_is_verified_or_not_rigorous(alpha_z: float, tau: float, damping: float) -> None:
    """The generic Schur/Jordan route (certify_linear, metric='jordan') on a DMP Jacobian of any damping: a
    certificate marked rigorous has cond(M) <= 1e8 and a rate that re-verifies to 1e-6."""
    a = dmp_jacobian(alpha_z, beta_z=damping * alpha_z / 4.0, tau=tau)
    cert = certify_linear(a, metric="jordan")
    if cert.rigorous:
        assert cert.condition_number <= MAX_CONDITION
        assert abs(cert.verified_rate - cert.rate) <= 1e-6 * abs(cert.rate)
    dmp_cert = certify_dmp(alpha_z=alpha_z, beta_z=damping * alpha_z / 4.0, tau=tau)
    assert dmp_cert.rigorous and dmp_cert.condition_number <= MAX_CONDITION
    limit = -float(np.max(np.linalg.eigvals(a).real))
    assert 0.98 * limit <= dmp_cert.rate <= limit * (1 + 1e-9)


def test_spurious_schur_block_is_split() -> None:
    """tau = 0.37: LAPACK returns a rounding-level 2x2 block for the double eigenvalue; the generic route
    used to balance it by ~1e9 (cond(M) ~ 1e18, rate = the limit 33.78 to 1e-8, marked rigorous)."""
    cert = certify_linear(dmp_jacobian(25.0, tau=0.37), metric="jordan")
    assert cert.rigorous and cert.condition_number < 1e8
    assert cert.rate < 25.0 / (2 * 0.37)


def test_ill_conditioned_given_metric_is_not_rigorous() -> None:
    a = np.array([[-1.0, 0.0], [0.0, -2.0]])
    cert = certify_linear(a, metric=np.diag([1.0, 1e10]))
    assert cert.contracting and not cert.rigorous and "cond(M)" in cert.notes
    assert certify_linear(a, metric=np.diag([1.0, 10.0])).rigorous


def test_rate_tends_to_alpha_over_two_tau() -> None:
    rates = [certify_dmp(alpha_z=25.0, scale=s).rate for s in (1e2, 1e4, 1e6)]
    assert rates[0] < rates[1] < rates[2] < 12.5
    assert rates[-1] == pytest.approx(12.5, abs=1e-3)
    auto = certify_dmp(alpha_z=25.0)
    assert 0.99 * 12.5 <= auto.rate < 12.5
    assert certify_dmp(alpha_z=25.0, tau=2.0, scale=1e6).rate == pytest.approx(6.25, abs=1e-3)
    assert jordan_metric(dmp_jacobian(25.0)).limit_rate == pytest.approx(12.5)


def test_fitted_dmp_certificate_and_rollout_convergence() -> None:
    """Two rollouts differing in start velocity differ by a solution of the homogeneous system, which the
    certificate bounds: ||Theta (d(t))|| <= exp(-rate t) ||Theta d(0)|| with state (y, z = tau y')."""
    dmp = _demo_dmp()
    cert = certify_dmp(dmp, scale=50.0)
    assert cert.n_states == 2 * dmp.n_dims and cert.state_names[:2] == (dmp.state_names[0], f"{dmp.state_names[0]}_z")
    assert cert.rate == pytest.approx(12.5 * (1.0 - 1.0 / 50.0))
    a = dmp.rollout(dt=0.002, start_velocity=[0.0, 0.0])
    b = dmp.rollout(dt=0.002, start_velocity=[3.0, -2.0])
    tau = dmp.duration
    diff = np.stack([b.y - a.y, tau * (b.yd - a.yd)], axis=-1).reshape(a.t.size, -1)  # (y0, z0, y1, z1)
    dist = np.linalg.norm(diff @ cert.transform.T, axis=1)
    assert np.all(dist <= dist[0] * np.exp(-cert.rate * a.t) * (1 + 1e-6) + 1e-9)


def test_combination_rule_b4() -> None:
    d1, d2 = _demo_dmp(0.0), _demo_dmp(0.5)
    c1, c2 = certify_dmp(d1, scale=100.0), certify_dmp(d2, scale=100.0)
    combined = combine_certificates([c1, c2], alpha=[0.3, 0.7])
    assert combined.contracting and combined.method == "combination"
    assert combined.rate == pytest.approx(min(c1.rate, c2.rate))
    # the combined primitive (eq. 25) has the same transformation system, certified directly too
    direct = certify_dmp(combine_parallel([d1, d2], [0.3, 0.7]), scale=100.0)
    assert direct.rate == pytest.approx(combined.rate)
    other = certify_dmp(d1, scale=10.0)
    with pytest.raises(IncompatibleError, match="same metric"):
        combine_certificates([c1, other])
    failing = certify_dmp(d1, metric="identity")
    with pytest.raises(IncompatibleError, match="contracting"):
        combine_certificates([failing, failing])
    with pytest.raises(IncompatibleError, match="weights"):
        combine_certificates([c1, c2], alpha=[1.0])


small = arrays(np.float64, (3, 3), elements=st.floats(-3, 3, allow_nan=False))


@given(a1=small, a2=small, a3=small, w=st.lists(st.floats(0.05, 1.0), min_size=3, max_size=3))
def test_combined_jacobian_measure_is_at_most_the_worst(a1, a2, a3, w) -> None:
    """mu_M(sum alpha_i J_i) <= max_i mu_M(J_i) for any common metric and convex weights."""
    alpha = np.asarray(w) / np.sum(w)
    theta = np.array([[1.0, 0.4, -0.2], [0.0, 2.0, 0.1], [0.0, 0.0, 0.7]])
    m = theta.T @ theta
    combined = alpha[0] * a1 + alpha[1] * a2 + alpha[2] * a3
    worst = max(matrix_measure(x, 2, m) for x in (a1, a2, a3))
    assert matrix_measure(combined, 2, m) <= worst + 1e-9
    certs = [certify_linear(x - (worst + 1.0) * np.eye(3), metric=m) for x in (a1, a2, a3)]
    assert combine_certificates(certs, alpha).rate == pytest.approx(min(c.rate for c in certs))
