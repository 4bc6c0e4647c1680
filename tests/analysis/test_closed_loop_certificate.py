"""The UAV closed loop (input-output linearization, eqs. 43-46) certified along a trajectory, and its tube."""

from __future__ import annotations

import numpy as np

from aeroprim.analysis import certify_closed_loop, closed_loop_field, reachable_tube, validate_tube
from aeroprim.control import Reference, UnicycleIOLGains, UnicycleIOLinearization
from aeroprim.systems import get_system

T = np.linspace(0.0, 10.0, 100)


def _setup():
    system = get_system("uav2d")
    ref = Reference.from_samples(T, np.stack([0.3 * T, 0.5 * np.sin(0.2 * T)], 1), names=("x", "y"))
    ctrl = UnicycleIOLinearization(UnicycleIOLGains(v0=float(np.hypot(0.3, 0.1))))
    return system, ref, ctrl, np.array([0.0, 0.0, np.arctan2(0.1, 0.3)])


def test_finite_difference_jacobian_matches_the_model_in_open_directions() -> None:
    system, ref, ctrl, _ = _setup()
    field = closed_loop_field(system, ctrl, ref, saturate=False)
    x = np.array([[0.1, 0.0, 0.3, 0.3], [0.5, 0.2, -0.2, 0.25]])
    jac = field.jac(x, 1.0)
    # rows of x and y do not involve the controller: d/d(beta, v) of (v cos b, v sin b)
    assert np.allclose(jac[:, 0, 2], -x[:, 3] * np.sin(x[:, 2]), atol=1e-8)
    assert np.allclose(jac[:, 1, 3], np.sin(x[:, 2]), atol=1e-8)
    # the v-row is a = cos b u1 + sin b u2 with u1 = ... - kp1 x - kd1 v cos b: d a / d x = -kp1 cos b
    assert np.allclose(jac[:, 3, 0], -np.cos(x[:, 2]), atol=1e-6)


def test_uav_closed_loop_needs_a_metric_and_gets_one() -> None:
    system, ref, ctrl, x0 = _setup()
    ident = certify_closed_loop(system, ctrl, ref, x0, T, metric="identity")
    assert not ident.certificate.contracting
    res = certify_closed_loop(system, ctrl, ref, x0, T)
    cert = res.certificate
    assert cert.method == "sdp" and cert.contracting and cert.n_states == 4
    assert cert.state_names == ("x", "y", "beta", "v")
    # no constant metric beats the slowest closed-loop eigenvalue along the path (double pole at -1)
    assert 0.5 < cert.rate <= 1.0
    # nearby closed-loop trajectories converge at least at the certified rate (in the metric)
    rng = np.random.default_rng(0)
    starts = res.x[0] + 0.01 * rng.standard_normal((50, 4))
    from aeroprim.analysis._integrate import simulate_batch

    xs = simulate_batch(res.field.f, T, starts)
    d = np.linalg.norm((xs - res.x) @ cert.transform.T, axis=-1)
    assert np.all(d[:, -1] <= d[:, 0] * np.exp(-cert.rate * T[-1]) * 1.05)


def test_uav_tube_sound_under_monte_carlo() -> None:
    system, ref, ctrl, x0 = _setup()
    res = certify_closed_loop(system, ctrl, ref, x0, T)
    field = res.field
    lo, hi = res.x[0] - 0.002, res.x[0] + 0.002
    tube = reachable_tube(
        field.f, field.jac, T[:51], lo, hi, method="matrix-measure", metric=res.certificate.metric, rng=0
    )
    check = validate_tube(tube, field.f, n_trajectories=1000, rng=1)
    assert check.sound
    # the metric's condition number (sqrt ~ 18) makes the box tube conservative but bounded
    assert tube.radius[-1].max() < 0.05
    assert 1.0 <= check.median_tightness < 50.0


def test_validate_tube_over_the_whole_reference_finds_none_outside() -> None:
    """Over t in [0, 10] the RK4 used to accumulate stage times and evaluate the last stage at
    t = 10.000000000000002, past the reference's end (where y' and y'' are zero): all 2016 samples were
    reported outside (max excess ~100). Stage times now come from the grid."""
    system, ref, ctrl, x0 = _setup()
    res = certify_closed_loop(system, ctrl, ref, x0, T)
    field = res.field
    tube = reachable_tube(
        field.f, field.jac, T, res.x[0] - 1e-3, res.x[0] + 1e-3, method="matrix-measure",
        metric=res.certificate.metric, rng=0,
    )
    check = validate_tube(tube, field.f, n_trajectories=2000, rng=1)
    assert check.n_trajectories == 2016 and check.n_outside == 0 and check.max_excess <= 1.0 + 1e-6


def test_integrator_never_evaluates_past_the_grid() -> None:
    from aeroprim.analysis._integrate import simulate_batch

    seen: list[float] = []

    def f(x: np.ndarray, t: float) -> np.ndarray:
        seen.append(t)
        return -x

    grid = np.linspace(0.0, 10.0, 100)
    out = simulate_batch(f, grid, np.ones(1), substeps=7)
    assert max(seen) == grid[-1] and min(seen) == grid[0]
    assert abs(out[-1, 0] - np.exp(-10.0)) < 1e-8


def test_linearization_tube_is_tight_and_sound_on_the_uav_loop() -> None:
    """Box +-1e-3 around the start, t in [0, 10]: the linearization tube is at most 1.5x the sampled hull
    (median over time and states; the growth-bound/matrix-measure tubes are 11x and wider) and no sample,
    integrated by the 3/8 rule (not the tube's RK4), leaves it. The 10^6-sample run is
    benchmarks/bench_tube.py."""
    from aeroprim.analysis import linearization_tube

    system, ref, ctrl, x0 = _setup()
    res = certify_closed_loop(system, ctrl, ref, x0, T)
    field = res.field
    lo, hi = res.x[0] - 1e-3, res.x[0] + 1e-3
    tube = linearization_tube(field.f, field.jac, T, lo, hi)
    assert tube.method == "linearization" and not tube.rigorous
    check = validate_tube(tube, field.f, n_trajectories=2000, rng=1, integrator="rk38")
    assert check.n_trajectories == 2016 and check.n_outside == 0
    assert 1.0 <= check.median_tightness <= 1.5
    # the linear part alone is the exact hull of the linearized image of the box: at t = 0 the tube is the box
    np.testing.assert_allclose(tube.radius[0], 1e-3, rtol=1e-6)
    old = reachable_tube(field.f, field.jac, T, lo, hi, method="matrix-measure", metric=res.certificate.metric,
                         rng=0)
    assert check.median_tightness < 0.5 * validate_tube(old, field.f, n_trajectories=200, rng=1).median_tightness
