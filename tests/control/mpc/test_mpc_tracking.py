"""Tracking MPC: a trajectory the model can fly is followed with small error; typed errors; determinism."""

from __future__ import annotations

import numpy as np
import pytest

from aeroprim._errors import ShapeError, ValidationError
from aeroprim.control.mpc import TrackingResult, TrackingSettings, track_reference
from aeroprim.control.mpc._tracking import reference_inputs
from aeroprim.systems import Unicycle2D, simulate


def flyable_reference(duration: float = 8.0) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """A smooth flight that starts and ends at rest, within the limits: simulated with the model itself."""
    t = np.linspace(0.0, duration, 801)
    s = np.sin(np.pi * t / duration) ** 2
    u = np.stack([0.5 * s, 0.5 * np.cos(0.6 * t) * s], axis=1)
    system = Unicycle2D()
    y = simulate(system, [-1.5, -1.0, 0.3], u[:-1], t).x
    return t, y, system.f(y, u), u


@pytest.fixture(scope="module")
def tracked() -> TrackingResult:
    t, y, yd, _ = flyable_reference()
    return track_reference(t, y, yd, TrackingSettings())


def test_reference_inputs_recover_the_flown_inputs() -> None:
    _, y, yd, u = flyable_reference()
    np.testing.assert_allclose(reference_inputs(y, yd), u, atol=1e-12)  # eqs. 37-38 invert eq. 34


def test_flyable_trajectory_is_tracked_with_small_error(tracked: TrackingResult) -> None:
    assert tracked.steps == 40
    assert tracked.position_rmse < 2e-3
    assert tracked.max_position_error < 5e-3
    assert np.all(tracked.rmse < 5e-3) and np.all(tracked.max_error < 1e-2)


def test_constraints_hold_while_tracking(tracked: TrackingResult) -> None:
    u = tracked.predicted_inputs.reshape(-1, 2)
    assert np.all(np.abs(u[:, 0]) <= 0.6 + 1e-8) and np.all(np.abs(u[:, 1]) <= np.pi / 4 + 1e-8)
    assert np.all(np.abs(tracked.plant_states[:, :2]) <= 2.0 + 1e-8)


def test_error_definitions(tracked: TrackingResult) -> None:
    e = tracked.states - tracked.reference_states
    np.testing.assert_array_equal(tracked.errors, e)
    np.testing.assert_allclose(tracked.rmse, np.sqrt(np.mean(e**2, axis=0)))
    assert tracked.max_position_error == pytest.approx(np.max(np.hypot(e[:, 0], e[:, 1])))


def test_an_offset_start_converges_onto_the_reference() -> None:
    t, y, yd, _ = flyable_reference()
    r = track_reference(t, y, yd, start=y[0] + [0.15, -0.1, 0.2])
    err = np.linalg.norm(r.errors[:, :2], axis=1)
    assert err[0] == pytest.approx(np.hypot(0.15, 0.1))
    assert err[-1] < 0.1 * err[0]


def test_finite_difference_derivatives_when_none_are_given() -> None:
    t, y, _, _ = flyable_reference()
    r = track_reference(t, y)
    assert r.position_rmse < 3e-3


def test_tracking_is_deterministic(tracked: TrackingResult) -> None:
    t, y, yd, _ = flyable_reference()
    again = track_reference(t, y, yd, TrackingSettings())
    np.testing.assert_array_equal(again.states, tracked.states)
    np.testing.assert_array_equal(again.inputs, tracked.inputs)


def test_reference_outside_the_bounds_and_bad_shapes_are_refused() -> None:
    t, y, yd, _ = flyable_reference()
    with pytest.raises(ValidationError, match="states"):
        track_reference(t, y + np.array([3.0, 0.0, 0.0]), yd)
    with pytest.raises(ShapeError, match="states"):
        track_reference(t, y[:, :2])
    with pytest.raises(ShapeError, match="derivatives"):
        track_reference(t, y, yd[:-1])
    with pytest.raises(ValidationError, match="t"):
        track_reference(t[::-1], y)
