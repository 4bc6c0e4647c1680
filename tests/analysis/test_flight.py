"""Certify what flies: vehicle + controller tracking a primitive's rollout (analysis/_flight.py, _diagnose.py)."""

from __future__ import annotations

import numpy as np
import pytest

from aeroprim import IncompatibleError, NotCertifiedError
from aeroprim.analysis import certify_closed_loop, certify_flight
from aeroprim.control import Reference, UnicycleIOLGains, UnicycleIOLinearization
from aeroprim.primitives import DMPParams, fit_dmp
from aeroprim.systems import get_system

T = np.linspace(0.0, 10.0, 100)


def _pitch_travel_primitive(amp_deg: float):
    t = np.linspace(0.0, 8.0, 401)
    s = t / 4.0
    shape = np.where(s < 1.0, 10 * s**3 - 15 * s**4 + 6 * s**5, 1.0)
    y = np.radians(np.stack([amp_deg * shape, amp_deg * shape], 1))
    return fit_dmp(t, y, params=DMPParams(n_basis=20), state_names=["alpha", "gamma"], units=["rad", "rad"]).dmp


def test_gentle_helicopter_flight_is_certified_as_a_closed_loop() -> None:
    """A 2 deg pitch-and-travel primitive flown by feedback linearization contracts along its rollout; the
    certificate says it is the closed loop's and its rate is re-verified from the metric."""
    res = certify_flight(_pitch_travel_primitive(2.0), "helicopter")
    cert = res.certificate
    assert cert.subject == "closed_loop" and cert.contracting and res.why_not == ""
    assert cert.n_states == 6 and cert.region == "trajectory" and cert.t_span == (0.0, 8.0)
    assert abs(cert.verified_rate - cert.sampled_rate) <= 1e-6 * abs(cert.sampled_rate)
    # no constant metric beats the slowest closed-loop pole (the travel loop's lambda_gamma = 1 double pole)
    assert 0.0 < cert.rate <= 1.0 + 1e-9


def test_figure4_flight_fails_and_says_where() -> None:
    """The Figure 4 primitive is not certified as flown: the diagnosis gives the times and the cause."""
    from aeroprim.experiments import figure4_helicopter

    res = certify_flight(figure4_helicopter().combined, "helicopter")
    assert not res.certificate.contracting
    assert res.why_not.startswith("not contracting: mu in the metric >= 0 on t in")
    assert "eigenvalue with Re >= 0" in res.why_not and res.why_not in res.certificate.notes
    with pytest.raises(NotCertifiedError, match="not contracting"):
        certify_flight(figure4_helicopter().combined, "helicopter", require=True)


def test_known_contracting_loop_passes_and_a_saturating_one_fails_with_the_reason() -> None:
    system = get_system("uav2d")
    ref = Reference.from_samples(T, np.stack([0.3 * T, 0.5 * np.sin(0.2 * T)], 1), names=("x", "y"))
    x0 = np.array([0.0, 0.0, np.arctan2(0.1, 0.3)])
    ok = certify_closed_loop(system, UnicycleIOLinearization(UnicycleIOLGains(v0=float(np.hypot(0.3, 0.1)))),
                             ref, x0, T)
    assert ok.certificate.contracting and ok.why_not == "" and not ok.diagnosis.saturated.any()
    fast = Reference.from_samples(T, np.stack([0.6 * T, 0.5 * np.sin(0.6 * T)], 1), names=("x", "y"))
    weak = UnicycleIOLinearization(UnicycleIOLGains(v0=float(np.hypot(0.3, 0.1)), a_max=0.05))
    bad = certify_closed_loop(system, weak, fast, x0, T)
    assert not bad.certificate.contracting and bad.diagnosis.saturated[:, 0].all()
    assert "input a saturated at its upper limit 0.05 m/s^2" in bad.why_not


def test_flight_needs_two_dimensions() -> None:
    t = np.linspace(0.0, 1.0, 51)
    dmp = fit_dmp(t, t[:, None] ** 2, params=DMPParams(n_basis=5)).dmp
    with pytest.raises(IncompatibleError, match="at least 2 dimensions"):
        certify_flight(dmp, "uav2d")


def _curve_primitive(duration: float):
    """(x, y, beta) from rest at the origin to (1, 1) along y = x^2, heading along the path, ending at rest."""
    t = np.linspace(0.0, duration, 401)
    s = t / duration
    shape, rate = 10 * s**3 - 15 * s**4 + 6 * s**5, 30 * s**2 * (1 - s) ** 2
    beta = np.arctan2(2 * shape * rate, rate + 1e-12)
    return fit_dmp(t, np.stack([shape, shape**2, beta], 1), params=DMPParams(n_basis=30),
                   state_names=["x", "y", "beta"], units=["m", "m", "rad"]).dmp


def test_uav_flight_is_certified_in_the_io_linearizing_coordinates_while_it_moves() -> None:
    """A slow maneuver from rest to rest under IO linearization: in the coordinates (x, y, v cos b, v sin b) the
    generalized Jacobian is the linear error system [[0, I], [-K_p, -K_d]] (analytic), so the loop contracts at
    up to the double pole's 1 1/s; certified from when the UAV reaches zeta_min to when it slows below it."""
    from aeroprim.analysis import iol_generalized_jacobian

    dmp = _curve_primitive(12.0)
    res = certify_flight(dmp, "uav2d")
    cert = res.certificate
    assert cert.contracting and res.why_not == "" and cert.subject == "closed_loop"
    assert 0.9 < cert.rate <= 1.0 + 1e-9  # no metric beats the slowest pole (-1, double)
    assert cert.state_names == ("x", "y", "v_cos_beta", "v_sin_beta")
    lo, hi = cert.t_span
    assert 0.0 < lo < 3.0 and 9.0 < hi < 12.0  # from rest (v < zeta_min) to rest, not before or after
    v = res.x[:, 3]
    assert np.all(np.abs(v) >= 0.05 - 1e-12) and res.t[0] == pytest.approx(lo) and res.t[-1] == pytest.approx(hi)
    assert "certified on t in" in cert.notes and "Appendix B.2" in cert.notes
    f = iol_generalized_jacobian(res.field)(res.x, res.t)
    a = np.zeros((4, 4))
    a[0, 2] = a[1, 3] = 1.0
    a[2, 0] = a[3, 1] = -1.0  # -k_p
    a[2, 2] = a[3, 3] = -2.0  # -k_d
    np.testing.assert_allclose(f, np.broadcast_to(a, f.shape), atol=1e-5)
    # in the plant's own coordinates no constant metric certifies the same flight (the heading turns ~0.9 rad)
    plant = certify_flight(dmp, "uav2d", span=(lo, hi))
    assert plant.certificate.state_names == ("x", "y", "beta", "v") and not plant.certificate.contracting


def test_a_uav_maneuver_too_fast_for_the_vehicle_says_its_path_turns_beyond_the_limit() -> None:
    """The same path in 3 s turns faster than the 0.785 rad/s limit: the loop saturates and is not certified; the
    reason names the primitive's own path rate (no feedback can follow it) and the way out (a longer duration)."""
    res = certify_flight(_curve_primitive(3.0), "uav2d")
    assert not res.certificate.contracting
    assert "input w saturated at its upper limit 0.7854 rad/s" in res.why_not
    assert "the primitive's own path turns at" in res.why_not and "beyond the turn-rate limit" in res.why_not
    assert "a longer duration slows the path" in res.why_not and res.why_not in res.certificate.notes
    with pytest.raises(NotCertifiedError, match="turn-rate limit"):
        certify_flight(_curve_primitive(3.0), "uav2d", require=True)


def test_the_retime_factor_scales_the_path_into_the_limits() -> None:
    """Temporal scaling by k divides the path's turn rate by k and its acceleration by k^2 (exact for a DMP), and
    fewer samples move faster than zeta_min, so the factor of the 3 s curve is at most 1/k of it after stretching by
    k, and 1 once stretched by the factor itself; the same path in 12 s (certified above) needs no stretch."""
    from aeroprim.analysis import flight_retime_factor

    fast = _curve_primitive(3.0).with_(duration=3.0)
    k = flight_retime_factor(fast)
    assert k > 1.1  # it turns beyond the 0.785 rad/s limit (the test above)
    half = flight_retime_factor(fast.with_(duration=3.0 * 1.05))
    assert 1.0 < half <= k / 1.05 * 1.01  # (1 %: the grid's samples move with the duration)
    assert flight_retime_factor(fast.with_(duration=3.0 * k * 1.02)) == 1.0
    assert flight_retime_factor(_curve_primitive(12.0)) == 1.0


def test_a_uav_that_never_moves_is_refused() -> None:
    t = np.linspace(0.0, 4.0, 101)
    y = np.stack([1e-3 * t / 4, np.zeros_like(t), np.zeros_like(t)], 1)
    dmp = fit_dmp(t, y, params=DMPParams(n_basis=5), state_names=["x", "y", "beta"]).dmp
    with pytest.raises(IncompatibleError, match="never reaches the controller's least speed"):
        certify_flight(dmp, "uav2d")
    with pytest.raises(ValueError, match="span"):
        certify_flight(_pitch_travel_primitive(2.0), "helicopter", span="moving")
