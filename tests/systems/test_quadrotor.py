"""The quadrotor: RotorPy's parameter sets, the rigid-body model (hover, Jacobians) and differential flatness
against analytic cases (hover, constant acceleration, a circle flown nose-in) and a round trip through the model.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from aeroprim import UnknownNameError, ValidationError
from aeroprim.systems import (
    Quadrotor,
    flat_feasibility,
    flat_state,
    quadrotor_feasibility,
    quadrotor_params,
    quaternion_to_matrix,
)

G = 9.81


def test_parameter_sets_are_rotorpys():
    from rotorpy.vehicles.crazyflie_params import quad_params as cf
    from rotorpy.vehicles.px4_sihsim_quadx_params import quad_params as px4

    p = quadrotor_params("crazyflie")
    assert p.mass == cf["mass"] == 0.03
    assert p.k_eta == cf["k_eta"]
    assert p.limits.rotor_speed_max == 2500.0
    # 4 rotors x 2.3e-8 x 2500^2 = 0.575 N against 0.03 x 9.81 = 0.2943 N
    assert p.thrust_max == pytest.approx(0.575)
    assert p.thrust_to_weight == pytest.approx(0.575 / 0.2943, rel=1e-12)
    q = quadrotor_params("px4-sih")
    assert q.mass == px4["mass"] == 1.0
    assert q.thrust_max == pytest.approx(20.0)
    np.testing.assert_array_equal(q.inertia, np.diag([0.025, 0.025, 0.03]))
    # The allocation is RotorPy's: the same matrix its SE3Control builds.
    from rotorpy.controllers.quadrotor_control import SE3Control

    for params, d in ((p, cf), (q, px4)):
        np.testing.assert_allclose(params.allocation, SE3Control(d).f_to_TM, rtol=0, atol=1e-15)
    with pytest.raises(UnknownNameError, match="name"):
        quadrotor_params("hummingbird-xl")


@pytest.mark.parametrize("name", ["crazyflie", "px4-sih"])
def test_hover_is_an_equilibrium(name):
    quad = Quadrotor(name)
    x = quad.hover_state((1.0, -2.0, 3.0), yaw=0.7)
    u = quad.hover_input()
    np.testing.assert_allclose(quad.f(x, u), 0.0, atol=1e-12)
    np.testing.assert_allclose(quad.wrench(u), [quad.params.weight, 0, 0, 0], atol=1e-14 * quad.params.weight)


def test_jacobians_match_finite_differences():
    quad = Quadrotor("crazyflie")
    rng = np.random.default_rng(3)
    for _ in range(3):
        x = rng.normal(size=13)
        x[6:10] /= np.linalg.norm(x[6:10])
        u = quad.hover_input() * rng.uniform(0.8, 1.2, size=4)
        h = 1e-6
        jx = np.stack([(quad.f(x + h * e, u) - quad.f(x - h * e, u)) / (2 * h) for e in np.eye(13)], axis=1)
        ju = np.stack([(quad.f(x, u + 1e-3 * e) - quad.f(x, u - 1e-3 * e)) / 2e-3 for e in np.eye(4)], axis=1)
        np.testing.assert_allclose(quad.dfdx(x, u), jx, rtol=1e-6, atol=1e-6)
        np.testing.assert_allclose(quad.dfdu(x, u), ju, rtol=1e-6, atol=1e-9)
    # batched leading axes
    xs = np.stack([quad.hover_state()] * 5)
    assert quad.dfdu(xs, quad.hover_input()).shape == (5, 13, 4)


def _zeros(n):
    return np.zeros((n, 3))


def test_flatness_hover():
    p = quadrotor_params("crazyflie")
    fs = flat_state(p, _zeros(4), _zeros(4), _zeros(4), np.full(4, 0.3), np.zeros(4))
    np.testing.assert_allclose(fs.thrust, p.weight)
    np.testing.assert_allclose(fs.rotor_thrusts, p.weight / 4)
    np.testing.assert_allclose(fs.body_rates, 0.0, atol=1e-15)
    np.testing.assert_allclose(fs.tilt, 0.0, atol=1e-15)
    c, s = math.cos(0.3), math.sin(0.3)
    np.testing.assert_allclose(fs.rotation[0], [[c, -s, 0], [s, c, 0], [0, 0, 1]], atol=1e-15)
    np.testing.assert_allclose(fs.rotor_speeds(p), math.sqrt(p.weight / 4 / p.k_eta))


def test_flatness_constant_acceleration():
    p = quadrotor_params("px4-sih")
    a = np.array([[3.0, 0.0, 1.0]])
    fs = flat_state(p, a, _zeros(1), _zeros(1), np.zeros(1), np.zeros(1))
    assert fs.thrust[0] == pytest.approx(p.mass * math.hypot(3.0, G + 1.0))
    assert fs.tilt[0] == pytest.approx(math.atan2(3.0, G + 1.0))
    # accelerating along +x with zero yaw is a pitch about +y (nose down): body z leans forward
    np.testing.assert_allclose(fs.rotation[0][:, 2], np.array([3.0, 0.0, G + 1.0]) / math.hypot(3.0, G + 1.0))
    np.testing.assert_allclose(fs.body_rates, 0.0, atol=1e-15)
    np.testing.assert_allclose(quaternion_to_matrix(fs.quaternion), fs.rotation, atol=1e-14)


def _circle(t, r=1.5, om=2.0, z=1.0):
    c, s = np.cos(om * t), np.sin(om * t)
    pos = np.stack([r * c, r * s, np.full_like(t, z)], axis=1)
    vel = np.stack([-r * om * s, r * om * c, 0 * t], axis=1)
    acc = -om**2 * np.stack([r * c, r * s, 0 * t], axis=1)
    jerk = -om**2 * vel * np.array([1, 1, 0])
    snap = -om**2 * acc
    return pos, vel, acc, jerk, snap


def test_flatness_circle_nose_in_is_a_rigid_rotation():
    """Yaw = omega t on a circle: the body turns rigidly about world z at omega, so omega_B = omega R^T e3."""
    p = quadrotor_params("px4-sih")
    om, r = 2.0, 1.5
    t = np.linspace(0.0, 3.0, 50)
    _, _, acc, jerk, snap = _circle(t, r, om)
    fs = flat_state(p, acc, jerk, snap, om * t, np.full_like(t, om))
    np.testing.assert_allclose(fs.thrust, p.mass * math.hypot(G, r * om**2), rtol=1e-13)
    np.testing.assert_allclose(fs.tilt, math.atan2(r * om**2, G), rtol=1e-12)
    np.testing.assert_allclose(fs.body_rates, om * fs.rotation[:, 2, :], atol=1e-12)
    np.testing.assert_allclose(fs.body_accelerations, 0.0, atol=1e-11)
    # Euler's equation with constant rates: torque = w x J w
    jw = fs.body_rates @ p.inertia.T
    np.testing.assert_allclose(fs.torques, np.cross(fs.body_rates, jw), atol=1e-13)


def _traj(t):
    """A smooth 3-D + yaw trajectory and its derivatives up to snap (analytic)."""
    w = np.array([1.3, 0.9, 1.7])
    amp = np.array([0.8, 0.5, 0.3])
    ph = np.array([0.2, 1.0, 0.4])
    arg = w * t[:, None] + ph
    derivs = [amp * np.sin(arg), amp * w * np.cos(arg), -amp * w**2 * np.sin(arg), -amp * w**3 * np.cos(arg),
              amp * w**4 * np.sin(arg)]
    yaw = 0.4 * np.sin(0.8 * t)
    return derivs, yaw, 0.32 * np.cos(0.8 * t), -0.256 * np.sin(0.8 * t)


def test_flatness_round_trip_through_the_model():
    """Rotor speeds from flatness, integrated through the rigid-body model, fly the trajectory back."""
    quad = Quadrotor("crazyflie")
    p = quad.params

    def rotors(t):
        d, yaw, dyaw, ddyaw = _traj(np.atleast_1d(t))
        return flat_state(p, d[2], d[3], d[4], yaw, dyaw, ddyaw)

    t_end = 2.0
    d0, _, _, _ = _traj(np.zeros(1))
    fs0 = rotors(0.0)
    x0 = np.concatenate([d0[0][0], d0[1][0], fs0.quaternion[0], fs0.body_rates[0]])
    sol = solve_ivp(lambda t, x: quad.f(x, rotors(t).rotor_speeds(p)[0]), (0.0, t_end), x0, rtol=1e-11,
                    atol=1e-12, dense_output=True, method="DOP853")
    ts = np.linspace(0.0, t_end, 21)
    d, *_ = _traj(ts)
    xs = sol.sol(ts).T
    np.testing.assert_allclose(xs[:, :3], d[0], atol=1e-7)
    np.testing.assert_allclose(xs[:, 3:6], d[1], atol=1e-7)
    fs = rotors(ts)
    np.testing.assert_allclose(xs[:, 10:13], fs.body_rates, atol=1e-6)
    sign = np.sign(np.sum(xs[:, 6:10] * fs.quaternion, axis=1))[:, None]
    np.testing.assert_allclose(xs[:, 6:10] * sign, fs.quaternion, atol=1e-7)


def test_feasibility_flags_too_much_thrust():
    p = quadrotor_params("crazyflie")
    t = np.linspace(0.0, 1.0, 11)
    ok = quadrotor_feasibility(p, t, _zeros(11) + np.array([0.0, 0.0, 5.0]), _zeros(11), _zeros(11), np.zeros(11),
                               np.zeros(11))
    assert ok.feasible, ok.summary()
    # 15 m/s^2 up needs m (g + 15) = 0.744 N > 0.575 N
    bad = quadrotor_feasibility(p, t, _zeros(11) + np.array([0.0, 0.0, 15.0]), _zeros(11), _zeros(11), np.zeros(11),
                                np.zeros(11))
    assert not bad.feasible
    thrust = bad.check("collective_thrust")
    assert thrust.violated and thrust.maximum == pytest.approx(0.03 * (G + 15.0))
    assert thrust.limit == pytest.approx(0.575)
    # tilt: 10 m/s^2 sideways is 45.5 deg > 45 deg
    tilt = quadrotor_feasibility(p, t, _zeros(11) + np.array([10.0, 0.0, 0.0]), _zeros(11), _zeros(11), np.zeros(11),
                                 np.zeros(11)).check("tilt")
    assert tilt.violated and tilt.maximum == pytest.approx(math.atan2(10.0, G))
    with pytest.raises(ValueError, match="t"):
        flat_feasibility(p, t[:3], flat_state(p, _zeros(11), _zeros(11), _zeros(11), np.zeros(11), np.zeros(11)))


def test_free_fall_is_refused():
    p = quadrotor_params("crazyflie")
    with pytest.raises(ValidationError, match="free fall"):
        flat_state(p, np.array([[0.0, 0.0, -G]]), _zeros(1), _zeros(1), np.zeros(1), np.zeros(1))
