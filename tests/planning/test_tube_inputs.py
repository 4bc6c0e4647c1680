"""The 2-D tube's input bounds: the exact nominal flight is the continuous closed loop's; for random starts in the
box and winds in the bound, the controller's actual inputs and speed stay inside the bounds on the proven
horizon (sound), not far inside them (tight); analytic cases; a tube that may saturate ends its horizon there
with the sample, the input, its bound and its limit named."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import Phase, given, settings
from hypothesis import strategies as st

from aeroprim.control import Reference, UnicycleIOLGains
from aeroprim.planning import PlanSettings, Uncertainty, World, fly, sample_conditions
from aeroprim.planning._certify import _unwrapped, assess
from aeroprim.planning._iol_tube import interval_error_terms, sub_interval_terms
from aeroprim.planning._maneuver import Maneuver
from aeroprim.planning._tube_inputs import (
    _box_bounds,
    _hull_terms,
    exact_nominal,
    frame_bounds,
    input_bounds,
    nominal_frames,
    refine,
    tube_input_bounds,
)
from aeroprim.systems import Unicycle2D

DT = 0.1
WORLD = World([-5.0, -5.0], [30.0, 10.0], (), name="open")


def _wave(speed: float, amp: float, omega: float, duration: float = 12.0) -> Maneuver:
    """``(v t, A sin(omega t))`` sampled every 0.1 s: its exact derivatives, a turn rate up to ``A omega^2 / v``."""
    t = DT * np.arange(round(duration / DT) + 1)
    y = np.stack([speed * t, amp * np.sin(omega * t)], axis=1)
    yd = np.stack([np.full_like(t, speed), amp * omega * np.cos(omega * t)], axis=1)
    ydd = np.stack([np.zeros_like(t), -amp * omega**2 * np.sin(omega * t)], axis=1)
    return Maneuver(t=t, y=y, yd=yd, ydd=ydd, parts=())


def _start(m: Maneuver) -> np.ndarray:
    v = m.yd[0]
    return np.array([m.y[0, 0], m.y[0, 1], math.atan2(v[1], v[0]), math.hypot(v[0], v[1])])


def _fine_flights(m: Maneuver, x0: np.ndarray, wind: np.ndarray, gains: UnicycleIOLGains, per: int = 2):
    """The closed loop on the maneuver's own reference function (linear between samples), reported ``per`` times
    a sample (the same interpolant on a finer grid), 5 RK4 steps per report."""
    tf = DT / per * np.arange(per * (m.t.size - 1) + 1)
    ref = Reference(tf, *(np.stack([np.interp(tf, m.t, a[:, i]) for i in range(2)], axis=1)
                          for a in (m.y, m.yd, m.ydd)), ("x", "y"))
    return fly(ref, x0, wind, gains=gains, substeps=5)


def test_exact_nominal_is_the_continuous_closed_loop() -> None:
    m = _wave(0.3, 0.5, 0.5)
    x0 = _start(m) + np.array([0.03, -0.02, 0.02, 0.01])  # off the reference: the loop converges to it
    gains = UnicycleIOLGains()
    nom = exact_nominal(m.t, m.y, m.yd, m.ydd, x0, gains)
    fl = fly(m.reference(), x0[None], np.zeros((1, 2)), gains=gains, substeps=20)
    assert not fl.saturated(Unicycle2D(), gains).any()
    np.testing.assert_allclose(nom.position, fl.x[0, :, :2], atol=1e-9)
    v = fl.x[0, :, 3:4] * np.stack([np.cos(fl.x[0, :, 2]), np.sin(fl.x[0, :, 2])], axis=1)
    np.testing.assert_allclose(nom.velocity, v, atol=1e-9)
    # the linearizing input u = M(b, v) (a, w): a = e.u, w = (V x u) / |V|^2
    a = (nom.velocity * nom.control).sum(axis=1) / np.hypot(*nom.velocity.T)
    np.testing.assert_allclose(a, fl.u[0, :, 0], atol=1e-8)
    # and with gains that differ between the axes (the axes solved apart)
    other = UnicycleIOLGains(kp1=1.0, kd1=2.0, kp2=2.0, kd2=3.0)
    nom2 = exact_nominal(m.t, m.y, m.yd, m.ydd, x0, other)
    fl2 = fly(m.reference(), x0[None], np.zeros((1, 2)), gains=other, substeps=20)
    np.testing.assert_allclose(nom2.position, fl2.x[0, :, :2], atol=1e-9)


def _slowing(v0: float, v1: float, amp: float, duration: float = 6.0) -> Maneuver:
    """Along x from ``v0`` to ``v1`` at a constant deceleration (the README's first piece slows 0.15 -> 0.06 m/s),
    swaying ``amp sin(t)`` sideways; sampled every 0.1 s with its exact derivatives."""
    t = DT * np.arange(round(duration / DT) + 1)
    acc = (v1 - v0) / duration
    y = np.stack([v0 * t + acc * t**2 / 2, amp * np.sin(t)], axis=1)
    yd = np.stack([v0 + acc * t, amp * np.cos(t)], axis=1)
    ydd = np.stack([np.full_like(t, acc), -amp * np.sin(t)], axis=1)
    return Maneuver(t=t, y=y, yd=yd, ydd=ydd, parts=())


def _check_flights_inside(m: Maneuver, s: PlanSettings, seed: int) -> None:
    """Flights from the box's 64 corners and 16 random starts (winds at the bound's corners or inside) keep their
    inputs and speed inside the bounds, their limits and the tube's radius on the proven horizon."""
    x0 = _start(m)
    got = assess(WORLD, m, x0, m.y[-1], s)
    b = got.input_bounds
    assert b is not None
    k_p = round(got.proven_horizon / DT)  # intervals [:k_p] proven
    if k_p == 0:
        return
    starts, winds = sample_conditions(x0, s.uncertainty, 80, np.random.default_rng(seed))  # 64 corners first
    per = 2
    fl = _fine_flights(m, starts, winds, s.gains, per)
    n = per * k_p + 1  # the reports on the proven intervals
    k = np.minimum(np.arange(n) // per, k_p - 1)  # each report's interval (an interval's end: the earlier one)
    a, w, v = fl.u[:, :n, 0], fl.u[:, :n, 1], fl.x[:, :n, 3]
    tol = 1e-7  # the RK4 flights' departure from the continuous loop
    assert np.all(np.abs(a) <= b.accel[k] + tol)
    assert np.all(w <= b.turn_high[k] + tol) and np.all(w >= b.turn_low[k] - tol)
    assert np.all(v <= b.speed_high[k] + tol) and np.all(v >= b.speed_low[k] - tol)
    # where proven, the flights keep inside their limits and inside the tube's radius of the nominal
    assert not fl.saturated(Unicycle2D(), s.gains)[:, :n].any()
    pos = fl.x[:, : n : per, :2]
    assert np.all(np.abs(pos - got.tube.center[: k_p + 1]) <= got.tube.radius[: k_p + 1])


@settings(max_examples=10, deadline=None, phases=(Phase.explicit, Phase.reuse, Phase.generate))
@given(speed=st.floats(0.15, 0.45), amp=st.floats(0.0, 1.0), omega=st.floats(0.2, 0.7), seed=st.integers(0, 2**16))
def test_every_flight_in_the_tube_keeps_inside_the_bounds(speed: float, amp: float, omega: float,
                                                          seed: int) -> None:
    _check_flights_inside(_wave(speed, amp, omega), PlanSettings(uncertainty=Uncertainty(wind=0.02), dt=DT), seed)


@settings(max_examples=10, deadline=None, phases=(Phase.explicit, Phase.reuse, Phase.generate))
@given(v0=st.floats(0.1, 0.3), slow=st.floats(0.2, 1.0), amp=st.floats(0.0, 0.1), seed=st.integers(0, 2**16))
def test_slowing_flights_keep_inside_the_bounds(v0: float, slow: float, amp: float, seed: int) -> None:
    """Slow and slowing (to 0.02-0.3 m/s), where the turn rate's ``|V_2 u_1| / |V|^2`` term is the largest part of
    its bound (the box's least ``V_1`` and largest ``|V_2|`` taken together)."""
    _check_flights_inside(_slowing(v0, slow * v0, amp), PlanSettings(uncertainty=Uncertainty(wind=0.02), dt=DT),
                          seed)


def test_the_side_term_is_the_box_maximum() -> None:
    """Slowing from 0.15 to 0.06 m/s in 3 s (as the README's first piece does; the default box, wind 0.02 m/s): with
    ``|V_2 u_1| / |V|^2`` bounded by its maximum over the box of ``V_1``, ``V_2`` the turn rate is proven to
    t = 2.7 s, against 2.4 s with ``max|V_2| max|u_1| / min|V|^2``; the flights from the box's corners stay inside."""
    s = PlanSettings(uncertainty=Uncertainty(wind=0.02), dt=DT)
    m = _slowing(0.15, 0.06, 0.0, duration=3.0)
    got = assess(WORLD, m, _start(m), m.y[-1], s)
    assert got.proven_horizon >= 2.6
    _check_flights_inside(m, s, 0)


def test_the_bounds_are_close_to_the_worst_flight() -> None:
    """Measured slack on a wave at 0.3 m/s (turn rate up to 0.42 rad/s) against the flights from the box's 64 corners
    under the wind bound's corners: the turn-rate bound 10 % above their largest turn rate (0.531 vs 0.483 rad/s),
    the speed bounds 4 mm outside theirs, the acceleration bound (``|u|``: the limit 2 m/s^2 is far) 46 % above."""
    s = PlanSettings(uncertainty=Uncertainty(wind=0.02), dt=DT)
    m = _wave(0.3, 0.5, 0.5)
    x0 = _start(m)
    got = assess(WORLD, m, x0, m.y[-1], s)
    b = got.input_bounds
    assert b is not None and got.proven_horizon == pytest.approx(m.duration)  # no input near a limit
    starts, winds = sample_conditions(x0, s.uncertainty, 64, np.random.default_rng(0))
    fl = fly(m.reference(), starts, winds, gains=s.gains, substeps=10)
    w_max = float(np.max(np.abs(fl.u[:, :, 1])))
    w_bound = float(max(b.turn_high.max(), -b.turn_low.min()))
    assert w_max <= w_bound <= 1.2 * w_max
    assert float(fl.x[:, :, 3].min()) - 0.01 <= float(b.speed_low.min()) <= float(fl.x[:, :, 3].min())
    assert float(fl.x[:, :, 3].max()) <= float(b.speed_high.max()) <= float(fl.x[:, :, 3].max()) + 0.01
    a_max = float(np.max(np.abs(fl.u[:, :, 0])))
    assert a_max <= float(b.accel.max()) <= 1.6 * a_max


def test_without_uncertainty_the_bounds_are_the_nominal_inputs() -> None:
    """A straight line at 0.3 m/s from on it, no box, no wind: every flight is the nominal (a = 0, w = 0, v = 0.3)."""
    s = PlanSettings(uncertainty=Uncertainty(position=0.0, heading=0.0, speed=0.0, wind=0.0), dt=DT)
    m = _wave(0.3, 0.0, 0.5)
    b = assess(WORLD, m, _start(m), m.y[-1], s).input_bounds
    assert b is not None
    np.testing.assert_allclose(b.accel, 0.0, atol=1e-12)
    np.testing.assert_allclose(b.turn_high, 0.0, atol=1e-12)
    np.testing.assert_allclose(b.turn_low, 0.0, atol=1e-12)
    np.testing.assert_allclose(b.speed_low, 0.3, atol=1e-12)
    np.testing.assert_allclose(b.speed_high, 0.3, atol=1e-12)


def test_a_lateral_offset_turns_at_kp_offset_over_speed() -> None:
    """Straight at v = 0.3 m/s, a position box of +-5 cm only: a flight starting 5 cm to the side commands
    ``u_2 = k_p 0.05`` and ``w = u_2 / v = 0.167 rad/s`` at t = 0 (the largest turn rate of any flight), the bound on
    the first interval at most 10 % above it (measured 7 %)."""
    s = PlanSettings(uncertainty=Uncertainty(position=0.05, heading=0.0, speed=0.0, wind=0.0), dt=DT)
    m = _wave(0.3, 0.0, 0.5)
    b = assess(WORLD, m, _start(m), m.y[-1], s).input_bounds
    assert b is not None
    exact = s.gains.kp2 * 0.05 / 0.3
    assert exact <= b.turn_high[0] <= 1.1 * exact
    assert -1.1 * exact <= b.turn_low[0] <= -exact
    fl = fly(m.reference(), _start(m)[None] + np.array([[0.0, -0.05, 0.0, 0.0]]), np.zeros((1, 2)), gains=s.gains)
    assert fl.u[0, 0, 1] == pytest.approx(exact)


def test_a_tube_that_may_saturate_ends_its_horizon_there_naming_the_bound() -> None:
    """A slow start (0.12 m/s) with a +-10 cm box: a corner of the box may ask for more than the turn-rate limit
    right away; the horizon ends at t = 0 with the sample, the input, its bound and its limit named, and the
    terminal ball around the goal (12 m away) leaves no clearance: the planner refuses such a tube."""
    s = PlanSettings(uncertainty=Uncertainty(position=0.10, wind=0.02), dt=DT)
    m = _wave(0.12, 0.0, 0.5, duration=100.0)
    got = assess(WORLD, m, _start(m), m.y[-1], s)
    assert got.proven_horizon == 0.0 and got.horizon == 0.0 and got.terminal
    assert got.clearance < s.margin
    limit = Unicycle2D().params.w_max
    b = got.input_bounds
    assert b is not None and b.turn_high[0] >= limit
    assert got.horizon_reason == (f"the turn rate of a flight in the tube may reach {b.turn_high[0]:.3f} rad/s "
                                  f"between samples 0 and 1 (t = 0.0 s), its limit {limit:.3f} rad/s")
    # and a corner flight does exceed the limit: the refusal is not the bound's looseness alone
    fl = fly(m.reference(), _start(m)[None] + np.array([[0.0, -0.1, 0.0, 0.0]]), np.zeros((1, 2)), gains=s.gains)
    assert abs(fl.u[0, 0, 1]) > limit


@settings(max_examples=15, deadline=None, phases=(Phase.explicit, Phase.reuse, Phase.generate))
@given(speed=st.floats(0.1, 0.45), amp=st.floats(0.0, 1.0), omega=st.floats(0.2, 0.9), box=st.floats(0.0, 0.12),
       iso=st.booleans())
def test_one_pass_is_the_steps_in_turn(speed: float, amp: float, omega: float, box: float, iso: bool) -> None:
    """:func:`tube_input_bounds` (projections and weights once, the refined columns' flags only) gives the same
    numbers, bit for bit, as :func:`frame_bounds`, :func:`input_bounds`, ``failing``, :func:`refine` and ``failing``
    called in turn."""
    m = _wave(speed, amp, omega)
    gains = UnicycleIOLGains() if iso else UnicycleIOLGains(kp1=1.0, kd1=2.0, kp2=1.5, kd2=2.5)
    unc = Uncertainty(position=box, wind=0.02)
    x0 = _start(m)
    system = Unicycle2D()
    nom = exact_nominal(m.t, m.y, m.yd, m.ydd, x0, gains)
    e = nominal_frames(nom, gains)
    between, sub = interval_error_terms(m.t, gains), sub_interval_terms(m.t, gains)
    vel_b, inp_b = frame_bounds(between[1:], e[:-1], unc, x0[3], x0[2])
    steps = input_bounds(m.t, nom, e, vel_b, inp_b, gains)
    ks = np.flatnonzero(steps.failing(system, gains))[:16]
    steps = refine(steps, ks, m.t, nom, e, sub, unc, x0[3], x0[2], gains)
    got, off = tube_input_bounds(m.t, nom, e, between, sub, unc, x0[3], x0[2], gains, system, 16)
    for name in ("accel", "turn_low", "turn_high", "speed_low", "speed_high"):
        assert np.array_equal(getattr(got, name), getattr(steps, name))
    assert np.array_equal(off, steps.failing(system, gains))


@settings(max_examples=50, deadline=None)
@given(st.lists(st.floats(-7.0, 7.0), min_size=1, max_size=40), st.floats(-4.0, 4.0), st.booleans())
def test_the_heading_is_unwrapped_as_numpy_does(steps: list[float], start: float, zero: bool) -> None:
    """The nominal's heading skips :func:`numpy.unwrap` where no step reaches pi: the same numbers, signed zeros
    included, with steps beyond pi (unwrap's own answer) or not."""
    p = start + np.concatenate([[0.0], np.cumsum(steps)])
    if zero:
        p[::3] = -0.0
    want = np.unwrap(p)
    got = _unwrapped(p.copy())
    assert np.array_equal(got, want) and np.array_equal(np.signbit(got), np.signbit(want))


def _box_bounds_by_rows(u0, du, v0, vel_b, inp_b, c0, c1, r0, r1):
    """:func:`_box_bounds`' arithmetic written out on each (2, M) row in turn (the midpoint-radius formulas of its
    docstring, one array per quantity): the reference the stacked, broadcast version must equal bit for bit."""
    m0, n0 = c0[0], c0[1]
    m1, n1 = c1[0], c1[1]
    q0, s0 = r0[0], r0[1]
    q1, s1 = r1[0], r1[1]
    um = m0 * u0 + m1 * du
    ur = (q0 * np.abs(u0) + q1 * np.abs(du)) + inp_b
    vm = (n0 * u0 + v0) + n1 * du
    vr = (s0 * np.abs(u0) + s1 * np.abs(du)) + vel_b
    vmax = np.abs(vm) + vr
    umax = np.abs(um) + ur
    vmin = np.maximum(np.abs(vm) - vr, 0.0)
    sq_lo = vmin[0] * vmin[0] + vmin[1] * vmin[1]
    sq_hi = vmax[0] * vmax[0] + vmax[1] * vmax[1]
    accel = np.hypot(umax[0], umax[1])
    one = vmin[0] > 0.0
    c = np.minimum(np.maximum(vmin[0], vmin[1]), vmax[1])
    safe = np.where(one, vmin[0], 1.0)
    side = umax[0] * c / (c * c + vmin[0] * vmin[0] + ~one)
    k_a, k_b = vmin[0] / sq_hi, 1.0 / (safe if not one.all() else vmin[0])
    u2m = np.where(vm[0] < 0.0, -um[1], um[1])
    hi, lo = u2m + ur[1], u2m - ur[1]
    w_hi = np.maximum(hi * k_a, hi * k_b) + side
    w_lo = np.minimum(lo * k_a, lo * k_b) - side
    with np.errstate(divide="ignore", invalid="ignore"):
        wide = np.where(sq_lo > 0.0, np.sqrt(sq_hi) * accel / sq_lo, np.inf)
    w_hi, w_lo = np.where(one, w_hi, wide), np.where(one, w_lo, -wide)
    return np.stack([accel, w_lo, w_hi, np.sqrt(sq_lo), np.sqrt(sq_hi)])


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), m=st.integers(1, 40), iso=st.booleans(), spread=st.floats(0.0, 0.5))
def test_the_stacked_box_bounds_are_the_row_by_row_formulas(seed: int, m: int, iso: bool, spread: float) -> None:
    """:func:`_box_bounds` (u, u', V stacked, the hulls' coefficients broadcast) gives the numbers of the formulas
    written out row by row, bit for bit: speeds of both signs, along-track components that may vanish (the wide
    turn-rate bound), per-axis gains or not."""
    rng = np.random.default_rng(seed)
    gains = UnicycleIOLGains() if iso else UnicycleIOLGains(kp1=1.0, kd1=2.0, kp2=1.5, kd2=2.5)
    u0, du = rng.normal(0.0, 0.3, (2, m)), rng.normal(0.0, 0.1, (2, m))
    v0 = np.stack([rng.normal(0.2, spread, m), rng.normal(0.0, 0.05, m)])
    err = rng.uniform(0.0, 0.05, (2, 2, m))
    hull = _hull_terms(gains, DT)
    got = _box_bounds(np.stack([u0, du, v0]), err, hull)
    want = _box_bounds_by_rows(u0, du, v0, err[0], err[1], *hull)
    assert np.array_equal(got, want) and np.array_equal(np.signbit(got), np.signbit(want))


def test_warm_tube_builds_the_grids_a_long_maneuver_is_sliced_from() -> None:
    """:func:`warm_tube` for maneuvers up to 300 s builds the error bound's terms on the 600, 1200, 2400 and 4800
    sample grids: a 250 s maneuver's assessment afterwards computes no grid (the cache misses do not grow), and it
    is the same assessment as one computed cold."""
    from aeroprim.planning._certify import _on_grid, warm_tube
    from aeroprim.planning._iol_tube import _grid_terms

    s = PlanSettings(uncertainty=Uncertainty(wind=0.02), dt=DT)
    m = _wave(0.2, 0.3, 0.1, duration=250.0)
    cold = assess(WORLD, m, _start(m), m.y[-1], s)
    _on_grid.cache_clear()
    _grid_terms.cache_clear()
    assert warm_tube(s, 300.0, speed=float(_start(m)[3])) == (600, 1200, 2400, 4800)
    misses = _grid_terms.cache_info().misses, _on_grid.cache_info().misses
    assert misses[0] >= 4
    warm = assess(WORLD, m, _start(m), m.y[-1], s)
    assert (_grid_terms.cache_info().misses, _on_grid.cache_info().misses) == misses
    assert warm.clearance == cold.clearance and warm.horizon == cold.horizon
    assert np.array_equal(warm.tube.radius, cold.tube.radius)
