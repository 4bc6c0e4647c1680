"""2D UAV input-output linearization with dynamic extension (eqs. 43-46) and feedforward (eqs. 37-41)."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from aeroprim import ValidationError
from aeroprim.control import Reference, UnicycleFeedforward, UnicycleIOLGains, UnicycleIOLinearization, track
from aeroprim.systems import Helicopter3DOF, Unicycle2D


def _smooth_to(goal, t_move=15.0, t_end=20.0, n=401):
    t = np.linspace(0.0, t_end, n)
    s = np.clip(t / t_move, 0.0, 1.0)
    sm = 10 * s**3 - 15 * s**4 + 6 * s**5
    return Reference.from_samples(t, np.stack([goal[0] * sm, goal[1] * sm**2], axis=1), names=("x", "y"))


def test_start_at_rest_does_not_divide_by_zero_and_reaches_the_reference():
    ref = _smooth_to((1.5, 1.5))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        res = track(Unicycle2D(), UnicycleIOLinearization(), ref, [0.0, 0.0, 0.0], dt=0.05)
    assert np.all(np.isfinite(res.x)) and np.all(np.isfinite(res.u))
    assert res.u[0, 0] == 0.0  # v starts at rest
    np.testing.assert_allclose(res.x[-1, :2], [1.5, 1.5], atol=2e-3)
    assert np.all(res.max_error < 5e-3)
    lo, hi = Unicycle2D().input_lower, Unicycle2D().input_upper
    assert np.all(res.u >= lo - 1e-12) and np.all(res.u <= hi + 1e-12)


def test_start_at_rest_facing_away_backs_up_or_turns_without_blowing_up():
    ref = _smooth_to((-1.0, 0.5))
    res = track(Unicycle2D(), UnicycleIOLinearization(), ref, [0.0, 0.0, 0.0], dt=0.05, t_end=30.0)
    assert np.all(np.isfinite(res.u))
    np.testing.assert_allclose(res.x[-1, :2], [-1.0, 0.5], atol=1e-2)


def test_output_error_obeys_the_chosen_second_order_dynamics():
    t = np.linspace(0.0, 8.0, 81)
    ref = Reference(
        t=t,
        y=np.stack([0.3 * t, 0 * t], axis=1),
        yd=np.stack([0.3 + 0 * t, 0 * t], axis=1),
        ydd=np.zeros((t.size, 2)),
        names=("x", "y"),
    )
    gains = UnicycleIOLGains(kp1=1.0, kd1=2.0, kp2=1.0, kd2=2.0, v0=0.3)
    res = track(Unicycle2D(), UnicycleIOLinearization(gains), ref, [0.0, 0.1, 0.0], dt=1e-3)
    # e_y'' + 2 e_y' + e_y = 0, e_y(0) = 0.1, e_y'(0) = 0 -> (0.1 + 0.1 t) exp(-t); e_x stays 0
    np.testing.assert_allclose(res.error[:, 1], (0.1 + 0.1 * res.t) * np.exp(-res.t), atol=2e-4)
    np.testing.assert_allclose(res.error[:, 0], 0.0, atol=2e-4)
    assert res.n_saturated == 0


def test_feedforward_reproduces_a_circle_exactly():
    r, w = 0.5, 0.4
    t = np.linspace(0.0, 6.0, 601)
    y = np.stack([r * np.sin(w * t), r * (1 - np.cos(w * t))], axis=1)
    yd = np.stack([r * w * np.cos(w * t), r * w * np.sin(w * t)], axis=1)
    ydd = np.stack([-r * w * w * np.sin(w * t), r * w * w * np.cos(w * t)], axis=1)
    ref = Reference(t=t, y=y, yd=yd, ydd=ydd, names=("x", "y"))
    ff = UnicycleFeedforward()
    np.testing.assert_allclose(ff.inputs(ref, t[:-1]), np.tile([r * w, w], (t.size - 1, 1)), atol=1e-12)
    res = track(Unicycle2D(), ff, ref, [0.0, 0.0, 0.0], dt=0.01)
    assert np.max(res.max_error) < 1e-3


def test_wrong_model_or_names_are_typed_errors():
    ref = _smooth_to((1.0, 1.0))
    with pytest.raises(ValidationError, match="Unicycle2D"):
        UnicycleIOLinearization().plant(Helicopter3DOF())
    with pytest.raises(ValidationError, match="unknown"):
        track(Helicopter3DOF(), UnicycleIOLinearization(), ref, np.zeros(6))
    bad = Reference.from_samples(ref.t, ref.y[:, 0], names=("x",))
    with pytest.raises(ValidationError, match="'x' and 'y'"):
        track(Unicycle2D(), UnicycleIOLinearization(), bad, np.zeros(3))
    with pytest.raises(ValidationError, match="zeta_min"):
        UnicycleIOLGains(zeta_min=0.0)
    assert math.isfinite(UnicycleIOLGains().a_max)


def _law(gains: UnicycleIOLGains, ref: Reference):  # type: ignore[no-untyped-def]
    return UnicycleIOLinearization(gains).policy(Unicycle2D(), ref)


@pytest.mark.parametrize("t", [0.0, 1.3, 7.5, 19.0])
def test_heading_regulation_leaves_eqs_44_46_where_the_reference_moves_and_takes_over_where_it_stops(t: float):
    tt = np.linspace(0.0, 20.0, 401)
    s = np.clip(tt / 15.0, 0.0, 1.0)
    sm = 10 * s**3 - 15 * s**4 + 6 * s**5
    ref = Reference.from_samples(tt, np.stack([1.5 * sm, 1.5 * sm, 0.4 * sm], axis=1), names=("x", "y", "beta"))
    x = np.array([0.02, -0.01, 0.3, 0.2])  # (x, y, beta, v) of the extended plant
    plain = _law(UnicycleIOLGains(), ref)(t, x)
    regulated = _law(UnicycleIOLGains(k_beta=2.0, heading_speed=0.05), ref)(t, x)
    np.testing.assert_array_equal(_law(UnicycleIOLGains(k_beta=0.0), ref)(t, x), plain)  # k_beta = 0: eqs. 44-46
    assert regulated[0] == plain[0]  # the acceleration is eq. 44's either way
    y, yd, _ = ref.at(t)
    share = min(1.0, float(np.hypot(yd[0], yd[1])) / 0.05)
    heading = yd[2] + 2.0 * (y[2] - x[2])
    assert regulated[1] == pytest.approx(share * plain[1] + (1.0 - share) * heading, rel=1e-12, abs=1e-12)
    if t >= 15.0:  # at rest: heading regulation alone
        assert regulated[1] == pytest.approx(heading, abs=1e-12)


def test_heading_gains_are_validated():
    with pytest.raises(ValidationError, match="k_beta"):
        UnicycleIOLGains(k_beta=-1.0)
    with pytest.raises(ValidationError, match="heading_speed"):
        UnicycleIOLGains(heading_speed=0.0)
