"""The DMP as the controller (eq. 28): the closed loop is the DMP, contracting at alpha_z / (2 tau)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from aeroprim import ValidationError
from aeroprim.control import (
    DMPController,
    HelicopterFeedbackLinearization,
    HelicopterFLGains,
    Reference,
    track,
)
from aeroprim.primitives import DMPParams, fit_dmp
from aeroprim.systems import Helicopter3DOF, HelicopterParams, Unicycle2D


def _pitch_dmp(tau=2.0):
    t = np.linspace(0.0, tau, 201)
    s = t / tau
    y = math.radians(-5.7) + math.radians(19.4) * (10 * s**3 - 15 * s**4 + 6 * s**5)
    return fit_dmp(t, y[:, None], params=DMPParams(n_basis=30), state_names=["alpha"]).dmp


def test_gains_are_the_dmp_spring_and_damper():
    dmp = _pitch_dmp(tau=2.0)
    ctrl = DMPController.from_dmp(dmp)
    assert ctrl.stiffness == pytest.approx(25.0 * 6.25 / 4.0)
    assert ctrl.damping == pytest.approx(25.0 / 2.0)


def test_closed_loop_is_the_dmp_started_from_the_vehicle_state():
    """From an offset start the vehicle follows the DMP's own rollout from that start (contraction to it)."""
    dmp = _pitch_dmp()
    roll = dmp.rollout(dt=0.001, t_end=3.0)
    ref = Reference.from_rollout(roll, names=("alpha",))
    x0 = np.array([math.radians(-2.0), 0, 0, 0, 0, 0])
    # the closed form needs an unsaturated loop: from -2 deg the controller first pulls the arm down, which
    # needs reverse thrust (a model stated to have it; the default motors cannot push)
    res = track(Helicopter3DOF(HelicopterParams(v_min=-24.0)), DMPController.from_dmp(dmp), ref, x0, dt=0.001)
    assert res.n_saturated == 0
    # the DMP's spring-damper in the loop: error decays critically at lambda = alpha_z / (2 tau)
    lam = 25.0 / (2 * dmp.duration)
    e0 = x0[0] - roll.y[0, 0]
    ed0 = -roll.yd[0, 0]
    np.testing.assert_allclose(res.error[:, 0], (e0 + (ed0 + lam * e0) * res.t) * np.exp(-lam * res.t), atol=3e-4)


def test_equals_feedback_linearization_with_lambda_alpha_z_over_two_tau():
    dmp = _pitch_dmp()
    ref = Reference.from_rollout(dmp.rollout(dt=0.01), names=("alpha",))
    sys = Helicopter3DOF()
    lam = 25.0 / (2 * dmp.duration)
    p1 = DMPController.from_dmp(dmp).policy(sys, ref)
    p2 = HelicopterFeedbackLinearization(HelicopterFLGains(lambda_alpha=lam)).policy(sys, ref)
    rng = np.random.default_rng(3)
    x = rng.normal(scale=0.2, size=(20, 6))
    x[:, 2] = x[:, 5] = 0.0  # roll at rest: FL's roll loop then asks for T_cyc = 0 like the DMP controller
    for tk in (0.0, 0.7, 1.9):
        np.testing.assert_allclose(p1(tk, x), p2(tk, x), atol=1e-9)


def test_needs_second_order_coordinates():
    ref = Reference.from_samples(np.linspace(0, 1, 11), np.zeros((11, 2)), names=("x", "y"))
    with pytest.raises(ValidationError, match="second-order"):
        DMPController(1.0, 2.0).policy(Unicycle2D(), ref)
    with pytest.raises(ValidationError, match="stiffness"):
        DMPController(-1.0, 2.0)
    with pytest.raises(ValidationError, match="dmp"):
        DMPController.from_dmp(object())
