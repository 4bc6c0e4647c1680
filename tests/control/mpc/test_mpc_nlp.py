"""One MPC sample: the NLP's solution satisfies its own constraints, optimality at the goal, typed failures."""

from __future__ import annotations

import math

import numpy as np
import pytest

from aeroprim._errors import ShapeError, SolverError
from aeroprim.control.mpc import MPCSettings, MultipleShootingMPC
from aeroprim.control.mpc._dynamics import discrete_model

GOAL = np.array([1.5, 1.5, 0.0])


@pytest.fixture(scope="module")
def mpc() -> MultipleShootingMPC:
    return MultipleShootingMPC(MPCSettings())


@pytest.mark.parametrize("integrator", ["euler", "rk4"])
def test_solution_is_feasible_multiple_shooting(integrator: str) -> None:
    s = MPCSettings(integrator=integrator)
    sol = MultipleShootingMPC(s).solve(np.zeros(3), GOAL)
    assert sol.states.shape == (11, 3) and sol.inputs.shape == (10, 2)
    np.testing.assert_allclose(sol.states[0], 0.0, atol=1e-10)
    step = discrete_model(s.dt, integrator)
    pred = np.array([np.asarray(step(x, u)).ravel() for x, u in zip(sol.states[:-1], sol.inputs, strict=True)])
    np.testing.assert_allclose(sol.states[1:], pred, atol=1e-8)  # defects closed
    assert np.all(np.abs(sol.inputs[:, 0]) <= 0.6 + 1e-8)
    assert np.all(np.abs(sol.inputs[:, 1]) <= math.pi / 4 + 1e-8)
    assert sol.cost > 0 and sol.iterations > 0 and sol.solve_time > 0
    assert sol.status == "Solve_Succeeded"


def test_at_the_goal_the_optimum_is_to_stay(mpc: MultipleShootingMPC) -> None:
    mpc.reset()
    sol = mpc.solve(GOAL, GOAL)
    np.testing.assert_allclose(sol.inputs, 0.0, atol=1e-6)
    assert sol.cost == pytest.approx(0.0, abs=1e-9)


def test_cost_is_the_documented_objective(mpc: MultipleShootingMPC) -> None:
    mpc.reset()
    sol = mpc.solve(np.array([0.2, -0.1, 0.3]), GOAL)
    e = sol.states[:-1] - GOAL
    expected = np.sum(e**2 * [1.0, 5.0, 0.1]) + np.sum(sol.inputs**2 * [0.5, 0.05])
    assert sol.cost == pytest.approx(expected, rel=1e-9)


def test_warm_start_finds_the_same_optimum_as_a_cold_start() -> None:
    warm = MultipleShootingMPC(MPCSettings(warm_start=True))
    cold = MultipleShootingMPC(MPCSettings(warm_start=False))
    x = np.zeros(3)
    for _ in range(5):
        a, b = warm.solve(x, GOAL), cold.solve(x, GOAL)
        np.testing.assert_allclose(a.inputs, b.inputs, atol=1e-5)
        x = a.states[1]


def test_unreachable_terminal_constraint_is_a_solver_error_with_ipopt_status() -> None:
    # 10 samples of 0.2 s at 0.6 m/s cover 1.2 m < |(1.5, 1.5)| = 2.12 m: no feasible point.
    mpc = MultipleShootingMPC(MPCSettings(terminal_constraint=True))
    with pytest.raises(SolverError) as info:
        mpc.solve(np.zeros(3), GOAL)
    assert info.value.status == "Infeasible_Problem_Detected"
    assert "Infeasible_Problem_Detected" in str(info.value)


def test_reachable_terminal_constraint_is_met() -> None:
    mpc = MultipleShootingMPC(MPCSettings(terminal_constraint=True, horizon=20))
    sol = mpc.solve(np.zeros(3), [0.8, 0.4, 0.0])
    np.testing.assert_allclose(sol.states[-1], [0.8, 0.4, 0.0], atol=1e-7)


def test_time_varying_reference_shapes(mpc: MultipleShootingMPC) -> None:
    with pytest.raises(ShapeError, match="x_ref"):
        mpc.solve(np.zeros(3), np.zeros((5, 3)))
    with pytest.raises(ShapeError, match="u_ref"):
        mpc.solve(np.zeros(3), GOAL, u_ref=np.zeros((3, 2)))
    with pytest.raises(ShapeError, match="x0"):
        mpc.solve(np.zeros(2), GOAL)
