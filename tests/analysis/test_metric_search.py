"""Metric search by SDP and the Jordan metric: known best rates, verified LMIs, refusals."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aeroprim import NotCertifiedError
from aeroprim.analysis import certify_linear, find_metric, jordan_metric, matrix_measure
from aeroprim.analysis._metric_search import spectral_rate_bound

TRI = np.array([[-1.0, 5.0, 3.0], [0.0, -2.0, 7.0], [0.0, 0.0, -0.5]])
DMP = np.array([[0.0, 1.0], [-156.25, -25.0]])  # alpha_z = 25, beta_z = 6.25, tau = 1


def test_triangular_best_rate_is_minus_largest_eigenvalue() -> None:
    res = find_metric(TRI, kappa=1e6, tol=1e-4)
    assert res.upper_bound == pytest.approx(0.5)
    assert res.identity_rate < 0  # the identity metric fails
    assert 0.5 * (1 - 2e-3) <= res.rate <= 0.5 + 1e-9
    assert res.condition_number <= 1e6 * (1 + 1e-6)
    # the LMI holds with the achieved rate, checked independently of the solver
    lmi = TRI.T @ res.metric + res.metric @ TRI + 2 * res.rate * res.metric
    assert np.max(np.linalg.eigvalsh(lmi)) <= 1e-7 * np.max(np.abs(res.metric))
    jm = certify_linear(TRI, metric="jordan")
    assert jm.rate == pytest.approx(0.5, rel=0.011)


def test_common_metric_for_many_jacobians() -> None:
    rng = np.random.default_rng(5)
    base = np.array([[-1.0, 3.0], [-3.0, -1.0]])
    samples = base + 0.3 * rng.standard_normal((40, 2, 2))
    res = find_metric(samples, kappa=100.0)
    assert res.rate <= spectral_rate_bound(samples) + 1e-12
    assert res.rate >= res.identity_rate
    assert res.rate == pytest.approx(-np.max(matrix_measure(samples, 2, res.metric)))


def test_kappa_one_is_the_identity_and_rate_grows_with_kappa() -> None:
    assert find_metric(DMP, kappa=1.0).rate == pytest.approx(-matrix_measure(DMP, 2))
    rates = [find_metric(DMP, kappa=k).rate for k in (10.0, 1e2, 1e3, 1e4)]
    assert all(b >= a - 1e-6 for a, b in itertools.pairwise(rates))
    assert rates[-1] < 12.5


def test_sdp_matches_jordan_at_equal_condition_number() -> None:
    """Two independent routes: the scaled Jordan metric with scale s has cond s^2; the SDP with kappa = s^2
    (optimal among such metrics) must do at least as well, and here equals it."""
    jm = jordan_metric(DMP, scale=100.0)
    assert jm.condition_number == pytest.approx(1e4, rel=1e-6)
    sdp = find_metric(DMP, kappa=jm.condition_number * (1 + 1e-9), tol=1e-5)
    assert sdp.rate >= jm.rate - 2e-3
    assert sdp.rate == pytest.approx(jm.rate, abs=5e-3)


def test_unstable_jacobian_is_never_certified() -> None:
    unstable = np.array([[0.1, 1.0], [0.0, -1.0]])
    res = find_metric(unstable, kappa=1e6)
    assert not res.contracting and res.rate <= 0
    with pytest.raises(NotCertifiedError, match="no constant metric"):
        find_metric(unstable, require=True)
    for metric in ("auto", "identity", "search", "jordan"):
        cert = certify_linear(unstable, metric=metric)
        assert not cert.contracting
    with pytest.raises(NotCertifiedError):
        certify_linear(unstable, require=True)
    with pytest.raises(NotCertifiedError, match="Hurwitz"):
        jordan_metric(unstable)


def test_jordan_complex_pair_is_exact_at_scale_one() -> None:
    rot = np.array([[-1.0, -4.0], [4.0, -1.0]])
    assert jordan_metric(rot).rate == pytest.approx(1.0)
    skewed = np.array([[-1.0, -9.0], [1.0, -1.0]])  # eigenvalues -1 +- 3i, not normal
    assert matrix_measure(skewed, 2) > 0
    assert jordan_metric(skewed).rate == pytest.approx(1.0)


@settings(max_examples=30)
@given(
    eig=st.lists(st.floats(0.1, 5.0), min_size=3, max_size=3),
    upper=st.lists(st.floats(-3, 3), min_size=3, max_size=3),
    seed=st.integers(0, 2**16),
)
def test_jordan_rate_approaches_spectral_abscissa(eig: list[float], upper: list[float], seed: int) -> None:
    """For A = Q T Q^T (T triangular, random orthogonal Q) the rate rises to min(eig) as the scale grows."""
    t = np.diag(-np.asarray(eig))
    t[0, 1], t[0, 2], t[1, 2] = upper
    q, _ = np.linalg.qr(np.random.default_rng(seed).standard_normal((3, 3)))
    a = q @ t @ q.T
    limit = min(eig)
    rates = [jordan_metric(a, scale=s).rate for s in (1.0, 10.0, 1e3, 1e5)]
    assert all(r <= limit + 1e-8 for r in rates)
    assert rates[-1] == pytest.approx(limit, abs=1e-3 * (1 + max(map(abs, upper))))
    assert rates[2] >= rates[0] - 1e-9


def test_constraint_generation_matches_the_full_sdp() -> None:
    """The subset SDP plus added violators reaches the rate of the SDP with every sample."""
    rng = np.random.default_rng(11)
    base = np.array([[-1.0, 2.0, 0.0], [-2.0, -1.0, 1.0], [0.0, 0.0, -2.0]])
    samples = base + 0.25 * rng.standard_normal((120, 3, 3))
    full = find_metric(samples, kappa=50.0, max_constraints=1000)
    small = find_metric(samples, kappa=50.0, max_constraints=6)
    assert small.rate == pytest.approx(full.rate, abs=5e-3 * max(1.0, abs(full.upper_bound)))
    assert small.rate == pytest.approx(-np.max(matrix_measure(samples, 2, small.metric)))
