"""Helicopter feedback linearization (eqs. 32-33): exact error dynamics, outer travel loop, saturation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from aeroprim import ValidationError
from aeroprim.control import HelicopterFeedbackLinearization, HelicopterFLGains, Reference, track
from aeroprim.systems import Helicopter3DOF, HelicopterParams, Unicycle2D


def _sine_reference(names, amp, t_end=4.0, n=4001, w=1.5, offset=0.0):
    t = np.linspace(0.0, t_end, n)
    y = offset + amp * np.sin(w * t)
    return Reference(
        t=t,
        y=y[:, None],
        yd=(amp * w * np.cos(w * t))[:, None],
        ydd=(-amp * w * w * np.sin(w * t))[:, None],
        names=names,
    )


@pytest.mark.parametrize("lam", [2.0, 5.0])
def test_pitch_error_decays_critically_at_the_chosen_rate(lam):
    sys = Helicopter3DOF()
    ref = _sine_reference(("alpha",), 0.15)
    e0 = 0.1
    res = track(
        sys, HelicopterFeedbackLinearization(HelicopterFLGains(lambda_alpha=lam)), ref, [e0, 0, 0, 0, 0, 0], dt=1e-3
    )
    # e'' + 2 lam e' + lam^2 e = 0 with e(0) = e0 and e'(0) = 0 - yd(0)
    ed0 = -0.15 * 1.5
    expected = (e0 + (ed0 + lam * e0) * res.t) * np.exp(-lam * res.t)
    np.testing.assert_allclose(res.error[:, 0], expected, atol=2e-4)
    assert np.all(res.x[:, 2] == 0.0)  # roll untouched
    assert res.n_saturated == 0


def test_roll_reference_is_tracked_with_its_own_rate():
    sys = Helicopter3DOF()
    t = np.linspace(0.0, 3.0, 3001)
    ref = Reference(
        t=t, y=np.zeros((t.size, 2)), yd=np.zeros((t.size, 2)), ydd=np.zeros((t.size, 2)), names=("alpha", "phi")
    )
    lam = 6.0
    res = track(
        sys, HelicopterFeedbackLinearization(HelicopterFLGains(lambda_phi=lam)), ref, [0, 0, 0.2, 0, 0, 0], dt=1e-3
    )
    np.testing.assert_allclose(
        res.state("phi"), 0.2 * (1 + lam * res.t) * np.exp(-lam * res.t), atol=5e-4
    )  # sample-and-hold, dt = 1 ms


def test_travel_is_followed_through_roll_within_the_roll_limit():
    sys = Helicopter3DOF()
    t = np.linspace(0.0, 10.0, 1001)
    s = np.clip(t / 6.0, 0, 1)
    gamma = math.radians(40.0) * (10 * s**3 - 15 * s**4 + 6 * s**5)
    ref = Reference.from_samples(t, np.stack([np.zeros_like(t), gamma], axis=1), names=("alpha", "gamma"))
    gains = HelicopterFLGains(phi_max=math.radians(20.0))
    res = track(sys, HelicopterFeedbackLinearization(gains), ref, np.zeros(6), dt=0.005)
    assert res.max_error[1] < math.radians(1.0)
    assert abs(res.error[-1, 1]) < math.radians(0.2)
    assert np.max(np.abs(res.state("phi"))) < math.radians(20.0) * 1.05
    assert res.max_error[0] < math.radians(0.5)  # pitch held while rolling (cos(phi) compensated)


def test_saturation_is_reported_not_hidden():
    sys = Helicopter3DOF(HelicopterParams(v_max=10.5))  # K_f 0.1188 N/V: each motor 0..1.247 N, trim 0.886 N each
    ref = _sine_reference(("alpha",), 0.4, w=3.0)
    res = track(sys, HelicopterFeedbackLinearization(), ref, np.zeros(6), dt=0.01)
    assert res.n_saturated > 0
    assert res.saturation_counts[0] > 0 and res.max_saturation_excess[0] > 0.1
    assert np.all(res.u[:, 0] <= 2 * 0.1188 * 10.5 + 1e-12) and np.all(res.u[:, 0] >= -1e-12)
    assert 0 < res.saturated_fraction < 1
    np.testing.assert_allclose(res.u, res.u_plant)


def test_wrong_model_or_reference_names_are_typed_errors():
    ref = _sine_reference(("gamma",), 0.1)
    with pytest.raises(ValidationError, match="'alpha'"):
        track(Helicopter3DOF(), HelicopterFeedbackLinearization(), ref, np.zeros(6))
    with pytest.raises(ValidationError, match="Helicopter3DOF"):
        HelicopterFeedbackLinearization().policy(Unicycle2D(), ref)
    with pytest.raises(ValidationError, match="phi_max"):
        HelicopterFLGains(phi_max=2.0)
    with pytest.raises(ValidationError, match="unknown"):
        track(Helicopter3DOF(), HelicopterFeedbackLinearization(), _sine_reference(("theta",), 0.1), np.zeros(6))
