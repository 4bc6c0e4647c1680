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
