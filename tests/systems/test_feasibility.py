"""Feasibility: each kind of violation is found where it is constructed; a flyable maneuver passes."""

from __future__ import annotations

import math

import numpy as np
import pytest

from aeroprim import ValidationError
from aeroprim.primitives import DMP, DMPParams, fit_dmp, primitive_feasibility
from aeroprim.systems import Helicopter3DOF, Unicycle2D, UnicycleParams, check_feasibility, simulate

NAMES = ("x", "y", "beta")


def unicycle_path(v: np.ndarray, w: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Exact unicycle kinematics for inputs v(t), w(t) (trapezoidal integration): positions and velocities."""
    beta = np.concatenate([[0.0], np.cumsum(0.5 * (w[1:] + w[:-1]) * np.diff(t))])
    yd = np.stack([v * np.cos(beta), v * np.sin(beta), w], axis=1)
    y = np.concatenate([np.zeros((1, 3)), np.cumsum(0.5 * (yd[1:] + yd[:-1]) * np.diff(t)[:, None], axis=0)])
    y[:, 2] = beta
    return y, yd


T = np.linspace(0.0, 5.0, 501)


def test_a_flyable_maneuver_within_the_limits_is_feasible() -> None:
    y, yd = unicycle_path(0.5 * np.sin(np.pi * T / 5) ** 2, 0.6 * np.sin(2 * np.pi * T / 5), T)
    f = check_feasibility("uav2d", T, y, yd, state_names=NAMES)
    assert f.feasible and f.violations == () and f.summary() == "feasible for uav2d"
    assert f.check("speed").maximum == pytest.approx(0.5, rel=1e-3)
    assert f.check("lateral_velocity").maximum < 1e-12


@pytest.mark.parametrize(("kind", "v_peak", "w_peak", "limit", "peak_time"),
                         [("speed", 0.8, 0.3, 0.6, 2.5), ("turn_rate", 0.4, 1.2, math.pi / 4, 1.25)])
def test_input_limit_violations_name_their_maximum_limit_and_time(kind: str, v_peak: float, w_peak: float,
                                                                   limit: float, peak_time: float) -> None:
    y, yd = unicycle_path(v_peak * np.sin(np.pi * T / 5) ** 2, w_peak * np.sin(2 * np.pi * T / 5), T)
    f = check_feasibility("uav2d", T, y, yd, state_names=NAMES)
    (bad,) = f.violations
    assert bad.kind == kind and bad.limit == pytest.approx(limit)
    assert bad.maximum == pytest.approx(v_peak if kind == "speed" else w_peak, rel=1e-3)
    assert bad.time == pytest.approx(peak_time, abs=0.02)
    assert kind in f.summary() and not f.feasible
    assert f.to_dict()["violations"][0]["kind"] == kind


def test_sideways_flight_violates_the_nonholonomic_constraint() -> None:
    # Heading 0 throughout while moving diagonally at 0.3 m/s: 0.3 / sqrt(2) m/s sideways.
    y = np.stack([0.3 * T / math.sqrt(2), 0.3 * T / math.sqrt(2), np.zeros_like(T)], axis=1)
    yd = np.gradient(y, T, axis=0)
    f = check_feasibility("uav2d", T, y, yd, state_names=NAMES)
    (bad,) = f.violations
    assert bad.kind == "lateral_velocity" and bad.maximum == pytest.approx(0.3 / math.sqrt(2))
    assert bad.limit == pytest.approx(0.06)
    assert check_feasibility("uav2d", T, y, yd, state_names=NAMES, lateral_tolerance=0.5).feasible


def test_the_limits_come_from_the_model() -> None:
    y, yd = unicycle_path(np.full_like(T, 0.8), np.zeros_like(T), T)
    assert not check_feasibility("uav2d", T, y, yd).feasible
    assert check_feasibility(Unicycle2D(UnicycleParams(v_min=-1.0, v_max=1.0)), T, y, yd).feasible


def test_a_helicopter_maneuver_flown_by_the_model_is_feasible_and_a_violent_one_is_not() -> None:
    heli = Helicopter3DOF()
    trim = heli.trim(0.0)
    t = np.linspace(0.0, 4.0, 401)
    u = np.tile(trim, (t.size, 1))
    u[:, 0] += 0.3 * np.sin(np.pi * t / 4) ** 2  # a gentle pitch-up within the motors' range
    traj = simulate(heli, np.zeros(6), u, t)
    y, yd = traj.x[:, :2], traj.x[:, 3:5]
    ydd = np.gradient(yd, t, axis=0)
    ok = check_feasibility("helicopter", t, y, yd, ydd, state_names=("alpha", "gamma"))
    assert ok.feasible, ok.summary()
    # the check reports the side nearest its limit: the least thrust (the trim at rest, 1.77 N) is nearer the
    # motors' 0 N (no reverse thrust) than the most (trim + 0.3 N) is to their 5.70 N
    tc = ok.check("collective_thrust")
    assert tc.side == "lower" and tc.maximum == pytest.approx(trim[0], rel=2e-2)
    # A 1 rad pitch step in 0.2 s needs far more thrust than two 24 V motors give.
    fast = DMP(weights=np.zeros((2, 5)), start=np.zeros(2), goal=np.array([1.0, 0.0]), duration=0.2,
               params=DMPParams(n_basis=5), state_names=("alpha", "gamma"), units=("rad", "rad"))
    bad = primitive_feasibility(fast, "helicopter", dt=0.001)
    assert [v.kind for v in bad.violations] == ["collective_thrust"]
    # Travel at 2 rad/s^2 with barely any lift needs a roll beyond 45 degrees.
    sideways = DMP(weights=np.zeros((2, 5)), start=np.zeros(2), goal=np.array([0.0, 3.0]), duration=0.5,
                   params=DMPParams(n_basis=5), state_names=("alpha", "gamma"), units=("rad", "rad"))
    assert "roll" in [v.kind for v in primitive_feasibility(sideways, "helicopter", dt=0.001).violations]


def test_an_imitated_mpc_like_flight_reports_what_its_rollout_from_rest_needs() -> None:
    v = 0.6 * np.exp(-T) * (1 - T / 5) ** 2
    y, yd = unicycle_path(v, 0.785 * np.exp(-2 * T), T)
    assert check_feasibility("uav2d", T, y, yd, state_names=NAMES).feasible  # the demonstration itself
    fit = fit_dmp(T, y, params=DMPParams(n_basis=30), state_names=NAMES)
    f = primitive_feasibility(fit.dmp, "uav2d")
    # Started from rest, the primitive must outrun a demonstration that started at full speed.
    assert f.check("speed").maximum > 0.6 and not f.feasible


def test_unknown_layouts_are_refused_clearly() -> None:
    with pytest.raises(ValidationError, match="state_names: a uav2d primitive needs x and y"):
        check_feasibility("uav2d", T, np.zeros((T.size, 2)), np.zeros((T.size, 2)), state_names=("a", "b"))
    with pytest.raises(ValidationError, match="ydd: the helicopter"):
        check_feasibility("helicopter", T, np.zeros((T.size, 2)), np.zeros((T.size, 2)))
    with pytest.raises(ValidationError, match="kind: expected one of"):
        check_feasibility("uav2d", T, np.zeros((T.size, 3)), np.zeros((T.size, 3))).check("thrust")
