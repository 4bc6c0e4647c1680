"""The quadrotor certificate about RotorPy's own Multirotor: motor lag, rotor drag, rotor speeds as states."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aeroprim.analysis import certify_quadrotor
from aeroprim.analysis._interval import Interval
from aeroprim.analysis._quadrotor_certificate import (
    QUADROTOR_ROTORPY_MODEL,
    ROTORPY_TUBE,
    _rotorpy_gains,
    _SE3ClosedLoop,
    quaternion_to_mrp,
)
from aeroprim.analysis._quadrotor_enclosure import SE3Gains, enclose_loop
from aeroprim.analysis._rotor_model import RotorModel
from aeroprim.sim import PrimitiveTrajectory, minsnap_primitives
from aeroprim.systems import quadrotor_params

pytestmark = pytest.mark.slow  # the module's certificate takes 30 s of CPU (minutes under load)

_P = quadrotor_params("crazyflie")
_ROTORS = RotorModel.of(_P.rotorpy)


@pytest.fixture(scope="module")
def slow() -> object:
    return minsnap_primitives(np.array([0.0, 0.0, 1.0, 0.0]), np.array([[1.2, 0.8, 1.8, 0.3]]), v_avg=1.0,
                              duration=3.0)[0].dmp


@pytest.fixture(scope="module")
def loop(slow: object) -> _SE3ClosedLoop:
    return _SE3ClosedLoop(_P, PrimitiveTrajectory(slow, 0.01), _rotorpy_gains(_P), _ROTORS)  # type: ignore[arg-type]


def _state(rng: np.random.Generator) -> tuple[dict[str, np.ndarray], np.ndarray]:
    q = rng.normal(size=4)
    q[3] = abs(q[3]) + 2.0  # within ~60 deg of level
    q /= np.linalg.norm(q)
    speeds = 1788.5 + 300.0 * rng.uniform(-1, 1, size=4)
    state = {"x": rng.normal(size=3), "v": rng.normal(size=3), "q": q, "w": rng.normal(size=3),
             "wind": np.zeros(3), "rotor_speeds": speeds}
    x16 = np.concatenate([state["x"], state["v"], quaternion_to_mrp(q), state["w"], speeds / _ROTORS.unit])
    return state, x16


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10_000), st.floats(0.0, 3.7))
def test_the_field_is_rotorpys_multirotor_under_se3control(loop: _SE3ClosedLoop, seed: int, t: float) -> None:
    """Velocity, body-rate and rotor-speed derivatives equal RotorPy's ``Multirotor`` with aerodynamics on (as
    ``aeroprim.sim.fly`` builds it), commanded by RotorPy's ``SE3Control`` at the same state."""
    from rotorpy.controllers.quadrotor_control import SE3Control
    from rotorpy.vehicles.multirotor import Multirotor

    state, x16 = _state(np.random.default_rng(seed))
    flat = loop.ref.update(t)
    cmd = SE3Control(_P.rotorpy).update(t, state, flat)["cmd_motor_speeds"]
    vehicle = Multirotor(_P.rotorpy, initial_state=state, control_abstraction="cmd_motor_speeds")
    cmd = np.clip(cmd, vehicle.rotor_speed_min, vehicle.rotor_speed_max)
    theirs = vehicle._s_dot_fn(0.0, Multirotor._pack_state(state), cmd)
    ours = loop.f(x16, t)
    np.testing.assert_allclose(ours[:6], theirs[:6], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(ours[9:12], theirs[10:13], rtol=1e-8, atol=1e-6)
    np.testing.assert_allclose(ours[12:] * _ROTORS.unit, theirs[16:], rtol=1e-9, atol=1e-6)  # states W / unit


@settings(max_examples=15, deadline=None)
@given(st.integers(0, 10_000), st.floats(0.0, 3.0))
def test_the_enclosure_contains_the_field_and_its_jacobian(loop: _SE3ClosedLoop, seed: int, t: float) -> None:
    """Over a small box about a state near the nominal, the interval enclosure holds the field and the Jacobian
    (central differences) at random points of the box."""
    rng = np.random.default_rng(seed)
    r = loop.reference(t)
    u = _ROTORS.unit  # the rotor-speed states are W / (hover speed)
    c = np.concatenate([0.01 * rng.normal(size=6), 0.01 * rng.normal(size=3), 0.3 * rng.normal(size=3),
                        1.0 + 20.0 / u * rng.normal(size=4)])
    half = np.concatenate([np.full(3, 0.005), np.full(3, 0.015), np.full(3, 0.0015), np.full(3, 0.3),
                           np.full(4, 20.0 / u)])
    box = Interval((c - half)[None], (c + half)[None])

    def pt(v: np.ndarray) -> Interval:
        return Interval.of(np.atleast_1d(np.asarray(v, dtype=float))[None] if np.ndim(v) else np.array([float(v)]))

    gains = SE3Gains.of(_P, _rotorpy_gains(_P), _ROTORS)
    enc = enclose_loop(gains, box[:, 0:3], box[:, 3:6], box[:, 6:9], box[:, 9:12], pt(r["x_ddot"]), pt(r["x_dot"]),
                       pt(r["yaw"]), pt(r["yaw_dot"]), box[:, 12:])
    for _ in range(5):
        e = c + half * rng.uniform(-1, 1, size=16)
        x = np.concatenate([e[:3] + r["x"], e[3:6] + r["x_dot"], e[6:]])
        f = loop.field(x, r)
        jac = loop.jac(x, r)
        tol = 1e-6 * (1.0 + np.abs(jac))
        assert np.all(enc.field.lo[0] - 1e-9 <= f) and np.all(f <= enc.field.hi[0] + 1e-9)
        assert np.all(enc.jacobian.lo[0] - tol <= jac) and np.all(jac <= enc.jacobian.hi[0] + tol)


@settings(max_examples=15, deadline=None)
@given(st.integers(0, 10_000), st.floats(0.1, 3.0))
def test_the_command_rate_bound_holds_and_is_tight_at_a_point(loop: _SE3ClosedLoop, seed: int, t: float) -> None:
    """``command_rates`` over a (nearly) point box at a state near the reference bounds the rate of RotorPy's
    speed command along the loop's own field and the reference's derivatives, ``d/dt C(x(t), t)`` by central
    differences in time, and is within
    0.1% of it there: the rates and gradients it composes are the field's."""
    from aeroprim.analysis._hold_bound import command_rates
    from aeroprim.analysis._quadrotor_bound import IntervalBoxes

    rng = np.random.default_rng(seed)
    r = {k: np.asarray(v, dtype=np.float64) for k, v in loop.ref.update(t).items()}
    e = np.concatenate([0.002 * rng.normal(size=6), 0.002 * rng.normal(size=3) + [0.0, 0.0, np.tan(r["yaw"] / 4)],
                        0.05 * rng.normal(size=3), 1.0 + 5.0 / _ROTORS.unit * rng.normal(size=4)])
    x = np.concatenate([e[:3] + r["x"], e[3:6] + r["x_dot"], e[6:]])

    def at(dt: float) -> dict[str, np.ndarray]:  # the reference moved by its own derivatives (exact to O(dt^2))
        keys = (("x", "x_dot"), ("x_dot", "x_ddot"), ("x_ddot", "x_dddot"), ("yaw", "yaw_dot"), ("yaw_dot", "yaw_ddot"))
        return {k: r[k] + dt * r[d] for k, d in keys}

    step = 1e-5
    f = loop.field(x, r)
    fd = (loop.commanded_speeds(x + step * f, at(step)) - loop.commanded_speeds(x - step * f, at(-step)))
    fd = fd / (2.0 * step)

    def pt(v: np.ndarray) -> Interval:
        a = np.asarray(v, dtype=np.float64)[None]
        return Interval(a, a)

    boxes = IntervalBoxes(centre=pt(e), mid=e[None], a_ref=pt(r["x_ddot"]), v_ref=pt(r["x_dot"]),
                          yaw=pt(r["yaw"]), yaw_dot=pt(r["yaw_dot"]))
    gains = SE3Gains.of(_P, _rotorpy_gains(_P), _ROTORS)
    bound = command_rates(gains, boxes, np.full(16, 1e-9), pt(r["x_dddot"]), pt(r["yaw_ddot"]))[0]
    assert np.all(np.abs(fd) <= bound * (1 + 1e-4) + 1e-3)
    assert np.all(bound <= np.abs(fd) * 1.001 + 0.01)


@pytest.fixture(scope="module")
def unseen() -> object:
    """A maneuver not used while the certificate was developed (the slow one above was)."""
    return minsnap_primitives(np.array([0.0, 0.0, 1.0, 0.0]), np.array([[-0.8, 1.1, 1.5, -0.2]]), v_avg=1.0,
                              duration=3.0)[0].dmp


@pytest.fixture(scope="module")
def cert(unseen: object) -> object:
    return certify_quadrotor(unseen)


def test_the_default_certificate_is_about_rotorpys_multirotor(cert: object) -> None:
    c = cert.certificate  # type: ignore[attr-defined]
    assert c.contracting and c.rigorous and c.rate > 0 and len(c.state_names) == 16  # measured 0.110 1/s
    assert c.state_names[12:] == ("W1/W_hover", "W2/W_hover", "W3/W_hover", "W4/W_hover")
    region = cert.region()  # type: ignore[attr-defined]
    assert region["model"] == QUADROTOR_ROTORPY_MODEL and "motor lag" in region["model"]
    assert region["tube"]["rotor_speed_rad_s"] == pytest.approx(ROTORPY_TUBE.rotor_speed)
    assert region["tube"]["position_m"] == pytest.approx(ROTORPY_TUBE.position)
    assert 0 < region["initial_all_axes"]["rotor_speed_rad_s"] <= region["initial_one_axis"]["rotor_speed_rad_s"]
    assert 0 < cert.drift < cert.rho  # type: ignore[attr-defined]
    assert "RotorPy's continuous-time multirotor" in c.notes and "sample-and-hold" in c.notes


def _fly(cert: object, dmp: object, dt: float, d0: np.ndarray) -> np.ndarray:
    """RotorPy's Multirotor (aerodynamics on, as ``aeroprim.sim.fly`` builds it) under SE3Control every ``dt``
    from the certified nominal's start plus ``d0`` (16 states, rotor speeds as W / W_hover): the deviations from
    the nominal at its samples, (N, 16)."""
    from rotorpy.controllers.quadrotor_control import SE3Control
    from rotorpy.vehicles.multirotor import Multirotor

    t, nominal, unit = cert.t, cert.x, cert.speed_unit  # type: ignore[attr-defined]
    every = round((t[1] - t[0]) / dt)
    assert abs(every * dt - (t[1] - t[0])) < 1e-12  # the flight is compared with the nominal at its own samples
    ref = PrimitiveTrajectory(dmp, dt)  # type: ignore[arg-type]
    s = nominal[0, 6:9] + d0[6:9]
    n2 = float(s @ s)
    state = {"x": nominal[0, :3] + d0[:3], "v": nominal[0, 3:6] + d0[3:6],
             "q": np.concatenate([2.0 * s, [1.0 - n2]]) / (1.0 + n2), "w": nominal[0, 9:12] + d0[9:12],
             "wind": np.zeros(3), "rotor_speeds": (nominal[0, 12:] + d0[12:]) * unit}
    vehicle = Multirotor(_P.rotorpy, initial_state=state, control_abstraction="cmd_motor_speeds")
    controller = SE3Control(_P.rotorpy)
    out = [d0]
    for i in range((t.size - 1) * every):
        state = vehicle.step(state, controller.update(i * dt, state, ref.update(i * dt)), dt)
        if (i + 1) % every == 0:
            x = np.concatenate([state["x"], state["v"], quaternion_to_mrp(state["q"]), state["w"],
                                state["rotor_speeds"] / unit])
            out.append(x - nominal[(i + 1) // every])
    return np.asarray(out)


def test_the_certified_nominal_is_what_rotorpy_flies(cert: object, unseen: object) -> None:
    """The motor lag is in the model now: RotorPy's Multirotor under SE3Control every 1 ms, from the nominal's
    start, stays within 5% of every tube half-width of the certified nominal and well inside the certified metric
    ball (measured 0.043 and 0.11 of 2.19); what is left is the 1 ms sample-and-hold."""
    d = _fly(cert, unseen, 0.001, np.zeros(16))
    assert np.max(np.abs(d) / cert.half_widths) < 0.05  # type: ignore[attr-defined]
    assert np.max(cert.metric_distance(d)) < 0.25 * cert.rho  # type: ignore[attr-defined]


def test_what_the_certificate_says_of_a_100_hz_flight_is_true(cert: object, unseen: object) -> None:
    """``aeroprim.sim.fly`` samples SE3Control at 100 Hz. The certificate bounds that sample-and-hold as a
    disturbance and finds the bound far above the tube's radius, so it claims no RotorPy flight; and indeed
    a flight from the nominal's very start, inside the box, leaves the certified metric ball (measured 2.62 of
    2.19), while flights from corners of the initial box still approach it faster than the certified rate."""
    from aeroprim.sim import fly

    region = cert.region()  # type: ignore[attr-defined]
    assert region["rotorpy_flight_covered"] is False and region["hold_drift"] > 10 * cert.rho  # type: ignore[attr-defined]
    assert region["flight_dt_s"] == 0.01 and region["flight_initial_radius"] is None  # measured hold_drift 283
    assert "a RotorPy flight at 0.01 s is not covered (the continuous-time loop is)" in cert.certificate.notes  # type: ignore[attr-defined]
    t, nominal, half = cert.t, cert.x, cert.half_widths  # type: ignore[attr-defined]
    flown = fly(PrimitiveTrajectory(unseen, 0.01), "crazyflie", dt=0.01)  # type: ignore[arg-type]
    k = np.searchsorted(flown.t, t - 1e-9)
    x = np.concatenate([flown.position[k], flown.velocity[k], quaternion_to_mrp(flown.quaternion[k]),
                        flown.body_rates[k], flown.rotor_speeds[k] / cert.speed_unit], axis=1)  # type: ignore[attr-defined]
    dev = x - nominal
    assert np.allclose(flown.t[k], t) and np.max(np.abs(dev) / half) < 0.5  # in the box (measured 0.46)
    assert np.max(cert.metric_distance(dev)) > cert.rho  # type: ignore[attr-defined]  # but out of the ball
    base = _fly(cert, unseen, 0.01, np.zeros(16))
    np.testing.assert_allclose(base, dev, atol=1e-6)  # fly is this flight
    rng = np.random.default_rng(3)
    rate = cert.certificate.rate  # type: ignore[attr-defined]
    for _ in range(3):
        d = _fly(cert, unseen, 0.01, cert.initial_box * rng.choice([-1.0, 1.0], size=16))  # type: ignore[attr-defined]
        assert np.max(np.abs(d) / half) < 0.5
        gap = cert.metric_distance(d - base)  # type: ignore[attr-defined]
        assert np.all(gap <= gap[0] * np.exp(-rate * t) * (1 + 1e-6) + 1e-12)


@pytest.fixture(scope="module")
def covered(cert: object, unseen: object) -> object:
    """The same certificate asked about (nearly) the longest control period it reports as covered: the longest
    that divides its 0.02 s samples, where the flight is compared with the nominal."""
    longest = cert.region()["longest_covered_flight_dt_s"]  # type: ignore[attr-defined]  # measured 6e-05 s
    assert longest is not None and 1e-6 <= longest < 0.01
    step = float(cert.t[1] - cert.t[0])  # type: ignore[attr-defined]
    return certify_quadrotor(unseen, flight_dt=step / np.ceil(step / longest - 1e-9))


def test_a_flight_at_the_longest_covered_control_period_stays_in_the_ball(covered: object, unseen: object) -> None:
    """At the control period the certificate says it covers, ``rotorpy_flight_covered`` is true, and RotorPy's
    Multirotor under SE3Control sampled at that period, from a corner of the covered initial box, stays inside
    the certified metric ball all along the certified span, within the distance the certificate bounds (its start
    plus ``hold_drift``); at RotorPy's 100 Hz the same start leaves the ball (the test above)."""
    region = covered.region()  # type: ignore[attr-defined]
    period = region["flight_dt_s"]
    assert region["rotorpy_flight_covered"] is True and 0.9 * period <= region["longest_covered_flight_dt_s"]
    assert period <= region["longest_covered_flight_dt_s"]
    hold, rho = region["hold_drift"], covered.rho  # type: ignore[attr-defined]
    assert 0 < hold < rho and region["flight_initial_radius"] == pytest.approx(rho - hold)
    assert f"a RotorPy flight starting within {rho - hold:.3g} of the nominal is covered" in covered.certificate.notes  # type: ignore[attr-defined]
    # a corner of the box of initial states whose metric distance is the covered radius
    corner = np.random.default_rng(7).choice([-1.0, 1.0], size=16) * covered.half_widths  # type: ignore[attr-defined]
    d0 = corner * (region["flight_initial_radius"] / float(covered.metric_distance(corner))) * (1 - 1e-6)  # type: ignore[attr-defined]
    d = _fly(covered, unseen, period, d0)
    dist = covered.metric_distance(d)  # type: ignore[attr-defined]
    assert np.all(dist <= dist[0] + hold) and np.max(dist) < rho
    assert np.max(np.abs(d) / covered.half_widths) < 1.0  # type: ignore[attr-defined]
