"""The quadrotor under RotorPy's SE3Control, certified over a tube in MRP coordinates: the rigid-body model
(``model="rigid"``, 12 states, the wrench as commanded); RotorPy's rotors are in test_quadrotor_rotor_certificate."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aeroprim.analysis import DeviationBox, certify_flight, certify_quadrotor
from aeroprim.analysis._interval import Interval
from aeroprim.analysis._quadrotor_certificate import (
    _nominal,
    _reference_table,
    _rotorpy_gains,
    _SE3ClosedLoop,
    mrp_to_matrix,
    quaternion_to_mrp,
)
from aeroprim.analysis._quadrotor_enclosure import SE3Gains, enclose_loop
from aeroprim.sim import PrimitiveTrajectory, minsnap_primitives
from aeroprim.systems import Quadrotor, quadrotor_params, quaternion_to_matrix

pytestmark = pytest.mark.slow  # a module fixture flies or certifies for ~30 s

quaternions = st.lists(st.floats(-1.0, 1.0), min_size=4, max_size=4).filter(
    lambda v: float(np.linalg.norm(v)) > 0.1).map(lambda v: np.asarray(v) / np.linalg.norm(v))


@pytest.fixture(scope="module")
def slow() -> object:
    return minsnap_primitives(np.array([0.0, 0.0, 1.0, 0.0]), np.array([[1.2, 0.8, 1.8, 0.3]]), v_avg=1.0,
                              duration=3.0)[0].dmp


@pytest.fixture(scope="module")
def loop(slow: object) -> _SE3ClosedLoop:
    p = quadrotor_params("crazyflie")
    return _SE3ClosedLoop(p, PrimitiveTrajectory(slow, 0.01), _rotorpy_gains(p))  # type: ignore[arg-type]


@given(quaternions)
def test_mrp_gives_the_quaternions_rotation(q: np.ndarray) -> None:
    np.testing.assert_allclose(mrp_to_matrix(quaternion_to_mrp(q)), quaternion_to_matrix(q), atol=1e-12)
    assert np.linalg.norm(quaternion_to_mrp(q)) <= 1.0 + 1e-12  # the short way: |s| <= 1


def _state(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    q = rng.normal(size=4)
    q[3] = abs(q[3]) + 2.0  # within ~60 deg of level
    q /= np.linalg.norm(q)
    x13 = np.concatenate([rng.normal(size=3), 0.3 * rng.normal(size=3), q, rng.normal(size=3)])
    x12 = np.concatenate([x13[:6], quaternion_to_mrp(q), x13[10:]])
    return x13, x12


@settings(max_examples=20)
@given(st.integers(0, 10_000), st.floats(0.0, 3.7))
def test_the_controller_is_rotorpys_se3control(loop: _SE3ClosedLoop, seed: int, t: float) -> None:
    from rotorpy.controllers.quadrotor_control import SE3Control

    x13, x12 = _state(np.random.default_rng(seed))
    ctrl = SE3Control(quadrotor_params("crazyflie").rotorpy)
    out = ctrl.update(t, {"x": x13[:3], "v": x13[3:6], "q": x13[6:10], "w": x13[10:]}, loop.ref.update(t))
    ours = loop.wrench(x12, loop.reference(t))
    np.testing.assert_allclose(ours, np.concatenate([[out["cmd_thrust"]], out["cmd_moment"]]), rtol=1e-9,
                               atol=1e-12)


@settings(max_examples=20)
@given(st.integers(0, 10_000), st.floats(0.0, 3.7))
def test_the_field_is_the_quadrotor_model_in_mrp(loop: _SE3ClosedLoop, seed: int, t: float) -> None:
    x13, x12 = _state(np.random.default_rng(seed))
    p = loop.p
    thrusts = loop.rotor_thrusts(x12, loop.reference(t))
    speeds = np.sqrt(np.clip(thrusts, 0, None) / p.k_eta)
    if np.any(thrusts < 0) or np.any(speeds > p.limits.rotor_speed_max):
        return  # outside the rotors' range the model cannot apply the wrench
    f13 = Quadrotor(p).f(x13, speeds)
    f12 = loop.f(x12, t)
    np.testing.assert_allclose(f12[:6], f13[:6], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(f12[9:], f13[10:], rtol=1e-8, atol=1e-6)
    eps = 1e-7  # MRP rate = d/dt of the quaternion's MRP
    q1 = x13[6:10] + eps * f13[6:10]
    ds = (quaternion_to_mrp(q1 / np.linalg.norm(q1)) - quaternion_to_mrp(x13[6:10])) / eps
    np.testing.assert_allclose(f12[6:9], ds, atol=1e-5)


@pytest.fixture(scope="module")
def cert(slow: object) -> object:
    return certify_quadrotor(slow, model="rigid")


def test_a_slow_maneuver_is_certified_over_its_tube(cert: object) -> None:
    c = cert.certificate  # type: ignore[attr-defined]
    assert c.contracting and c.rate > 0 and c.subject == "closed_loop" and c.region == "tube"
    assert c.verified_rate == pytest.approx(c.sampled_rate, rel=1e-6) and c.condition_number < 1e8
    np.testing.assert_allclose(c.region_high, DeviationBox().half_widths)
    assert c.rigorous and "rigorous about: the continuous-time rigid body" in c.notes  # and what it is about
    assert "a RotorPy flight is not covered" in c.notes and not cert.region()["rotorpy_flight_covered"]  # type: ignore[attr-defined]
    assert 0 < cert.drift < 0.2 * cert.rho  # type: ignore[attr-defined]  # measured 0.092 of 1.86
    assert "interval arithmetic" in c.notes
    assert cert.why_not == "" and cert.max_rotor_thrust < cert.rotor_thrust_range[1]  # type: ignore[attr-defined]
    assert 0 < cert.initial_scale < 1  # type: ignore[attr-defined]
    region = cert.region()  # type: ignore[attr-defined]
    assert region["tube"]["position_m"] == pytest.approx(DeviationBox().position)
    assert 0 < region["initial_all_axes"]["position_m"] <= region["initial_one_axis"]["position_m"]
    assert region["initial_one_axis"]["position_m"] <= region["tube"]["position_m"]
    lo, hi = region["t_span_s"]  # whole dt intervals: the span stops at or before the maneuver's end, said so
    assert lo == 0.0 and hi <= region["maneuver_end_s"] < hi + 0.02 and "nothing after it" in c.notes


def _point_jacobian(gains: SE3Gains, x: np.ndarray, r: dict[str, np.ndarray]) -> np.ndarray:
    def pt(v: np.ndarray) -> Interval:
        return Interval.of(np.asarray(v, dtype=float).reshape(1, -1) if np.ndim(v) else np.array([float(v)]))

    c = np.concatenate([x[:3] - r["x"], x[3:6] - r["x_dot"], x[6:]])
    return enclose_loop(gains, pt(c[:3]), pt(c[3:6]), pt(c[6:9]), pt(c[9:]), pt(r["x_ddot"]), pt(r["x_dot"]),
                        pt(r["yaw"]), pt(r["yaw_dot"])).jacobian.mid[0]


@settings(max_examples=30, deadline=None)
@given(st.floats(0.0, 1.0, exclude_max=True), st.integers(0, 10_000))
def test_the_bound_holds_at_sampled_states_of_the_tube(cert: object, slow: object, u: float, seed: int) -> None:
    """At random times and random states of the tube, the measure in M is below the interval's bound."""
    c = cert.certificate  # type: ignore[attr-defined]
    t, nominal = cert.t, cert.x  # type: ignore[attr-defined]
    k = int(u * (t.size - 1))
    tk = float(t[k])  # a sample time of the nominal: its state is known there
    p = quadrotor_params("crazyflie")
    ref = PrimitiveTrajectory(slow, 0.01).update(tk)  # type: ignore[arg-type]
    r = {key: np.asarray(ref[key], dtype=float) for key in ("x", "x_dot", "x_ddot", "yaw", "yaw_dot")}
    d = DeviationBox().half_widths * np.random.default_rng(seed).uniform(-1, 1, 12)
    jac = _point_jacobian(SE3Gains.of(p, _rotorpy_gains(p)), nominal[k] + d, r)
    theta = c.transform
    a = theta @ jac @ np.linalg.inv(theta)
    mu = float(np.linalg.eigvalsh(0.5 * (a + a.T))[-1])
    assert mu <= -c.rate + 1e-9


def test_flights_from_the_initial_box_contract_at_the_certified_rate(cert: object, slow: object) -> None:
    """Monte-Carlo: our rigid body under the SE3 law, from the corners of the initial box and random points of the
    metric ball, contracts at the certified rate and stays in the tube."""
    c = cert.certificate  # type: ignore[attr-defined]
    t, nominal = cert.t, cert.x  # type: ignore[attr-defined]
    half = cert.initial_box  # type: ignore[attr-defined]
    rng = np.random.default_rng(0)
    dist = cert.metric_distance  # type: ignore[attr-defined]
    corners = half * rng.choice([-1.0, 1.0], size=(16, 12))
    ball = rng.normal(size=(16, 12))
    covered = cert.rho - cert.drift  # type: ignore[attr-defined]
    ball = ball / dist(ball)[:, None] * covered * rng.uniform(0.5, 1.0, size=(16, 1))
    d0 = np.concatenate([corners, ball])
    p = quadrotor_params("crazyflie")
    per = 8  # the certificate's RK4 step
    ref = PrimitiveTrajectory(slow, (t[1] - t[0]) / per / 2)  # type: ignore[arg-type]
    field = _SE3ClosedLoop(p, ref, _rotorpy_gains(p))
    xs = _nominal(field, _reference_table(ref), nominal[0] + d0, (t.size - 1) * per, (t[1] - t[0]) / per)[::per]
    d = dist(xs - nominal[:, None, :])  # (N, 32)
    assert np.all(d <= dist(d0)[None] * np.exp(-c.rate * t)[:, None] * (1 + 1e-6) + 1e-9)
    assert np.all(np.abs(xs - nominal[:, None, :]) <= DeviationBox().half_widths)  # stays in the tube


def test_a_maneuver_beyond_the_rotors_is_not_certified(slow: object) -> None:
    fast = slow.with_(duration=0.5)  # type: ignore[attr-defined]
    c = certify_flight(fast, "quadrotor")
    assert not c.certificate.contracting and "rotors saturate" in c.why_not


def test_an_unstable_loop_is_refused(slow: object) -> None:
    p = quadrotor_params("crazyflie")
    gains = {**_rotorpy_gains(p), "kd_pos": [-1.0, -1.0, -1.0]}  # negative velocity damping: unstable
    c = certify_quadrotor(slow, gains=gains, model="rigid")
    assert not c.certificate.contracting and c.certificate.rate <= 0
    assert "not contracting over the tube" in c.why_not
    assert not c.certificate.rigorous and c.region()["nominal_drift"] is None  # no rate: the drift is unbounded


def test_certify_flight_refuses_a_metric_it_cannot_use(slow: object) -> None:
    with pytest.raises(Exception, match="metric"):
        certify_flight(slow, "quadrotor", metric="identity")


def test_rotorpy_flights_from_the_initial_box_stay_in_the_tube(cert: object, slow: object) -> None:
    """A few flights in RotorPy's Multirotor from corners of the initial box stay inside the tube around the
    certified nominal: with SE3Control held for 5 ms steps and a 5 ms rotor lag, neither of which the certified
    model has, and RotorPy's aerodynamics off (not in the model either). With the Crazyflie's own 72 ms rotor lag
    the flights leave the 5 mm tube (z off by about 5 mm near 1.9 s): the certificate does not cover motor lag."""
    from rotorpy.controllers.quadrotor_control import SE3Control
    from rotorpy.vehicles.multirotor import Multirotor

    t, nominal = cert.t, cert.x  # type: ignore[attr-defined]
    half, tube = cert.initial_box, DeviationBox().half_widths  # type: ignore[attr-defined]
    p = quadrotor_params("crazyflie")
    qp = {**p.rotorpy, "motor_noise_std": 0.0, "tau_m": 0.005}
    dt = 0.005
    every = round((t[1] - t[0]) / dt)
    ref = PrimitiveTrajectory(slow, dt)  # type: ignore[arg-type]
    hover = float(np.sqrt(p.weight / (p.n_rotors * p.k_eta)))
    rng = np.random.default_rng(1)
    for _ in range(2):
        d0 = half * rng.choice([-1.0, 1.0], size=12)
        s = nominal[0, 6:9] + d0[6:9]
        n2 = float(s @ s)
        q = np.concatenate([2.0 * s, [1.0 - n2]]) / (1.0 + n2)
        state = {"x": nominal[0, :3] + d0[:3], "v": nominal[0, 3:6] + d0[3:6], "q": q, "w": d0[9:],
                 "wind": np.zeros(3), "rotor_speeds": np.full(p.n_rotors, hover)}
        vehicle = Multirotor(qp, initial_state=state, control_abstraction="cmd_motor_speeds", aero=False)
        controller = SE3Control(qp)
        for i in range((t.size - 1) * every):
            state = vehicle.step(state, controller.update(i * dt, state, ref.update(i * dt)), dt)
            if (i + 1) % every == 0:
                x = np.concatenate([state["x"], state["v"], quaternion_to_mrp(state["q"]), state["w"]])
                assert np.all(np.abs(x - nominal[(i + 1) // every]) <= tube), f"left the tube at {(i + 1) * dt} s"


def _rotorpy_deviation(cert: object, slow: object, tau_m: float) -> tuple[float, float]:
    """Largest deviation from the certified nominal, in tube half-widths, of one RotorPy flight (SE3Control
    every 5 ms, aerodynamics off) from the nominal's start with motor time constant ``tau_m``; and when."""
    from rotorpy.controllers.quadrotor_control import SE3Control
    from rotorpy.vehicles.multirotor import Multirotor

    t, nominal = cert.t, cert.x  # type: ignore[attr-defined]
    tube = DeviationBox().half_widths
    p = quadrotor_params("crazyflie")
    qp = {**p.rotorpy, "motor_noise_std": 0.0, "tau_m": tau_m}
    dt = 0.005
    every = round((t[1] - t[0]) / dt)
    ref = PrimitiveTrajectory(slow, dt)  # type: ignore[arg-type]
    hover = float(np.sqrt(p.weight / (p.n_rotors * p.k_eta)))
    s = nominal[0, 6:9]
    n2 = float(s @ s)
    state = {"x": nominal[0, :3].copy(), "v": nominal[0, 3:6].copy(),
             "q": np.concatenate([2.0 * s, [1.0 - n2]]) / (1.0 + n2), "w": np.zeros(3), "wind": np.zeros(3),
             "rotor_speeds": np.full(p.n_rotors, hover)}
    vehicle = Multirotor(qp, initial_state=state, control_abstraction="cmd_motor_speeds", aero=False)
    controller = SE3Control(qp)
    worst, when = 0.0, 0.0
    for i in range((t.size - 1) * every):
        state = vehicle.step(state, controller.update(i * dt, state, ref.update(i * dt)), dt)
        if (i + 1) % every == 0:
            x = np.concatenate([state["x"], state["v"], quaternion_to_mrp(state["q"]), state["w"]])
            k = float(np.max(np.abs(x - nominal[(i + 1) // every]) / tube))
            if k > worst:
                worst, when = k, (i + 1) * dt
    return worst, when


def test_the_certificate_does_not_claim_the_rotorpy_flight(cert: object, slow: object) -> None:
    """What the certificate says about RotorPy matches what RotorPy does: it covers the lag-free model only,
    and the Crazyflie's own 72 ms motor lag takes a flight from the nominal's very start out of the tube (to
    1.01x a half-width near 1.9 s, deterministic: no motor noise), while with a 5 ms lag it stays at 0.1x."""
    region = cert.region()  # type: ignore[attr-defined]
    assert region["rotorpy_flight_covered"] is False and "no motor lag" in region["model"]
    assert "a RotorPy flight is not covered" in cert.certificate.notes  # type: ignore[attr-defined]
    assert quadrotor_params("crazyflie").rotorpy["tau_m"] == pytest.approx(0.072)
    lagged, when = _rotorpy_deviation(cert, slow, 0.072)
    quick, _ = _rotorpy_deviation(cert, slow, 0.005)
    assert lagged > 1.0 and lagged > 5.0 * quick and 1.5 < when < 2.3  # measured 1.01x at 1.9 s, and 0.098x
