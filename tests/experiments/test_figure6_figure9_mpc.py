"""The 2D-UAV MPC scenarios: Figure 6 demonstration, Figure 8 demonstrations, Figure 9 tracking of a DMP."""

from __future__ import annotations

import numpy as np
import pytest

from aeroprim._errors import ShapeError, ValidationError
from aeroprim.experiments._figure6_figure9_mpc import (
    figure6_point_stabilization,
    figure9_from_rollout,
    figure9_tracking,
    uav_demonstrations,
)
from aeroprim.primitives import fit_dmp, rollout_batch


def test_figure6_reaches_the_goal_with_horizons_to_draw() -> None:
    fig = figure6_point_stabilization()
    assert fig.reached and fig.duration <= 20.0
    np.testing.assert_array_equal(fig.run.goal, [1.5, 1.5, 0.0])
    assert fig.run.predicted_states.shape == (fig.run.steps, 11, 3)


@pytest.fixture(scope="module")
def demos() -> tuple:
    return uav_demonstrations()


def test_figure8_demonstrations_reach_both_goals(demos: tuple) -> None:
    assert len(demos) == 2
    for run, goal in zip(demos, ([1.0, 1.0, 0.0], [1.5, 1.5, 0.0]), strict=True):
        assert run.reached
        assert np.linalg.norm(run.final_state - goal) <= 1e-2


def test_figure9_tracks_a_dmp_rollout_of_a_demonstration(demos: tuple) -> None:
    run = demos[1]
    fit = fit_dmp(run.plant_t, run.plant_states)
    rollout = fit.dmp.rollout(dt=0.01)
    fig = figure9_from_rollout(rollout)
    # The DMP smooths the demonstration's held inputs: its rollout asks for up to 0.66 m/s, 0.9 rad/s and
    # 0.1 m/s of sideways speed, which the UAV cannot fly; MPC stays within the limits and a few cm off.
    assert fig.tracking.position_rmse < 0.04
    assert fig.tracking.max_position_error < 0.08
    assert np.hypot(*(fig.tracking.states[-1, :2] - rollout.y[-1, :2])) < 1e-2  # arrives
    u = fig.tracking.inputs
    assert np.all(np.abs(u[:, 0]) <= 0.6 + 1e-8) and np.all(np.abs(u[:, 1]) <= np.pi / 4 + 1e-8)
    np.testing.assert_array_equal(fig.rmse, fig.tracking.rmse)


def test_figure9_tracking_without_derivatives_and_bad_input() -> None:
    t = np.linspace(0.0, 4.0, 201)
    x = 0.3 * (t - 2.0 * np.sin(np.pi * t / 2.0) / np.pi)  # x' = 0.6 s(t) <= 0.6: flyable straight line
    y = np.stack([x, np.zeros_like(t), np.zeros_like(t)], axis=1)
    fig = figure9_tracking(t, y)
    assert fig.tracking.position_rmse < 5e-3
    np.testing.assert_allclose(fig.reference_derivatives[:, 0], np.gradient(x, t))
    with pytest.raises(ShapeError):
        figure9_from_rollout(type("R", (), {"t": t, "y": y[None], "yd": y[None]})())


def test_figure9_from_rollout_refuses_a_rollout_without_velocities() -> None:
    t = np.linspace(0.0, 2.0, 101)
    y = np.stack([0.1 * t, 0.05 * t**2, np.zeros_like(t)], axis=1)
    dmp = fit_dmp(t, y).dmp
    bare = rollout_batch(dmp, dt=0.02, derivatives=False).single()
    assert bare.yd is None
    with pytest.raises(ValidationError, match=r"rollout: expected a rollout with velocities \(yd\), got yd=None"):
        figure9_from_rollout(bare)
