"""Reachable tubes: exact on linear decay, sound under Monte Carlo, tightness measured, constraints checked."""

from __future__ import annotations

import numpy as np
import pytest
from _contraction_systems import diag_f, diag_jac, linear_system, pendulum_f, pendulum_jac, pendulum_jac_bounds

from aeroprim import NotCertifiedError, ValidationError
from aeroprim.analysis import (
    StateBox,
    certify_box,
    find_metric,
    pairwise_convergence,
    reachable_tube,
    validate_tube,
)

T = np.linspace(0.0, 3.0, 61)


def test_linear_decay_is_exact_and_disturbance_saturates() -> None:
    f, jac = linear_system(np.diag([-1.0, -2.0]))
    tube = reachable_tube(f, jac, T, [0.9, -0.1], [1.1, 0.1])
    assert np.allclose(tube.radius, 0.1 * np.exp(-np.outer(T, [1.0, 2.0])), rtol=1e-9)
    check = validate_tube(tube, f, n_trajectories=200, rng=0)
    assert check.sound and np.allclose(check.final_tightness, 1.0, rtol=1e-3)
    dist = reachable_tube(f, jac, np.linspace(0, 20, 81), [0, 0], [0, 0], disturbance=[0.5, 0.5])
    assert np.allclose(dist.radius[-1], [0.5, 0.25], rtol=1e-6)  # w / a


def test_growth_bound_sound_under_monte_carlo_with_disturbance() -> None:
    tube = reachable_tube(diag_f, diag_jac, T, [-0.2, 0.3], [0.2, 0.6], disturbance=[0.05, 0.02], rng=1)
    for mode in ("piecewise", "extreme", "constant"):
        check = validate_tube(tube, diag_f, n_trajectories=3000, disturbance=mode, rng=2)
        assert check.sound, (mode, check.max_excess)
        assert check.max_excess <= 1.0 + 1e-6
        assert np.all(check.tightness[1:] >= 1.0 - 1e-9)
    assert 1.0 <= check.median_tightness < 3.0  # reported tightness: tube width / sampled hull width
    rigorous = reachable_tube(diag_f, diag_jac, T, [-0.2, 0.3], [0.2, 0.6], jac_bounds=_diag_bounds)
    sampled = reachable_tube(diag_f, diag_jac, T, [-0.2, 0.3], [0.2, 0.6], rng=1)
    assert rigorous.rigorous and not sampled.rigorous
    assert np.all(rigorous.radius >= sampled.radius - 1e-12)
    assert validate_tube(rigorous, diag_f, n_trajectories=2000, rng=5).sound


def _diag_bounds(lo: np.ndarray, hi: np.ndarray, t0: float, t1: float) -> tuple[np.ndarray, np.ndarray]:
    """Interval enclosure of diag_jac over a box: cos over [lo2, hi2] and -0.4 x1."""
    grid = np.linspace(lo[1], hi[1], 257)
    pad = (hi[1] - lo[1]) / 256
    c = np.cos(grid)
    jl = np.array([[-2.0, 0.5 * (c.min() - pad)], [-0.4 * hi[0], -1.0]])
    jh = np.array([[-2.0, 0.5 * (c.max() + pad)], [-0.4 * lo[0], -1.0]])
    return jl, jh


def test_pendulum_matrix_measure_tube_with_found_metric() -> None:
    """Oscillatory dynamics defeat the component-wise bound; the metric-weighted measure is tight."""
    lo, hi = np.array([0.2, -0.1]), np.array([0.3, 0.1])
    metric = find_metric(pendulum_jac(np.stack([np.linspace(-0.5, 0.5, 21), np.zeros(21)], -1), 0.0)).metric
    tube = reachable_tube(
        pendulum_f, pendulum_jac, T, lo, hi, method="matrix-measure", metric=metric, jac_bounds=pendulum_jac_bounds
    )
    assert tube.rigorous and tube.radius[-1].max() < tube.radius[0].max()
    check = validate_tube(tube, pendulum_f, n_trajectories=3000, rng=3)
    assert check.sound
    assert check.median_tightness < 5.0
    growth = reachable_tube(pendulum_f, pendulum_jac, T, lo, hi)
    assert growth.radius[-1].max() > 10 * tube.radius[-1].max()


def test_constraints_envelope_and_obstacles() -> None:
    tube = reachable_tube(diag_f, diag_jac, T, [-0.2, 0.3], [0.2, 0.6])
    env = StateBox([-1.0, -1.0], [1.0, 1.0], name="envelope")
    ok = tube.check(envelope=env, obstacles=[StateBox([2.0], [3.0], dims=(1,), name="wall")])
    assert ok.safe and ok.envelope_margin > 0 and ok.obstacle_clearance[0] > 0 and ok.first_violation_time is None
    # the reference settles near x2 = 0.5: an obstacle there is met, an envelope below it is left
    hit = tube.check(obstacles=[StateBox([0.45], [0.55], dims=(1,), name="post")])
    assert not hit.safe and hit.obstacle_clearance[0] <= 0 and "post" in hit.violations[0]
    low = tube.check(envelope=StateBox([-np.inf], [0.4], dims=(1,)))
    assert not low.safe and low.envelope_margin < 0 and low.first_violation_time is not None


def test_unstable_tube_grows_and_finite_escape_is_refused() -> None:
    f, jac = linear_system(np.array([[0.5, 0.0], [0.0, -1.0]]))
    tube = reachable_tube(f, jac, T, [-0.1, -0.1], [0.1, 0.1])
    assert tube.radius[-1, 0] == pytest.approx(0.1 * np.exp(1.5), rel=1e-9)
    assert not tube.check(envelope=StateBox([-0.3], [0.3])).safe

    def blow(x: np.ndarray, t: float) -> np.ndarray:
        return x**2

    def blow_jac(x: np.ndarray, t: float) -> np.ndarray:
        return (2 * x)[..., None]

    with pytest.raises(NotCertifiedError, match="grows without bound"):
        reachable_tube(blow, blow_jac, np.linspace(0, 0.95, 20), [1.0], [1.1], max_tries=10)


def test_pairs_converge_at_least_at_the_certified_rate() -> None:
    cert = certify_box(pendulum_jac, [-0.5, -1.0], [0.5, 1.0], n_per_dim=15, jac_bounds=pendulum_jac_bounds)
    assert cert.contracting and cert.rigorous
    rng = np.random.default_rng(4)
    a = rng.uniform(-0.2, 0.2, (300, 2))  # energy keeps these inside the certified box
    b = rng.uniform(-0.2, 0.2, (300, 2))
    pairs = pairwise_convergence(pendulum_f, cert, np.linspace(0, 6, 301), a, b)
    assert pairs.worst_ratio <= 1.0 + 1e-6
    assert np.all(pairs.observed_rate >= cert.rate - 1e-6)


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        ({"substeps": 0}, "substeps: expected an integer >= 1, got 0"),
        ({"substeps": 2.5}, "substeps: expected an integer, got 2.5"),
        ({"inflate": "wide"}, "inflate: expected a number, got str"),
        ({"inflate": float("nan")}, "inflate: expected a finite number"),
        ({"inflate": 1.0}, "inflate: expected a factor > 1, got 1.0"),
    ],
)
def test_bad_integration_and_widening_settings_are_refused_by_name(kw: dict, match: str) -> None:
    f, jac = linear_system(np.diag([-1.0, -2.0]))
    with pytest.raises(ValidationError, match=match):
        reachable_tube(f, jac, T, [0.9, -0.1], [1.1, 0.1], **kw)


def test_linearization_tube_on_a_damped_pendulum_is_sound_and_split_tightens_it() -> None:
    """x'' = -sin(x) - x' from a box of +-0.2 rad: the remainder bound is visible; cutting the box into
    3 x 3 parts shrinks it (like 1/split^2) and every tube stays sound under 2000 samples integrated by the
    3/8 rule."""
    from aeroprim.analysis import linearization_tube

    def f(x: np.ndarray, _t: float) -> np.ndarray:
        return np.stack([x[..., 1], -np.sin(x[..., 0]) - x[..., 1]], axis=-1)

    def jac(x: np.ndarray, _t: float) -> np.ndarray:
        out = np.zeros((*x.shape[:-1], 2, 2))
        out[..., 0, 1] = 1.0
        out[..., 1, 0] = -np.cos(x[..., 0])
        out[..., 1, 1] = -1.0
        return out

    t = np.linspace(0.0, 5.0, 51)
    lo, hi = np.array([0.8, -0.2]), np.array([1.2, 0.2])
    whole = linearization_tube(f, jac, t, lo, hi)
    parts = linearization_tube(f, jac, t, lo, hi, split=3)
    for tube in (whole, parts):
        check = validate_tube(tube, f, n_trajectories=2000, rng=2, integrator="rk38")
        assert check.n_outside == 0 and check.median_tightness >= 1.0
    assert np.all(parts.radius[1:] <= whole.radius[1:] * (1 + 1e-9))
    assert validate_tube(parts, f, n_trajectories=500, rng=3).median_tightness < validate_tube(
        whole, f, n_trajectories=500, rng=3).median_tightness


def test_linearization_tube_refuses_a_blow_up() -> None:
    """x' = x^2 from [1, 1.1] escapes to infinity before t = 1/1.1: no enclosure closes, a typed error."""
    from aeroprim import NotCertifiedError
    from aeroprim.analysis import linearization_tube

    with pytest.raises(NotCertifiedError, match="does not close"):
        linearization_tube(lambda x, _t: x**2, lambda x, _t: (2 * x)[..., None], np.linspace(0, 0.95, 20),
                           [1.0], [1.1], max_tries=10)
