"""The 3-DOF helicopter (eqs. 29-31): Jacobians, trim, energy, small oscillations, motor limits, bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from aeroprim import ShapeError, ValidationError
from aeroprim.systems import Helicopter3DOF, HelicopterParams, get_system, simulate

angles = st.floats(-1.5, 1.5, allow_nan=False)
thrusts = st.floats(-10.0, 10.0, allow_nan=False)


@given(arrays(np.float64, 6, elements=angles), arrays(np.float64, 2, elements=thrusts))
def test_jacobians_match_finite_differences(x, u):
    sys = Helicopter3DOF()
    h = 1e-6
    jx = np.stack([(sys.f(x + h * e, u) - sys.f(x - h * e, u)) / (2 * h) for e in np.eye(6)], axis=-1)
    ju = np.stack([(sys.f(x, u + h * e) - sys.f(x, u - h * e)) / (2 * h) for e in np.eye(2)], axis=-1)
    np.testing.assert_allclose(sys.dfdx(x, u), jx, atol=1e-6)
    np.testing.assert_allclose(sys.dfdu(x, u), ju, atol=1e-6)


def test_trim_thrust_balances_gravity_and_the_helicopter_hovers():
    p = HelicopterParams()
    sys = Helicopter3DOF(p)
    expected = p.g * ((p.m_f + p.m_b) * p.arm - p.m_c * p.l_c) / p.arm  # torque balance at alpha = 0
    np.testing.assert_allclose(sys.trim(0.0), [expected, 0.0], rtol=1e-12)
    assert expected == pytest.approx(1.772, abs=1e-3)
    for alpha in (-0.1, 0.0, 0.3):
        x0 = np.array([alpha, 0.4, 0.0, 0.0, 0.0, 0.0])
        np.testing.assert_allclose(sys.f(x0, sys.trim(alpha)), 0.0, atol=1e-12)
        traj = simulate(sys, x0, sys.trim(alpha), np.linspace(0.0, 10.0, 201))
        np.testing.assert_allclose(traj.x, np.broadcast_to(x0, traj.x.shape), atol=1e-10)


@given(st.floats(-math.pi, math.pi, allow_nan=False))
def test_gravity_term_is_the_chapters_expansion_with_both_masses_below_the_axis(alpha):
    # doi:10.1007/978-94-007-6516-0_11: J_eps eps'' = p1' cos(eps) + p2' sin(eps) + ..., with
    # p1' = -(m_f + m_b) g L_a + m_c g L_c and the head's sin term -(m_f + m_b) g (L_d + L_e); the
    # counterweight on the same straight arm, L_d below the axis, adds -m_c g L_d (the chapter prints +).
    p = HelicopterParams()
    head = p.m_f + p.m_b
    cos_coef = (-head * p.g * p.arm + p.m_c * p.g * p.l_c) / p.j_yy
    sin_coef = (-head * p.g * (p.l_d + p.l_e) - p.m_c * p.g * p.l_d) / p.j_yy
    c0 = p.c[0]
    assert c0 * math.sin(alpha + p.alpha0) == pytest.approx(
        cos_coef * math.cos(alpha) + sin_coef * math.sin(alpha), abs=1e-12
    )


def test_alpha0_and_l_alpha_of_the_default_geometry():
    p = HelicopterParams()
    head, m = p.m_f + p.m_b, p.mass
    x, z = (head * p.arm - p.m_c * p.l_c) / m, (head * (p.l_d + p.l_e) + p.m_c * p.l_d) / m
    assert p.alpha0 == pytest.approx(math.atan2(x, z), rel=1e-12)
    assert math.degrees(p.alpha0) == pytest.approx(31.73, abs=0.01)
    assert p.l_alpha == pytest.approx(0.06936, abs=1e-5)
    # the unpowered arm hangs at -alpha0, below the table stop elev_0 = -27.5 deg (setup_lab_heli_3d.m)
    assert -p.alpha0 < math.radians(-27.5)
    # the chapter's printed counterweight sign (+m_c g l_d) would instead put alpha0 at 83.8 deg
    assert math.degrees(math.atan2(x, (head * (p.l_d + p.l_e) - p.m_c * p.l_d) / m)) == pytest.approx(83.83, abs=0.01)


def test_unpowered_pitch_conserves_energy_and_oscillates_at_sqrt_c0():
    sys = Helicopter3DOF()
    c0, _, _, c3 = sys.params.c
    a0 = sys.params.alpha0
    x0 = np.array([0.2, 0.0, 0.0, 0.0, 0.0, 0.0])
    t = np.linspace(0.0, 20.0, 4001)
    traj = simulate(sys, x0, [0.0, 0.0], t)
    a, ad = traj.x[:, 0], traj.x[:, 3]
    energy = 0.5 * ad**2 + c0 * np.cos(a + a0)
    assert np.ptp(energy) < 1e-9
    # small oscillation about the hanging equilibrium alpha = -alpha0 has angular frequency sqrt(-c0)
    small = simulate(sys, [-a0 + 1e-3, 0, 0, 0, 0, 0], [0.0, 0.0], t)
    expected = -a0 + 1e-3 * np.cos(math.sqrt(-c0) * t)
    np.testing.assert_allclose(small.x[:, 0], expected, atol=1e-8)
    roll = simulate(sys, [-a0, 0, 1e-3, 0, 0, 0], [0.0, 0.0], t)
    np.testing.assert_allclose(roll.x[:, 2], 1e-3 * np.cos(math.sqrt(-c3) * t), atol=1e-8)


def test_rolled_head_accelerates_travel():
    sys = Helicopter3DOF()
    phi = 0.2
    acc = sys.f([0.0, 0.0, phi, 0, 0, 0], [2.0, 0.0])
    p = sys.params
    assert acc[4] == pytest.approx(p.arm / p.j_zz * math.sin(phi) * 2.0)
    assert acc[3] == pytest.approx(p.c[0] * math.sin(p.alpha0) + p.c[1] * math.cos(phi) * 2.0)


def test_motor_limits_clip_each_motor():
    sys = Helicopter3DOF(HelicopterParams(k_m=0.5, v_min=0.0, v_max=10.0))  # thrust per motor in [0, 5] N
    np.testing.assert_allclose(sys.input_lower, [0.0, -5.0])
    np.testing.assert_allclose(sys.input_upper, [10.0, 5.0])
    np.testing.assert_allclose(sys.saturate([8.0, 4.0]), [7.0, 3.0])  # T_L = 6 -> 5, T_R = 2
    np.testing.assert_allclose(sys.saturate([2.0, 1.0]), [2.0, 1.0])
    assert not sys.is_admissible([8.0, 4.0]) and sys.is_admissible([2.0, 1.0])


def test_bad_input_gets_typed_errors():
    sys = get_system("helicopter")
    with pytest.raises(ShapeError, match=r"\(\.\.\., 6\)"):
        sys.f(np.zeros(3), np.zeros(2))
    with pytest.raises(ValidationError, match="finite"):
        sys.f(np.zeros(6), [np.inf, 0.0])
    with pytest.raises(ValidationError, match="j_yy"):
        HelicopterParams(j_yy=-1.0)
    with pytest.raises(ValidationError, match="v_min, v_max"):
        HelicopterParams(v_min=5.0, v_max=1.0)


def test_default_actuators_are_quansers_without_reverse_thrust():
    """K_f = 0.1188 N/V (Quanser's identified propeller force-thrust constant), 0..24 V per motor (amplifier
    VMAX_AMP, no reverse thrust): each motor 0..2.8512 N; -24 V no longer gives -12 N."""
    p = HelicopterParams()
    assert p.k_m == 0.1188 and (p.v_min, p.v_max) == (0.0, 24.0) and not p.reverse_thrust
    assert p.thrust_min == 0.0 and p.thrust_max == pytest.approx(2.8512)
    sys = Helicopter3DOF()
    np.testing.assert_allclose(sys.input_lower, [0.0, -2.8512])
    np.testing.assert_allclose(sys.input_upper, [5.7024, 2.8512])
    np.testing.assert_allclose(sys.saturate([-3.0, 0.0]), [0.0, 0.0])  # no motor pushes
    # the hover trims of the Figure 4 range (-5.7 .. 20.3 deg) need 6.2 .. 11.2 V per motor: inside the limits
    for alpha_deg, volts in ((-5.7, 6.2), (20.3, 11.2)):
        t_col = float(sys.trim(math.radians(alpha_deg))[0])
        assert t_col / 2 / p.k_m == pytest.approx(volts, abs=0.05) and sys.is_admissible([t_col, 0.0])
    assert HelicopterParams(v_min=-24.0).reverse_thrust
    with pytest.raises(ValidationError, match="v_max"):
        HelicopterParams(v_min=-5.0, v_max=0.0)
