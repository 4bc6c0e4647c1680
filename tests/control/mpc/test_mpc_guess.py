"""The turn-drive-turn cold-start path: exact under the prediction model, within limits, ends at the goal."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from aeroprim.control.mpc._dynamics import predict
from aeroprim.control.mpc._guess import turn_drive_turn

_coord = st.floats(-2.0, 2.0, allow_nan=False)
_angle = st.floats(-math.pi, math.pi, allow_nan=False)


@given(_coord, _coord, _angle, _coord, _coord, _angle)
def test_path_is_feasible_and_reaches_the_goal_when_the_horizon_suffices(
    x0: float, y0: float, b0: float, x1: float, y1: float, b1: float
) -> None:
    start, goal = np.array([x0, y0, b0]), np.array([x1, y1, b1])
    states, inputs = turn_drive_turn(start, goal, 100, 0.2, (-0.6, 0.6), (-math.pi / 4, math.pi / 4))
    assert states.shape == (101, 3) and inputs.shape == (100, 2)
    assert np.all(np.abs(inputs[:, 0]) <= 0.6) and np.all(np.abs(inputs[:, 1]) <= math.pi / 4)
    for integrator in ("euler", "rk4"):
        np.testing.assert_allclose(predict(start, inputs, 0.2, integrator), states, atol=1e-9)
    np.testing.assert_allclose(states[-1], goal, atol=1e-9)


def test_forward_only_vehicle_never_reverses() -> None:
    states, inputs = turn_drive_turn(np.zeros(3), np.array([-1.0, 0.0, 0.0]), 60, 0.2, (0.0, 0.6),
                                     (-1.0, 1.0))
    assert np.all(inputs[:, 0] >= 0) and np.allclose(states[-1], (-1.0, 0.0, 0.0), atol=1e-9)


def test_short_horizon_cuts_the_path() -> None:
    states, inputs = turn_drive_turn(np.zeros(3), np.array([1.5, 0.0, 0.0]), 3, 0.2, (-0.6, 0.6), (-1.0, 1.0))
    # 1.5 m at no more than 0.9 * 0.6 m/s takes 14 whole samples of 0.2 s: v = 1.5 / 2.8; the guess keeps 3.
    np.testing.assert_allclose(inputs[:, 0], 1.5 / 2.8)
    assert np.isclose(states[-1, 0], 3 * 0.2 * 1.5 / 2.8)
